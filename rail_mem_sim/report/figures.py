"""PNG plots in the manner of the paper's Figures 3-7 (matplotlib, Agg backend, no display).

- Figs 3 and 4: rail deflection at the contact point against N = v t / lambda, Hertz against
  linearised contact at 90 m/s on a uniform track, moderate (2 mm) and severe (4 mm) amplitude.
- Fig 5: dynamic amplification factor against the stiffness ratio n, one line per amplitude
  of the Table 5 grid.
- Figs 6 and 7: contact force against x - x0 near the transition, one line per n, for the
  smallest and largest amplitude of the Table 5 grid that lose contact in the paper.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from rail_mem_sim.cases.grids import CONTACT_SPEED  # noqa: E402
from rail_mem_sim.study.record import RunRecord  # noqa: E402

#: Wavelengths shown in the zoomed panel of Figs 3 and 4 (ramp-in and first losses of contact).
CONTACT_ZOOM_CYCLES = 12.0
#: Table 5 amplitudes (m) of the force-near-transition plots.
TRANSITION_AMPLITUDES = {'fig6': 1.0e-4, 'fig7': 5.0e-4}
#: Window of travel around x0 shown in Figs 6 and 7 (m).
TRANSITION_WINDOW = (-5.0, 20.0)
DPI = 120


def _figure(title: str, xlabel: str, ylabel: str):
    fig, ax = plt.subplots(figsize=(9.0, 4.5), constrained_layout=True)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def deflection_against_cycles(run: RunRecord) -> tuple[np.ndarray, np.ndarray]:
    """``N = v t / lambda`` and the rail deflection at the contact point (mm, + down)."""
    cfg = run.config
    cycles = cfg['vehicle.speed'] * run.arrays['time'] / cfg['irregularity.wavelength']
    return cycles, 1e3 * run.arrays['rail_deflection_contact']


def plot_deflection(runs: Sequence[RunRecord], path: Path) -> Path:
    """Rail deflection at the contact point at every step against N = v t / lambda.

    One panel per irregularity amplitude; one line per run, labelled by what varies.
    """
    amplitudes = sorted({r.case['amplitude_m'] for r in runs})
    fig, axes = plt.subplots(len(amplitudes), 1, figsize=(9.0, 2.6 * len(amplitudes) + 0.8),
                             constrained_layout=True, squeeze=False, sharex=True)
    fig.suptitle('Rail deflection at the contact point (every solver step)')
    for ax, amplitude in zip(axes[:, 0], amplitudes):
        for run in (r for r in runs if r.case['amplitude_m'] == amplitude):
            c = run.case
            ax.plot(*deflection_against_cycles(run), lw=0.7,
                    label=f"v {c['speed_m_s']:g} m/s, n {c['stiffness_ratio']:g}, "
                          f"{run.config['contact.model']} ({run.summary['jump_class']})")
        ax.set_title(f'a = {amplitude * 1e3:g} mm', fontsize='medium')
        ax.set_ylabel('mm, + down')
        ax.grid(True, alpha=0.3)
        ax.invert_yaxis()  # downward deflection drawn downward
        ax.legend(fontsize='x-small', loc='upper left', bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel('N = v t / λ')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_contact_comparison(runs: Sequence[RunRecord], amplitude: float,
                            path: Path) -> Path:
    """Rail deflection at the contact point against N = v t / lambda, Hertz vs linearised.

    Top: the whole run; bottom: the first :data:`CONTACT_ZOOM_CYCLES` wavelengths, with the
    steps where the Hertz wheel has lost contact shaded.
    """
    fig, (full, zoom) = plt.subplots(2, 1, figsize=(8.0, 7.0), constrained_layout=True)
    fig.suptitle(f'Rail deflection at the contact point, a = {amplitude * 1e3:g} mm, '
                 f'v = {CONTACT_SPEED:g} m/s, uniform track')
    for run in runs:
        if not np.isclose(run.case['amplitude_m'], amplitude):
            continue
        cfg, arr, s = run.config, run.arrays, run.summary
        cycles, deflection = deflection_against_cycles(run)
        if cfg['contact.model'] == 'hertz':
            style = dict(color='tab:red', lw=1.0, zorder=3,
                         label=f"Hertz contact (class {s['jump_class']}, DAF {s['daf']:.2f})")
            lost = ~np.asarray(arr['in_contact'], dtype=bool)
            zoom.fill_between(cycles, 0, 1, where=lost, color='0.85', step='mid',
                              transform=zoom.get_xaxis_transform(), label='Hertz wheel airborne')
        else:
            style = dict(color='tab:blue', lw=0.9, ls='--',
                         label=f"linearised contact (DAF {s['daf']:.2f})")
        full.plot(cycles, deflection, **style)
        zoom.plot(cycles, deflection, **style)
    zoom.set_xlim(0.0, CONTACT_ZOOM_CYCLES)
    for ax, what in ((full, 'whole run'), (zoom, f'first {CONTACT_ZOOM_CYCLES:g} wavelengths')):
        ax.set_title(what, fontsize='medium')
        ax.set_xlabel('N = v t / λ')
        ax.set_ylabel('rail deflection (mm, + down)')
        ax.grid(True, alpha=0.3)
        ax.invert_yaxis()  # downward deflection drawn downward
    zoom.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize='small')
    return _save(fig, path)


def plot_daf_vs_ratio(cells: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """DAF against the stiffness ratio n, one line per amplitude (log-2 axis in n)."""
    fig, ax = _figure('Dynamic amplification factor near the transition, v = 90 m/s',
                      'stiffness ratio n = k2 / k1', 'DAF = max contact force / W')
    for amplitude in sorted({c['amplitude_m'] for c in cells}):
        row = sorted((c['stiffness_ratio'], c['daf']) for c in cells
                     if c['amplitude_m'] == amplitude)
        ax.plot(*zip(*row), marker='o', label=f'a = {amplitude * 1e3:g} mm')
    ax.set_xscale('log', base=2)
    ax.set_xticks(sorted({c['stiffness_ratio'] for c in cells}))
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.legend()
    return _save(fig, path)


def plot_force_near_transition(runs: Sequence[RunRecord], amplitude: float,
                               path: Path) -> Path:
    """Contact force against x - x0 in :data:`TRANSITION_WINDOW`, one line per n."""
    fig, ax = _figure(f'Contact force near the transition, a = {amplitude * 1e3:g} mm, '
                      f'v = 90 m/s', 'x − x0 (m)', 'contact force / W')
    lo, hi = TRANSITION_WINDOW
    for run in sorted(runs, key=lambda r: r.case['stiffness_ratio']):
        if not np.isclose(run.case['amplitude_m'], amplitude):
            continue
        rel = run.arrays['position'] - run.config['transition.position']
        keep = (rel >= lo) & (rel <= hi)
        s = run.summary
        ax.plot(rel[keep], run.arrays['contact_force'][keep] / s['static_load_N'], lw=0.9,
                label=f"n = {run.case['stiffness_ratio']:g} (class {s['jump_class']})")
    ax.axvline(0.0, color='k', lw=0.8, ls=':', label='transition x0')
    ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize='small')
    return _save(fig, path)


def plot_wheel_forces(runs: Sequence[RunRecord], amplitude: float, path: Path) -> Path:
    """Contact force of each wheel (/ its static load) against its own x - x0, one panel per
    stiffness ratio n, for the runs of one amplitude (needs ``wheel_contact_force`` arrays)."""
    chosen = sorted((r for r in runs if np.isclose(r.case['amplitude_m'], amplitude)),
                    key=lambda r: r.case['stiffness_ratio'])
    fig, axes = plt.subplots(len(chosen), 1, figsize=(9.0, 2.4 * len(chosen) + 0.8),
                             constrained_layout=True, squeeze=False, sharex=True)
    fig.suptitle(f'Contact force of each wheel near the transition, a = {amplitude * 1e3:g} mm')
    lo, hi = TRANSITION_WINDOW
    for ax, run in zip(axes[:, 0], chosen):
        forces = run.arrays['wheel_contact_force']
        for i, wheel in enumerate(run.summary['wheels']):
            rel = run.arrays['position'] + wheel['offset_m'] - run.config['transition.position']
            keep = (rel >= lo) & (rel <= hi)
            ax.plot(rel[keep], forces[keep, i] / wheel['static_load_N'], lw=0.8,
                    label=f"wheel {i + 1} (r = {wheel['offset_m']:g} m, class {wheel['jump_class']})")
        ax.axvline(0.0, color='k', lw=0.8, ls=':')
        ax.set_title(f"n = {run.case['stiffness_ratio']:g}", fontsize='medium')
        ax.set_ylabel('force / W_i')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize='x-small')
    axes[-1, 0].set_xlabel('x − x0 of each wheel (m)')
    return _save(fig, path)
