#!/usr/bin/env python3
"""How a chapter-4 crack leaves its straight path, from a run's tip record:

    python3 models/results/ch4/readings/swing.py RUN_DIR... [--from T0] [--shift-period 4]

For each run: the straight path's row (the median phase-field tip y over
t = T0 .. T0 + 100, T0 = 500 unless given), the onset (the first record from T0 on
whose tip y is more than 2 cells from that row), the first record with two or
more branches, when the tip record reaches the edge of the window (y < 5 or
y > 195, the region beside an edge broke), and the swing between the onset and
the first branch: its turning points (the local extremes of tip y), the largest
distance from the row, and the mean spacing in x of successive turning points of
one side (a period, in columns of strip). A swing whose largest distance stays
below the strip's half-width while no branch forms, to the end of the run, is
what the document calls an oscillation; the last line for each run says
whether that happened.
"""
import csv, statistics, sys


def opt(args, name, default):
    return float(args[args.index(name) + 1]) if name in args else default


def main(args):
    t0 = opt(args, "--from", 500.0)
    period = opt(args, "--shift-period", 4.0)
    skip = {"--from", "--shift-period"}
    folders = [a for i, a in enumerate(args) if a not in skip and (i == 0 or args[i - 1] not in skip)]
    for folder in folders:
        rows = [r for r in csv.DictReader(open(f"{folder}/tip.csv")) if r["x_tip"]]
        t = [float(r["t"]) for r in rows]
        x = [float(r["x_tip"]) for r in rows]
        y = [float(r["y_tip"]) for r in rows]
        b = [int(r["branches"]) for r in rows]
        ref = [yy for tt, yy in zip(t, y) if t0 <= tt <= t0 + 100]
        if not ref:
            print(f"{folder}: no records over t = {t0:g} .. {t0 + 100:g}")
            continue
        row = statistics.median(ref)
        onset = next((k for k, tt in enumerate(t) if tt >= t0 and abs(y[k] - row) > 2), None)
        branch = next((k for k, tt in enumerate(t) if tt >= t0 and b[k] >= 2), None)
        edge = next((k for k, tt in enumerate(t) if y[k] < 5 or y[k] > 195), None)
        print(f"{folder}: row y {row:.2f}; last record t = {t[-1]:g}")
        if onset is None:
            print("  straight to the end")
            continue
        print(f"  onset t = {t[onset]:g}, x = {x[onset]:.0f} (window x {x[onset] - t[onset] // period:.0f})")
        if branch is not None:
            print(f"  first branch t = {t[branch]:g}, x = {x[branch]:.0f}")
        if edge is not None:
            print(f"  the tip record reaches the edge at t = {t[edge]:g}")
        stop = min(k for k in (branch, edge, len(t)) if k is not None)
        seg = list(range(max(onset - 5, 0), stop))
        turns = [k for k in seg[1:-1] if (y[k] - y[k - 1]) * (y[k + 1] - y[k]) < 0 and abs(y[k] - row) > 1]
        print("  turning points (t, x, y): " + ", ".join(f"({t[k]:g}, {x[k]:.0f}, {y[k]:.1f})" for k in turns[:12]))
        if seg:
            print(f"  largest distance from the row before a branch or the edge: {max(abs(y[k] - row) for k in seg):.1f}")
        ups = [x[k] for k in turns if y[k] > row]
        downs = [x[k] for k in turns if y[k] < row]
        spans = [q - p for s in (ups, downs) for p, q in zip(s, s[1:])]
        if spans:
            print(f"  period {statistics.mean(spans):.0f} columns ({len(spans)} spans)")
        steady = branch is None and edge is None
        print(f"  {'oscillating to the end' if steady else 'not a steady oscillation'}")


main(sys.argv[1:])
