"""Tables and plots of a sweep's stored rows: any summary field against one or two axes.

Rows are mappings with dotted schema keys, ``status`` and the summary fields of ``run`` (the
rows of :func:`rail_mem_sim.study.sweep.read_rows`). :func:`aggregate` reduces them over
every axis not shown (seeds, say) to one value per point of the shown axes; the field
:data:`JUMP_PROBABILITY` is the share of cases there with loss of contact (``jump_count > 0``).
Data in, text or PNG out: nothing here runs the model.
"""
from __future__ import annotations

import csv
import io
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

#: The derived field: share of the cases at a point that lose contact at least once.
JUMP_PROBABILITY = 'jump_probability'
STATS = ('mean', 'min', 'max')


@dataclass(frozen=True)
class Aggregate:
    """One value of ``field`` per point of the axes ``x`` (and ``y``).

    ``values[(x, y)]`` is the statistic over the successful cases at that point (``y`` is
    None for one axis), ``counts`` how many there are and ``failed`` how many failed.
    """

    field: str
    stat: str
    x: str
    y: str | None
    values: dict[tuple[Any, Any], Any]
    counts: dict[tuple[Any, Any], int]
    failed: dict[tuple[Any, Any], int]

    @property
    def xs(self) -> list:
        return sorted({p[0] for p in self.counts})

    @property
    def ys(self) -> list:
        return sorted({p[1] for p in self.counts}, key=lambda v: (v is None, v))

    @property
    def label(self) -> str:
        return self.field if self.field == JUMP_PROBABILITY else f'{self.stat} {self.field}'


def _reduce(values: list, stat: str) -> Any:
    if not values:
        return None
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return {'mean': lambda v: math.fsum(v) / len(v), 'min': min, 'max': max}[stat](values)
    return Counter(values).most_common(1)[0][0]  # text (a class): the most frequent one


def aggregate(rows: Iterable[Mapping[str, Any]], field: str, x: str, y: str | None = None,
              stat: str = 'mean') -> Aggregate:
    """Reduce ``field`` over the rows at each point of ``x`` (and ``y``); ``stat`` is one of
    :data:`STATS` (text fields take their most frequent value)."""
    groups: dict[tuple[Any, Any], list] = {}
    failed: dict[tuple[Any, Any], int] = {}
    for row in rows:
        point = (row[x], row[y] if y else None)
        groups.setdefault(point, [])
        failed.setdefault(point, 0)
        if row.get('status') != 'ok':
            failed[point] += 1
        elif field == JUMP_PROBABILITY:
            groups[point].append(1.0 if row['jump_count'] > 0 else 0.0)
        elif row.get(field) is not None:
            groups[point].append(row[field])
    how = 'mean' if field == JUMP_PROBABILITY else stat
    return Aggregate(field, how, x, y, {p: _reduce(v, how) for p, v in groups.items()},
                     {p: len(v) for p, v in groups.items()}, failed)


def _text(value: Any) -> str:
    if value is None:
        return '–'
    return f'{value:.4g}' if isinstance(value, float) else str(value)


def to_markdown(agg: Aggregate) -> str:
    """A row per value of ``x``, a column per value of ``y`` (or one column); the last line
    says what the entries are and how many cases failed."""
    ys = agg.ys
    header = [agg.x] + ([f'{agg.y}={_text(v)}' for v in ys] if agg.y else [agg.label])
    lines = ['| ' + ' | '.join(header) + ' |', '|---' * len(header) + '|']
    for xv in agg.xs:
        lines.append(f'| {_text(xv)} | ' + ' | '.join(
            _text(agg.values.get((xv, yv))) for yv in ys) + ' |')
    cases = sum(agg.counts.values())
    lines += ['', f'Entries: {agg.label} over {cases} successful case(s); '
              f'{sum(agg.failed.values())} failed.']
    return '\n'.join(lines)


def to_csv(agg: Aggregate) -> str:
    """One row per point: the axes, the value, the successful and the failed cases."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow([agg.x] + ([agg.y] if agg.y else []) + [agg.label, 'cases', 'failed'])
    for xv in agg.xs:
        for yv in agg.ys:
            if (xv, yv) in agg.counts:
                writer.writerow([xv] + ([yv] if agg.y else []) + [
                    '' if agg.values[xv, yv] is None else agg.values[xv, yv],
                    agg.counts[xv, yv], agg.failed[xv, yv]])
    return out.getvalue()


def plot(agg: Aggregate, path: str | Path, title: str | None = None) -> Path:
    """A line of the value against ``x`` (one axis) or a map over ``x`` and ``y`` (two), PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    if agg.y is None:
        xs = agg.xs
        ax.plot(xs, [np.nan if agg.values[x, None] is None else agg.values[x, None]
                     for x in xs], 'o-')
        ax.set_xlabel(agg.x)
        ax.set_ylabel(agg.label)
        ax.grid(True, alpha=0.3)
    else:
        _draw_map(ax, agg, plt)
    ax.set_title(title or agg.label)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def _draw_map(ax, agg: Aggregate, plt) -> None:
    """Cells of the value over the two axes, their values written in them."""
    import numpy as np
    xs, ys = agg.xs, agg.ys
    grid = np.array([[np.nan if agg.values.get((x, y)) is None else float(agg.values[x, y])
                      for x in xs] for y in ys])
    probability = agg.field == JUMP_PROBABILITY
    image = ax.imshow(grid, origin='lower', aspect='auto', cmap='viridis',
                      vmin=0.0 if probability else None, vmax=1.0 if probability else None)
    plt.colorbar(image, ax=ax, label=agg.label)
    for (j, i), value in np.ndenumerate(grid):
        if np.isfinite(value):
            ax.text(i, j, f'{value:.2g}', ha='center', va='center', color='w', fontsize=8)
    ax.set_xticks(range(len(xs)), [_text(v) for v in xs])
    ax.set_yticks(range(len(ys)), [_text(v) for v in ys])
    ax.set_xlabel(agg.x)
    ax.set_ylabel(agg.y)


def write(agg: Aggregate, path: str | Path) -> Path:
    """The aggregate as ``.md``, ``.csv`` or ``.png`` by the file's suffix."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == '.png':
        return plot(agg, path)
    text = {'.md': to_markdown, '.csv': to_csv}[suffix](agg)
    path.write_text(text if text.endswith('\n') else text + '\n', encoding='utf-8')
    return path


def numeric_fields(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Fields a report can show: those of the first successful row, plus the derived one."""
    ok = next((r for r in rows if r.get('status') == 'ok'), {})
    return [k for k, v in ok.items() if isinstance(v, (int, float, str))] + [JUMP_PROBABILITY]
