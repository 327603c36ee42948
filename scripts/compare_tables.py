"""Compare two `rail-mem-study table3|table5 --json` files cell by cell.

usage: python scripts/compare_tables.py BEFORE.json AFTER.json [--rtol R]
Classes and episode counts must be equal; DAFs equal, or within the relative tolerance R.
Prints one line per differing cell and a summary; exit 0 when they agree, 1 when not, 2 on
bad input. Used to show that a restructuring left the published tables as they were.
"""
import argparse
import json
import sys

KEY = ('amplitude_m', 'speed_m_s', 'stiffness_ratio')


def cells(path: str) -> dict:
    with open(path, encoding='utf-8') as fh:
        return {tuple(c[k] for k in KEY): c for c in json.load(fh)['cells']}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('before')
    parser.add_argument('after')
    parser.add_argument('--rtol', type=float, default=0.0, help='relative DAF tolerance (default: exact)')
    args = parser.parse_args()
    try:
        before, after = cells(args.before), cells(args.after)
    except (OSError, ValueError, KeyError) as err:
        print(f'compare_tables: {err}', file=sys.stderr)
        return 2
    differ = 0
    for key in sorted(set(before) | set(after)):
        a, b = before.get(key), after.get(key)
        if a is None or b is None:
            print(f'{key}: only in {"after" if a is None else "before"}')
            differ += 1
            continue
        same_class = (a['jump_class'], a['jump_count']) == (b['jump_class'], b['jump_count'])
        rel = abs(a['daf'] - b['daf']) / abs(a['daf']) if a['daf'] else abs(b['daf'])
        if not same_class or rel > args.rtol:
            print(f'{key}: {a["jump_class"]}/{a["jump_count"]}/{a["daf"]!r} -> '
                  f'{b["jump_class"]}/{b["jump_count"]}/{b["daf"]!r} (DAF rel. {rel:.2e})')
            differ += 1
    print(f'{len(before)} cells compared, {differ} differ')
    return 1 if differ else 0


if __name__ == '__main__':
    sys.exit(main())
