"""The jump classes the paper publishes, as data (the one source of truth for comparisons).

Ang, Dai, Tran and Luong (2014), "Analysis of high-speed rail accounting for jumping wheel
phenomenon": Table 3 (uniform foundation, classes by irregularity amplitude and speed) and
Table 5 (stiffness transition at 90 m/s, classes by amplitude and stiffness ratio n = k2/k1).

A class is ``"0"`` (no loss of contact), a positive count such as ``"2"`` (that many separate
loss-of-contact episodes) or ``"S"`` (the wheel keeps losing contact to the end of the run).
Both the study CLI and the bag analysis look cells up here; nothing else restates them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PaperCell:
    """One published cell: a case of the grid and the jump class the paper reports for it."""

    amplitude_m: float
    speed_m_s: float
    stiffness_ratio: float
    jump_class: str


def _table(speeds, ratios, rows) -> tuple[PaperCell, ...]:
    """Expand ``{amplitude: classes}`` over the speeds x stiffness ratios of a table."""
    cases = [(v, n) for v in speeds for n in ratios]
    return tuple(PaperCell(a, v, n, c)
                 for a, classes in rows.items()
                 for (v, n), c in zip(cases, classes, strict=True))


#: Table 3: uniform foundation (n = 1), wavelength 1 m; columns are speeds 50, 70, 90 m/s.
TABLE3: tuple[PaperCell, ...] = _table((50.0, 70.0, 90.0), (1.0,), {
    0.05e-3: ('0', '0', '0'),
    2.0e-3: ('0', '0', 'S'),
    4.0e-3: ('S', 'S', 'S'),
})

#: Table 5: transition at 90 m/s; columns are stiffness ratios n = 1, 2, 4, 8, 16.
TABLE5: tuple[PaperCell, ...] = _table((90.0,), (1.0, 2.0, 4.0, 8.0, 16.0), {
    0.05e-3: ('0', '0', '0', '0', '0'),
    0.10e-3: ('0', '0', '0', '2', 'S'),
    0.30e-3: ('0', '0', '0', 'S', 'S'),
    0.50e-3: ('0', '0', '1', 'S', 'S'),
})

TABLES: dict[str, tuple[PaperCell, ...]] = {'table3': TABLE3, 'table5': TABLE5}


def _same(a: float, b: float) -> bool:
    # Grid values come from YAML (e.g. 5.0e-5 vs 0.05e-3): equal up to round-off.
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def paper_class(table: str, amplitude_m: float, speed_m_s: float,
                stiffness_ratio: float) -> str | None:
    """The paper's class for a case of ``table`` ("table3"/"table5"), or None if not published."""
    for cell in TABLES[table]:
        if (_same(cell.amplitude_m, amplitude_m) and _same(cell.speed_m_s, speed_m_s)
                and _same(cell.stiffness_ratio, stiffness_ratio)):
            return cell.jump_class
    return None
