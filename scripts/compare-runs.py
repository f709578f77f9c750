#!/usr/bin/env python3
"""Compare two runs.csv tables of the same study run by run: what an arrest rule may move
(steps, wall time, the arrest window, end-of-run energies) against what it must not (status,
broken-bond counts, the crack's extent and branches, the front's distance).

    scripts/compare-runs.py results/NAME/runs.csv OTHER/runs.csv [--only-status arrested]
"""
import csv
import sys

MUST_MATCH = ["status", "broken_bonds", "branch_broken", "off_crack_broken", "crack_bonds", "crack_y_extent_m", "branches", "max_branches", "run_distance_m"]


def key(r):
    sweep = tuple((c, v) for c, v in sorted(r.items()) if c.startswith("sweep."))
    return (r.get("level"), r.get("realisation"), r.get("crack"), sweep, r.get("lattice"))


def main():
    args = sys.argv[1:]
    only = None
    if "--only-status" in args:
        i = args.index("--only-status")
        only = args[i + 1]
        del args[i : i + 2]
    a = {key(r): r for r in csv.DictReader(open(args[0]))}
    b = {key(r): r for r in csv.DictReader(open(args[1]))}
    common = [k for k in a if k in b and (only is None or a[k]["status"] == only)]
    changed = {c: 0 for c in MUST_MATCH}
    moved = []
    steps_a = steps_b = wall_a = wall_b = 0.0
    for k in common:
        ra, rb = a[k], b[k]
        steps_a += float(ra["steps"])
        steps_b += float(rb["steps"])
        wall_a += float(ra.get("wall_s") or 0)
        wall_b += float(rb.get("wall_s") or 0)
        diff = [c for c in MUST_MATCH if c in ra and ra[c] != rb.get(c)]
        for c in diff:
            changed[c] += 1
        if diff:
            moved.append((k, {c: (ra[c], rb.get(c)) for c in diff}))
    print(f"runs compared: {len(common)} (of {len(a)}){' with status ' + only if only else ''}")
    for c in MUST_MATCH:
        print(f"  {c} changed: {changed[c]}")
    print(f"  steps: {steps_a:.0f} -> {steps_b:.0f} ({100 * (1 - steps_b / max(steps_a, 1)):.1f} % saved)")
    print(f"  run wall s: {wall_a:.1f} -> {wall_b:.1f}")
    for k, d in moved[:20]:
        print("  moved:", k, d)
    return 1 if moved else 0


if __name__ == "__main__":
    sys.exit(main())
