#!/usr/bin/env bash
# The test command: set up this checkout (idempotent) and run the whole test suite.
# Extra arguments go to pytest, e.g. scripts/test.sh -k contact -x
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup_env.sh"
# shellcheck disable=SC1091
. "$ROOT/env.sh"
cd "$ROOT"
python scripts/warm_kernel.py
# pytest exits 5 when it collected nothing: that is a failure here too.
exec python -m pytest -ra "$@"
