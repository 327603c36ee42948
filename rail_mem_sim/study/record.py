"""The one record of a finished run, whether simulated here or read back from a bag."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rail_mem_sim.cases.grids import case_label


@dataclass
class RunRecord:
    """A run: its configuration, its summary and the per-step arrays that were kept.

    Attributes
    ----------
    config
        The validated flat configuration (dotted keys) in force for the run.
    summary
        :func:`rail_mem_sim.model.jumps.summarize` over the analysis window (the JSON of
        ``rail-mem-study run``): ``daf``, ``jump_count``, ``jump_class``, ``static_load_N``, ...
    arrays
        Per-step arrays by :class:`~rail_mem_sim.model.solver.StepBatch` field name (SI units).
    source
        Where the run comes from: ``'study'`` or ``'BAG run N'``.
    """

    config: dict[str, Any]
    summary: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = 'study'

    @property
    def case(self) -> dict[str, float]:
        """The run's grid coordinates: ``amplitude_m``, ``speed_m_s``, ``stiffness_ratio``."""
        return case_label(self.config)
