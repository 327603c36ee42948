"""Lay cell results out as the paper's tables: Markdown, CSV and JSON.

A *cell* is a mapping with the keys of :data:`CELL_FIELDS`: the case (``amplitude_m``,
``speed_m_s``, ``stiffness_ratio``), the model's result (``jump_class``, ``jump_count``,
``daf``) and the paper's class (``paper_class``, None where the paper publishes none).
:func:`cells` builds them from run records, whether the study ran them or a bag holds them;
this module never runs the model and imports no ROS.
"""
from __future__ import annotations

import csv
import io
from typing import Any, Iterable, Mapping, Sequence

from rail_mem_sim.model import paper
from rail_mem_sim.study.record import RunRecord

CELL_FIELDS = ('amplitude_m', 'speed_m_s', 'stiffness_ratio',
               'jump_class', 'jump_count', 'daf', 'paper_class')

#: Per-wheel entries of a cell (``cell["wheels"]``, leading wheel first).
WHEEL_CELL_FIELDS = ('offset_m', 'jump_class', 'jump_count', 'daf')

#: How a table's columns are labelled, by the case field that varies along them.
COLUMN_LABELS = {
    'speed_m_s': lambda v: f'{v:g} m/s',
    'stiffness_ratio': lambda n: f'n={n:g}',
}


def published_class(case: Mapping[str, float], table: str | None = None) -> str | None:
    """The class the paper publishes for a case: in ``table``, or else in Table 5, then
    Table 3 (the two agree where they overlap); None where it publishes none."""
    for name in (table,) if table else ('table5', 'table3'):
        found = paper.paper_class(name, **case)
        if found is not None:
            return found
    return None


def cells(records: Iterable[RunRecord], table: str | None = None) -> list[dict[str, Any]]:
    """One cell per record, in order, with the paper's class of ``table`` (see
    :func:`published_class`)."""
    out = []
    for record in records:
        case, s = record.case, record.summary
        out.append({**case, 'jump_class': s['jump_class'], 'jump_count': s['jump_count'],
                    'daf': s['daf'], 'paper_class': published_class(case, table),
                    'wheels': [{k: w[k] for k in WHEEL_CELL_FIELDS} for w in s.get('wheels', [])]})
    return out


def is_match(cell: Mapping[str, Any]) -> bool:
    """True when the paper publishes a class for the cell and the model's class equals it."""
    return cell['paper_class'] is not None and str(cell['jump_class']) == str(cell['paper_class'])


def match_count(cells: Iterable[Mapping[str, Any]]) -> tuple[int, int]:
    """``(matches, total)`` over the cells that have a published class."""
    published = [c for c in cells if c['paper_class'] is not None]
    return sum(map(is_match, published)), len(published)


def to_json(cells: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``{"cells": [...], "matches": k, "total": m}`` with the fields of :data:`CELL_FIELDS`
    (and ``wheels``, per wheel, for a vehicle with several)."""
    matches, total = match_count(cells)
    fields = CELL_FIELDS + (('wheels',) if wheel_count(cells) > 1 else ())
    return {'cells': [{f: c[f] for f in fields} for c in cells],
            'matches': matches, 'total': total}


def to_csv(cells: Sequence[Mapping[str, Any]]) -> str:
    """One row per cell, the columns of :data:`CELL_FIELDS` (paper_class empty if unpublished)."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=CELL_FIELDS, extrasaction='ignore',
                            lineterminator='\n')
    writer.writeheader()
    writer.writerows(cells)
    return out.getvalue()


def _daf(value: float | None) -> str:
    """A DAF to two decimals; '–' where the run never reached its analysis window."""
    return '–' if value is None or value != value else f'{value:.2f}'


def _cell_text(cell: Mapping[str, Any]) -> str:
    text = f"{cell['jump_class']} / {cell['paper_class'] or '–'} ({_daf(cell['daf'])})"
    # Bold marks a published cell the model does not reproduce.
    return text if is_match(cell) or cell['paper_class'] is None else f'**{text}**'


def _layout(cells: Sequence[Mapping[str, Any]], column: str, entry) -> list[str]:
    """The paper's layout: a row per amplitude, a column per value of ``column``; each cell's
    text from ``entry(cell)``."""
    amplitudes = sorted({c['amplitude_m'] for c in cells})
    values = sorted({c[column] for c in cells})
    by_case = {(c['amplitude_m'], c[column]): c for c in cells}
    label = COLUMN_LABELS[column]
    lines = ['| amplitude | ' + ' | '.join(label(v) for v in values) + ' |',
             '|---' * (len(values) + 1) + '|']
    for a in amplitudes:
        entries = [entry(by_case[a, v]) if (a, v) in by_case else '' for v in values]
        lines.append(f'| {a * 1e3:g} mm | ' + ' | '.join(entries) + ' |')
    return lines


def to_markdown(cells: Sequence[Mapping[str, Any]], column: str) -> str:
    """The paper's layout: a row per amplitude, a column per value of ``column``.

    Each entry reads ``model / paper (DAF)``; a mismatch is set in bold. The last line gives
    the match count.
    """
    lines = _layout(cells, column, _cell_text)
    matches, total = match_count(cells)
    lines.append('')
    lines.append(f'Entries: model class / paper class (model DAF); bold = mismatch. '
                 f'Matches: {matches}/{total}.')
    return '\n'.join(lines)


def wheel_count(cells: Sequence[Mapping[str, Any]]) -> int:
    """The most wheels any cell reports (1 for the paper's single sprung mass)."""
    return max((len(c.get('wheels', [])) for c in cells), default=1) or 1


def to_markdown_wheels(cells: Sequence[Mapping[str, Any]], column: str) -> str:
    """The paper's layout with every wheel: each entry lists ``class (DAF)`` per wheel, leading
    wheel first, and a legend names the wheels by their offset behind the leading one."""
    lines = _layout(cells, column, lambda cell: ' · '.join(
        f"{w['jump_class']} ({_daf(w['daf'])})" for w in cell['wheels']))
    offsets = next((c['wheels'] for c in cells if c.get('wheels')), [])
    legend = ', '.join(f"w{i + 1} at r = {w['offset_m']:g} m" for i, w in enumerate(offsets))
    lines += ['', f'Entries per wheel, leading first: class (DAF). Wheels: {legend}.']
    return '\n'.join(lines)
