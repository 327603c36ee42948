"""The impacts of wheel flats and dips in a sweep's rows (issue 20, docs/SWEEPS.md): short real
cases into a real store and read back, their impact columns equal to the run JSON's impacts;
the shipped sweep files and sweep-report pick them; the Jenkins P2 beside a vee's P2."""
import math

import pytest

from rail_mem_sim.cli import study as cli
from rail_mem_sim.paths import share_path
from rail_mem_sim.report import sweeps as report
from rail_mem_sim.study import sweep
from rail_mem_sim.study.record import DIP_COLUMNS, IMPACT_COLUMNS, IMPACT_TYPES
from rail_mem_sim.study.runner import simulate

# One impact, analysed from the start: the flat first meets the rail at 0.5 m, the vee lies
# over [0.5, 0.9] m; each run ends after the impact's window (10 ms after a flat, 22 ms after
# a dip) and before the wheel turns again (2 pi R = 2.89 m).
SHORT = {'irregularity.amplitude': 0.0, 'analysis.window_reference': 'start',
         'analysis.window_offset': 0.0, 'analysis.sustained_window': 0.0}
FLAT = {**SHORT, 'wheel.flat_position': 0.5, 'solver.distance': 1.2}
VEE = {**SHORT, 'irregularity.kind': 'none', 'irregularity.dip_shape': 'vee',
       'irregularity.dip_depth': 1.0e-3, 'irregularity.dip_length': 0.4,
       'irregularity.dip_position': 0.5, 'solver.distance': 1.5}


def _store(folder, tree):
    """The cases of ``tree`` run and stored (as ``sweep`` does, without its cluster); the
    rows read back from the Parquet parts, and the run JSON of each case."""
    spec = sweep.parse_spec(tree, 'test.yaml')
    cases = sweep.expand(spec)
    with sweep.ResultStore(folder, meta=sweep.sweep_meta(spec, cases)) as store:
        for case in cases:
            store.add(sweep.run_case(case))
    summaries = [simulate(case.config)[0].summary for case in cases]
    return sweep.read_rows(folder), summaries


def _same(stored, entry):
    if entry is None or (isinstance(entry, float) and math.isnan(entry)):
        return stored is None
    return stored == entry


def test_flat_impacts_are_row_columns_equal_to_the_run_json(tmp_path, capsys):
    axes = {'wheel.flat_length': [0.0, 0.05], 'vehicle.speed': [5.0, 30.0]}
    rows, summaries = _store(tmp_path, {'base': FLAT, 'axes': axes, 'report': {
        'field': 'impact_peak_force_N', 'x': 'vehicle.speed', 'y': 'wheel.flat_length'}})
    assert [r['status'] for r in rows] == ['ok'] * 4
    for row, summary in zip(rows, summaries):
        assert set(IMPACT_TYPES) <= set(row)
        if row['wheel.flat_length'] == 0.0:          # no defect: every impact column null
            assert all(row[c] is None for c in IMPACT_TYPES)
            assert 'impacts' not in summary['wheels'][0]
            continue
        (first,) = summary['wheels'][0]['impacts']
        assert row['impact_wheel'] == 0 and row['impact_count'] == 1
        for column, (key, _) in IMPACT_COLUMNS.items():
            assert _same(row[column], first[key]), column
        assert all(row[c] is None for c in DIP_COLUMNS)     # a flat has no P1, P2
    lost = {r['vehicle.speed']: r['impact_contact_lost'] for r in rows if r['impact_kind']}
    assert lost == {5.0: False, 30.0: True}   # the 50 mm flat jumps from 8.3 m/s (RESULTS)

    assert cli.main(['sweep-report', str(tmp_path)]) == 0    # the sweep file's field
    out = capsys.readouterr().out
    peak = next(r for r in rows if r['impact_kind'] and r['vehicle.speed'] == 30.0)
    assert out.startswith('| vehicle.speed | wheel.flat_length=0 | wheel.flat_length=0.05 |')
    assert f"| 30 | – | {peak['impact_peak_force_N']:.4g} |" in out
    assert 'mean impact_peak_force_N over 2 successful case(s)' in out
    assert cli.main(['sweep-report', str(tmp_path), '--lines', '--out',
                     str(tmp_path / 'flat.png')]) == 0
    assert (tmp_path / 'flat.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert cli.main(['sweep-report', str(tmp_path), '--jenkins', '2.5e7,154,1.85e4']) == 2
    assert 'has no vee dip' in capsys.readouterr().err


def test_vee_p1_p2_are_row_columns_and_the_report_sets_jenkins_beside_p2(tmp_path, capsys):
    rows, summaries = _store(tmp_path, {'base': VEE, 'axes': {'vehicle.speed': [20.0]},
                                        'report': {'field': 'p2_N', 'x': 'vehicle.speed'}})
    (row,), (summary,) = rows, summaries
    (dip,) = summary['wheels'][0]['impacts']
    assert dip['kind'] == 'dip' and row['impact_kind'] == 'dip'
    for column, (key, _) in {**IMPACT_COLUMNS, **DIP_COLUMNS}.items():
        assert _same(row[column], dip[key]), column
    assert row['p1_N'] > row['static_load_N'] and row['p2_N'] > row['static_load_N']

    assert cli.main(['sweep-report', str(tmp_path), '--jenkins', '2.5e7,154,1.85e4']) == 0
    out = capsys.readouterr().out
    jenkins = report.jenkins_p2(row['static_load_N'], 4.0 * 1e-3 / 0.4, 20.0,
                                row['vehicle.wheelset_mass'], 2.5e7, 154.0, 1.85e4)
    assert out.splitlines()[0] == '| vehicle.speed | mean p2_N | Jenkins P2 |'
    assert f"| 20 | {row['p2_N']:.4g} | {jenkins:.4g} |" in out
    assert cli.main(['sweep-report', str(tmp_path), '--jenkins', '2.5e7,154,1.85e4', '--out',
                     str(tmp_path / 'vee.png'), '--title', r'$\frac{$ P2']) == 0   # plain text
    assert (tmp_path / 'vee.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    with pytest.raises(SystemExit) as bad:                  # argparse: usage and one line
        cli.main(['sweep-report', str(tmp_path), '--jenkins', '0,154,1.85e4'])
    assert bad.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].endswith(
        'argument --jenkins: K_t 0 is out of range: allowed [100000, 1e+11] N/m')


def test_jenkins_p2_is_the_formula_of_model_17():
    # no track mass or damping: P0 + 2a v sqrt(K_t M_u)
    assert report.jenkins_p2(3.0e4, 0.01, 20.0, 900.0, 1.0e8, 0.0, 0.0) == \
        pytest.approx(3.0e4 + 0.01 * 20.0 * math.sqrt(1.0e8 * 900.0), rel=1e-12)
    # docs/RESULTS.md's Winkler track equivalents, 940 kg, 31.78 kN: 38.3 kN at 5 m/s,
    # 161.4 kN at 100 m/s (as published there, to their 0.1 kN)
    for speed, published in ((5.0, 38.3e3), (100.0, 161.4e3)):
        assert report.jenkins_p2(31784.4, 0.01, speed, 940.0, 2.5e7, 154.0, 1.85e4) == \
            pytest.approx(published, abs=50.0)


def test_shipped_defect_sweeps_report_the_impact_columns(tmp_path, capsys):
    folder = share_path('config', 'sweeps')
    flat = sweep.load_spec(folder / 'flat_impact_speed.yaml').report
    vee = sweep.load_spec(folder / 'vee_joint_speed.yaml').report
    assert flat == {'field': 'impact_peak_force_N', 'x': 'vehicle.speed',
                    'y': 'wheel.flat_length'}
    assert vee == {'field': 'p2_N', 'x': 'vehicle.speed'}
    assert {flat['field'], vee['field']} <= set(sweep.SUMMARY_TYPES)
    # --set puts every case on the ballasted track; an axis is refused in one line
    path = str(folder / 'vee_joint_speed.yaml')
    assert cli.main(['sweep', path, '--out', str(tmp_path / 'v'), '--dry-run',
                     '--set', 'track.support=sleepers']) == 0
    assert '20 cases' in capsys.readouterr().err
    assert cli.main(['sweep', path, '--out', str(tmp_path / 'v'), '--dry-run',
                     '--set', 'vehicle.speed=30']) == 2
    err = capsys.readouterr().err
    assert 'vehicle.speed is one of its axes' in err and len(err.strip().splitlines()) == 1
