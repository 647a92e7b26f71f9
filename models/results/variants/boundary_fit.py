#!/usr/bin/env python3
"""The coarsening of a grain-growth run, from its totals.csv:

    python3 models/results/variants/boundary_fit.py RUN_DIR

The column `grains` is the integral of sum_i eta_i^2, which is 1 inside the
grains and lower on their boundaries, so (area - integral) is proportional to
the boundaries' total length. Prints it at a few times and the exponent of its
power law over windows of t (a least-squares fit of log against log): parabolic
growth, mean grain area proportional to t, gives a length falling as t^(-1/2).
"""
import csv, json, math, sys


def main(folder):
    rows = list(csv.DictReader(open(f"{folder}/totals.csv")))
    summary = json.load(open(f"{folder}/summary.json"))
    area = summary["nx"] * summary["dx"] * summary["ny"] * summary["dy"]
    pts = [(float(r["t"]), area - float(r["grains"])) for r in rows if float(r["t"]) > 0]
    t_end = pts[-1][0]
    print(f"{folder}: area {area:g}, boundary measure (area - integral of sum eta^2):")
    for t, b in pts:
        if t in (50, 100, 200, 400, 800, 1600) or t == t_end:
            print(f"  t = {t:g}: {b:.1f}")
    windows = [(50, 200), (200, 500), (500, 1000), (1000, 2000)]
    for lo, hi in windows:
        p = [(math.log(t), math.log(b)) for t, b in pts if lo <= t <= hi]
        if len(p) < 3:
            continue
        n = len(p)
        mx = sum(a for a, _ in p) / n
        my = sum(b for _, b in p) / n
        k = sum((a - mx) * (b - my) for a, b in p) / sum((a - mx) ** 2 for a, _ in p)
        print(f"  exponent over t = {lo}..{hi}: {k:.3f}")


if __name__ == "__main__":
    main(sys.argv[1])
