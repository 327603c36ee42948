"""Per-wheel summaries and tables: each wheel judged on its own stretch of track, the top level
the leading wheel's, or for several wheels the worst (DAF, class) and the sum (episodes)."""
import numpy as np
import pytest

from rail_mem_sim.model.params import load_config
from rail_mem_sim.report import tables
from rail_mem_sim.study.record import RunRecord
from rail_mem_sim.study.runner import summarize_wheels

CONFIG = load_config(overrides=['analysis.window_reference=start', 'analysis.window_offset=0',
                                'analysis.sustained_window=1', 'solver.distance=10'])


def two_wheel_arrays():
    position = np.linspace(0.05, 10.0, 200)
    lead = np.full(200, 30e3)
    trail = np.full(200, 30e3)
    trail[50:55] = 0.0            # one loss of contact of the trailing wheel
    lead[120] = 60e3              # the leading wheel's peak
    forces = np.column_stack([lead, trail])
    return {'time': position / 90.0, 'position': position, 'contact_force': lead,
            'in_contact': lead > 0, 'wheel_contact_force': forces, 'wheel_in_contact': forces > 0}


def test_one_wheel_keeps_the_papers_summary_and_lists_itself():
    arrays = two_wheel_arrays()
    del arrays['wheel_contact_force'], arrays['wheel_in_contact']
    summary = summarize_wheels(CONFIG, arrays, [0.0], [30e3])
    assert summary['daf'] == pytest.approx(2.0) and summary['jump_class'] == '0'
    assert summary['wheels'] == [{'offset_m': 0.0, 'static_load_N': 30e3, 'max_contact_force_N': 60e3,
                                  'min_contact_force_N': 30e3, 'daf': summary['daf'], 'jump_count': 0,
                                  'jump_class': '0', 'jump_positions_m': []}]


def test_several_wheels_give_the_worst_class_and_daf_and_the_summed_count():
    summary = summarize_wheels(CONFIG, two_wheel_arrays(), [0.0, -2.5], [30e3, 30e3])
    lead, trail = summary['wheels']
    assert lead['jump_count'] == 0 and trail['jump_count'] == 1
    # the trailing wheel is 2.5 m behind: it lost contact at x = s - 2.5
    assert trail['jump_positions_m'] == pytest.approx([two_wheel_arrays()['position'][50] - 2.5])
    assert summary['jump_count'] == 1 and summary['jump_class'] == '1'
    assert summary['daf'] == pytest.approx(2.0) and summary['static_load_N'] == 30e3
    assert summary['min_contact_force_N'] == 0.0


def test_the_wheel_table_lists_every_wheel_and_json_carries_them():
    summary = summarize_wheels(CONFIG, two_wheel_arrays(), [0.0, -2.5], [30e3, 30e3])
    record = RunRecord({**CONFIG, 'transition.stiffness_ratio': 8.0, 'irregularity.amplitude': 1e-4}, summary)
    cells = tables.cells([record], 'table5')
    assert tables.wheel_count(cells) == 2
    text = tables.to_markdown_wheels(cells, 'stiffness_ratio')
    assert '0 (2.00) · 1 (1.00)' in text and 'w2 at r = -2.5 m' in text
    assert tables.to_json(cells)['cells'][0]['wheels'][1]['jump_class'] == '1'


def test_a_half_car_run_reports_four_wheels_and_plots_their_forces(tmp_path):
    from rail_mem_sim.report import figures
    from rail_mem_sim.study.runner import simulate
    config = load_config(overrides=['vehicle.model=half_car', 'transition.position=12',
                                    'transition.stiffness_ratio=8', 'solver.distance=40'])
    record, _ = simulate(config, ('position', 'wheel_contact_force'))
    wheels = record.summary['wheels']
    assert [w['offset_m'] for w in wheels] == [0.0, -2.5, -17.5, -20.0]
    assert record.summary['daf'] == max(w['daf'] for w in wheels)
    assert record.arrays['wheel_contact_force'].shape == (record.summary['steps'], 4)
    path = figures.plot_wheel_forces([record], config['irregularity.amplitude'], tmp_path / 'w.png')
    assert path.stat().st_size > 10_000
