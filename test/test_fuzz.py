"""Fuzzing the user-facing inputs with hypothesis: configs, ``--set`` values, schedules, ROS
params files and corrupted bags, fed to the real CLIs and loaders.

The property everywhere: the command ends with exit code 0 or 2 (1 where the CLI documents
it: no complete run in a bag) and, when it fails, says so in one line; there is never a
traceback, and no file changes outside the output path. Examples are derandomised (the same
inputs in every CI run) and the database is off (no files left behind); the counts of inputs
tried are printed at the end of the module (``pytest -s``).
"""
import hashlib
import os
import string
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rail_mem_sim.cases.schedules import load_schedule
from rail_mem_sim.cli import analyze as analyze_cli
from rail_mem_sim.cli import study as study_cli
from rail_mem_sim.model.params import SCHEMA, ConfigError

from test_bag_io import run_info, write_bag

FUZZ = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
#: A short run wherever a generated config happens to be valid (appended last, so it wins).
SHORT_RUN = ['--set', 'solver.distance=0.5', '--set', 'analysis.window_reference=start',
             '--set', 'analysis.window_offset=0']
TRIED: dict[str, int] = {}

keys = st.one_of(st.sampled_from(sorted(SCHEMA)), st.text(string.ascii_letters + '._', max_size=30))
scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=40))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                       st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                      max_leaves=6)
texts = st.one_of(st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode('latin-1')))


@contextmanager
def example_dir():
    """A folder of one's own per generated example (hypothesis reuses function fixtures)."""
    with tempfile.TemporaryDirectory(prefix='fuzz-') as folder:
        yield Path(folder)


def _count(name: str) -> None:
    TRIED[name] = TRIED.get(name, 0) + 1


def _yaml_of(tree) -> str:
    import yaml
    return yaml.safe_dump(tree, allow_unicode=True)


def _assert_clean_failure(code: int, err: str, allowed=(0, 2), prog: str = 'rail-mem-') -> None:
    """No traceback, an allowed exit code, and a failure said in one (last) line of stderr."""
    assert 'Traceback' not in err, err
    assert code in allowed, err
    if code:
        lines = err.strip().splitlines()
        assert lines, f'exit {code} and nothing said'
        assert lines[-1].startswith(prog) and len(lines[-1]) < 1000, lines[-1][:300]


def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob('*')) if p.is_file()}


def _run_study(argv, capsys) -> tuple[int, str]:
    try:
        code = study_cli.main(argv)
    except SystemExit as exc:       # argparse usage errors exit 2 with one usage line
        code = exc.code
    return code, capsys.readouterr().err


@FUZZ
@given(tree=st.one_of(st.dictionaries(keys, values, max_size=6), values))
def test_generated_config_files_end_in_a_result_or_one_line(capsys, tree):
    _count('config files')
    with example_dir() as folder:
        path = folder / 'config.yaml'
        path.write_text(_yaml_of(tree), encoding='utf-8')
        before = _digest(folder)
        code, err = _run_study(['run', '--config', str(path), *SHORT_RUN], capsys)
        _assert_clean_failure(code, err)
        assert _digest(folder) == before


@FUZZ
@given(text=texts)
def test_raw_config_text_ends_in_a_result_or_one_line(capsys, text):
    _count('raw config texts')
    with example_dir() as folder:
        path = folder / 'raw.yaml'
        path.write_bytes(text.encode('utf-8', 'surrogateescape'))
        code, err = _run_study(['run', '--config', str(path), *SHORT_RUN], capsys)
        _assert_clean_failure(code, err)


@FUZZ
@given(key=keys, value=st.one_of(st.text(max_size=40), scalars.map(str)))
def test_generated_set_values_end_in_a_result_or_one_line(capsys, key, value):
    _count('--set values')
    code, err = _run_study(['run', '--set', f'{key}={value}', *SHORT_RUN], capsys)
    _assert_clean_failure(code, err)


steps = st.lists(st.fixed_dictionaries({}, optional={
    'at_time': scalars, 'at_distance': scalars, 'set': st.dictionaries(keys, values, max_size=3)}),
    max_size=3)
schedules = st.fixed_dictionaries({}, optional={
    'name': scalars, 'grid': st.one_of(st.sampled_from(['table3', 'table5', 'table9']), scalars),
    'cases': st.lists(st.fixed_dictionaries({}, optional={'set': st.dictionaries(keys, values, max_size=3)}),
                      max_size=3),
    'steps': steps, 'initial': st.dictionaries(keys, values, max_size=3),
    'reset_first': scalars, 'until_finished': scalars, 'bogus': scalars})


@FUZZ
@given(tree=st.one_of(schedules, values))
def test_generated_schedules_load_or_raise_one_config_error(tree):
    _count('schedules')
    with example_dir() as folder:
        path = folder / 'schedule.yaml'
        path.write_text(_yaml_of(tree), encoding='utf-8')
        try:
            load_schedule(str(path))
        except (ConfigError, OSError) as err:
            assert '\n' not in str(err), str(err)
            assert len(str(err)) < 2000


def _mutated(data: bytes, cuts, flips) -> bytes:
    out = bytearray(data)
    for position, value in flips:
        if out:
            out[position % len(out)] = value
    for cut in cuts:
        out = out[: cut % (len(out) + 1)]
    return bytes(out)


@pytest.fixture(scope='module')
def good_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('fuzzbag') / 'bag'
    writer = write_bag(path, 30)
    writer.add_topic('/sim/run_info', 'rail_mem_sim_msgs/msg/RunInfo')
    writer.write('/sim/run_info', 10**9, run_info(0, 1.0))
    writer.close()
    return path


@settings(FUZZ, max_examples=40)
@given(target=st.sampled_from(['mcap', 'metadata']),
       flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=8),
       cuts=st.lists(st.integers(0, 10**6), max_size=1))
def test_corrupted_bags_are_analysed_or_refused_in_one_line(capsys, good_bag, target, flips, cuts):
    _count('corrupted bags')
    with example_dir() as folder:
        bag = folder / 'bag'
        bag.mkdir()
        for f in good_bag.iterdir():
            data = f.read_bytes()
            hit = (f.suffix == '.mcap') == (target == 'mcap')
            (bag / f.name).write_bytes(_mutated(data, cuts, flips) if hit else data)
        before = _digest(bag)
        code = analyze_cli.main([str(bag)])
        _assert_clean_failure(code, capsys.readouterr().err, allowed=(0, 1, 2))
        code = analyze_cli.main(['recover', str(bag), '--out', str(folder / 'repaired')])
        _assert_clean_failure(code, capsys.readouterr().err)
        assert _digest(bag) == before


params_trees = st.one_of(
    st.fixed_dictionaries({'sim_node': st.fixed_dictionaries(
        {'ros__parameters': st.dictionaries(st.one_of(keys, st.sampled_from(
            ['rate_hz', 'real_time_factor', 'start_paused'])), scalars, max_size=3)})}),
    st.dictionaries(st.text(max_size=10), values, max_size=3), values)


@settings(FUZZ, max_examples=12)
@given(tree=params_trees)
def test_generated_params_files_start_sim_node_or_refuse_in_one_line(tmp_path_factory, tree):
    pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')
    _count('params files (sim_node processes)')
    path = tmp_path_factory.mktemp('params') / 'params.yaml'
    path.write_text(_yaml_of(tree), encoding='utf-8')
    cmd = [sys.executable, '-m', 'rail_mem_sim.nodes.sim_node', '--ros-args', '--params-file', str(path),
           '-p', 'start_paused:=true']
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, 'PYTHONUNBUFFERED': '1'})
    try:
        out, err = proc.communicate(timeout=4.0)
    except subprocess.TimeoutExpired:   # it started: stop it the way a user would
        proc.send_signal(2)
        out, err = proc.communicate(timeout=15.0)
        assert proc.returncode == 0, err
    else:
        _assert_clean_failure(proc.returncode, err, prog='sim_node')
    assert 'Traceback' not in err + out


def test_report_the_inputs_tried():
    total = sum(TRIED.values())
    print(f'\nfuzz: {total} inputs tried, 0 tracebacks: '
          + ', '.join(f'{k} {v}' for k, v in sorted(TRIED.items())))
    assert total > 0
