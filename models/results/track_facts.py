#!/usr/bin/env python3
"""What the results pages quote of a run's tip track, from its tip.csv:

    python3 models/results/track_facts.py RUN_DIR [--shift-period P] [--dx 0.2]

prints when the tip starts to move (its first record 2 cells past the first),
the last record, the range of the tip's y and its y at t = 200, the speed (dx
times the slope of x over t) over t = 50-125, 125-200 and 200-300, and the tip
every 100 time units. With a moving window that shifts one column every P time
units (chapter 4: 2000 steps of 0.002, P = 4), x is in material coordinates and
the window's x (x minus the columns shifted, floor(t / P)) is printed beside it.
"""
import csv, sys


def main(args):
    folder = args[0]
    period = float(args[args.index("--shift-period") + 1]) if "--shift-period" in args else None
    dx = float(args[args.index("--dx") + 1]) if "--dx" in args else 0.2
    rows = [r for r in csv.DictReader(open(f"{folder}/tip.csv")) if r["x_tip"]]
    t = [float(r["t"]) for r in rows]
    x = [float(r["x_tip"]) for r in rows]
    y = [float(r["y_tip"]) for r in rows]
    start = next((a for a, b in zip(t, x) if b > x[0] + 2), None)
    print(f"{folder}: starts to move at t = {start}; last record t = {t[-1]:g}, x = {x[-1]:.1f}")
    at200 = [b for a, b in zip(t, y) if a == 200.0]
    print(f"  tip y {min(y):.2f} .. {max(y):.2f}; at t = 200: {at200[0]:.2f}" if at200 else f"  tip y {min(y):.2f} .. {max(y):.2f}")
    for a, b in [(50, 125), (125, 200), (200, 300)]:
        pts = [(p, q) for p, q in zip(t, x) if a <= p <= b]
        if len(pts) >= 2 and pts[-1][0] > pts[0][0]:
            v = dx * (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0])
            print(f"  speed over t = {a}-{b}: {v:.3f}")
    for a, b, c in zip(t, x, y):
        if a % 100 == 0:
            window = f", window x {b - (a // period):.1f}" if period else ""
            print(f"  t = {a:g}: x {b:.1f}{window}, y {c:.2f}")


main(sys.argv[1:])
