"""scripts/setup_env.sh: what it does when build tools are missing, and that it is idempotent."""
from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / 'scripts' / 'setup_env.sh'


def _tool_dir(tmp_path: Path, leave_out: set[str]) -> Path:
    """A PATH directory with the basic tools the script uses, minus ``leave_out``."""
    bin_dir = tmp_path / 'bin'
    bin_dir.mkdir()
    for tool in ('bash', 'cat', 'cut', 'dirname', 'id', 'sha256sum', 'grep', 'sed', 'find', 'sort',
                 'xargs', 'wc', 'rm', 'mkdir', 'tail', 'python3', 'cmake', 'c++', 'g++', 'make'):
        found = shutil.which(tool)
        if tool not in leave_out and found:
            (bin_dir / tool).symlink_to(os.path.realpath(found) if tool != 'python3' else found)
    return bin_dir


def _run(path: Path, extra_env: dict[str, str]) -> subprocess.CompletedProcess:
    env = {'PATH': str(path), 'HOME': os.environ.get('HOME', '/root'), **extra_env}
    return subprocess.run(['bash', str(SCRIPT)], capture_output=True, text=True, env=env,
                          timeout=120, stdin=subprocess.DEVNULL)


def test_missing_compiler_and_cmake_are_named_with_the_fix(tmp_path):
    done = _run(_tool_dir(tmp_path, {'cmake', 'c++', 'g++'}), {'RAIL_MEM_SIM_NO_APT': '1'})
    assert done.returncode != 0
    message = done.stderr
    assert 'missing: cmake g++' in message, message
    assert 'apt-get install cmake g++' in message, message


def _setup() -> subprocess.CompletedProcess:
    return subprocess.run(['bash', str(SCRIPT)], capture_output=True, text=True, timeout=600,
                          stdin=subprocess.DEVNULL)


def test_second_run_is_fast_and_changes_nothing():
    # The first run brings the checkout up to date (normally already done by scripts/test.sh).
    assert _setup().returncode == 0
    stamp = ROOT / 'install' / '.inputs.sha256'
    before = stamp.stat().st_mtime
    started = time.monotonic()
    done = _setup()
    elapsed = time.monotonic() - started
    assert done.returncode == 0, done.stderr
    assert 'building' not in done.stderr and 'installing' not in done.stderr, done.stderr
    assert stamp.stat().st_mtime == before
    assert elapsed < 30.0, f'a set-up run on a ready checkout took {elapsed:.1f} s'
