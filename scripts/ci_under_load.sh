#!/usr/bin/env bash
# CI as the gate runs it, from a fresh clone of this checkout's HEAD, with CPU hogs beside it:
# the check that timing-sensitive tests hold on a loaded 2-core machine (issue 25).
#   bash scripts/ci_under_load.sh [RUNS] [HOGS]      (defaults: 3 runs, 2 hogs)
# Each run clones into a new temporary folder (nothing of this checkout's set-up is reused but
# what any machine keeps: pip's download cache; numba's kernel cache is a new folder of the run's
# own, so every run compiles the kernels cold as a new machine does), starts HOGS busy loops, runs
# `CI=true bash .ci/run` without standard input, stops the hogs, and prints one line:
# run, exit code, wall time, the pytest summary line. Exit 0 only if every run passed.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${1:-3}"
HOGS="${2:-2}"
case "$RUNS$HOGS" in *[!0-9]*|'') echo "usage: $0 [RUNS 1-10] [HOGS 0-8]" >&2; exit 2 ;; esac
if [ "$RUNS" -lt 1 ] || [ "$RUNS" -gt 10 ] || [ "$HOGS" -gt 8 ]; then
    echo "ci_under_load: RUNS=$RUNS must be 1-10 and HOGS=$HOGS 0-8" >&2; exit 2
fi
failed=0
hogs=()
stop_hogs() { [ "${#hogs[@]}" -gt 0 ] && kill "${hogs[@]}" 2>/dev/null; hogs=(); }
trap 'stop_hogs' EXIT
for run in $(seq 1 "$RUNS"); do
    dir="$(mktemp -d /tmp/rail_ci.XXXXXX)"
    git clone -q "$ROOT" "$dir/repo"
    commit="$(git -C "$dir/repo" rev-parse --short HEAD)"
    for _ in $(seq 1 "$HOGS"); do (exec yes > /dev/null) & hogs+=("$!"); done
    start=$(date +%s)
    (cd "$dir/repo" && CI=true NUMBA_CACHE_DIR="$dir/numba" bash .ci/run < /dev/null > "$dir/ci.log" 2>&1)
    code=$?
    stop_hogs
    summary="$(grep -E '^(=+ )?[0-9]+ (passed|failed)' "$dir/ci.log" | tail -1)"
    echo "run $run ($commit): exit $code in $(( $(date +%s) - start )) s with $HOGS hogs: $summary (log $dir/ci.log)"
    rm -rf "$dir/repo" "$dir/numba"      # its venv, build and kernels: about 1 GB
    [ "$code" -eq 0 ] || failed=1
done
exit "$failed"
