#!/usr/bin/env python3
"""The regime diagram of chapter-4 runs: where along the load alpha * gamma each
run is straight, leaves its row and forks.

    python3 models/results/ch4/regime.py LABEL:ALPHA:RUN_DIR ... [--svg FILE]

For each run (its tip.csv, whose `gamma` column is the scheduled amplitude): the
onset, the first record, 100 time units or more after the tip first moved 5 cells,
whose phase-field tip y is more than 2 cells off the median of the records 20 to
100 time units before it (a straight crack that drifts slowly is not an onset);
the first record with two or more branches; and the load alpha * gamma at each
(the load range is that of t >= 20, after the start-up's rise). Prints a markdown table; with --svg, draws one bar per run
along alpha * gamma (70 to 200; loads beyond sit at the edge): straight up to the
onset, then off its row until the first fork, then forked, with the thesis' three
cases marked at alpha = 0.25.
"""
import csv
import statistics
import sys

# The thesis' cases, as alpha * gamma with the calibrated alpha = 0.25.
THESIS = [(0.25 * 350, "350 straight"), (0.25 * 464, "464 onset"), (0.25 * 545, "545 oscillating")]


def measure(label, alpha, folder):
    rows = [r for r in csv.DictReader(open(f"{folder}/tip.csv")) if r["x_tip"]]
    if not rows:
        sys.exit(f"{folder}/tip.csv: no tip records")
    if "gamma" not in rows[0]:
        sys.exit(f"{folder}/tip.csv: no gamma column (a scene without a gamma schedule)")
    t = [float(r["t"]) for r in rows]
    x = [float(r["x_tip"]) for r in rows]
    y = [float(r["y_tip"]) for r in rows]
    b = [int(r["branches"]) for r in rows]
    g = [alpha * float(r["gamma"]) for r in rows]
    moved = next((k for k in range(len(x)) if x[k] > x[0] + 5), None)
    steady = [gg for tt, gg in zip(t, g) if tt >= 20] or g
    out = {"label": label, "alpha": alpha, "load": (min(steady), max(steady)), "t_end": t[-1]}
    if moved is None:
        out["row"] = None
        return out
    t0 = t[moved]
    out["row"] = statistics.median([yy for tt, yy in zip(t, y) if t0 <= tt <= t0 + 100])

    def off(k):
        before = [y[j] for j in range(k) if t[k] - 100 <= t[j] <= t[k] - 20]
        return before and abs(y[k] - statistics.median(before)) > 2

    onset = next((k for k in range(moved, len(t)) if t[k] >= t0 + 100 and off(k)), None)
    fork = next((k for k in range(moved, len(t)) if b[k] >= 2), None)
    out["onset"] = None if onset is None else (t[onset], x[onset], g[onset])
    out["fork"] = None if fork is None else (t[fork], x[fork], g[fork])
    # the load the straight crack has held: up to the onset, else to the end
    out["straight_to"] = g[onset] if onset is not None else max(g)
    return out


def table(runs):
    lines = [
        "| run | alpha | load alpha gamma | row y (100 time units after the tip moved) | straight up to | leaves its row (t, x, alpha gamma) | first fork (t, x, alpha gamma) |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in runs:
        lo, hi = m["load"]
        load = f"{lo:.1f}" if abs(hi - lo) < 1e-9 else f"{lo:.1f} .. {hi:.1f}"
        if m["row"] is None:
            lines.append(f"| {m['label']} | {m['alpha']} | {load} | tip did not move | | | |")
            continue
        fmt = lambda e: "none" if e is None else f"t = {e[0]:.0f}, x = {e[1]:.0f}, {e[2]:.1f}"
        lines.append(
            f"| {m['label']} | {m['alpha']} | {load} | {m['row']:.2f} | {m['straight_to']:.1f} | {fmt(m['onset'])} | {fmt(m['fork'])} |"
        )
    return "\n".join(lines)


def svg(runs, path):
    lo, hi = 70.0, 200.0
    w, left, top, bar = 900, 300, 40, 22
    h = top + bar * len(runs) + 70
    sx = lambda v: left + (min(max(v, lo), hi) - lo) / (hi - lo) * (w - left - 20)
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
        f'<rect width="{w}" height="{h}" fill="white"/>',
        f'<text x="{left}" y="20">load alpha gamma: straight (green), off its row (orange), forked (red)</text>',
    ]
    for k, m in enumerate(runs):
        yb = top + k * bar
        out.append(f'<text x="5" y="{yb + 15}">{m["label"]}</text>')
        a, z = m["load"]
        if m["row"] is None:
            continue
        fk = m["fork"][2] if m["fork"] else z
        # a fork without (or before) leaving the row ends the straight part itself
        on = min(m["onset"][2], fk) if m["onset"] else fk
        segs = [(a, on, "#3a3"), (on, fk, "#e90"), (fk, z, "#d22")]
        for s, e, c in segs:
            if e > s:
                out.append(f'<rect x="{sx(s):.1f}" y="{yb + 3}" width="{sx(e) - sx(s):.1f}" height="{bar - 6}" fill="{c}"/>')
        if abs(z - a) < 1e-9:  # a constant load: a mark
            c = "#d22" if m["fork"] else ("#e90" if m["onset"] else "#3a3")
            out.append(f'<rect x="{sx(a) - 3:.1f}" y="{yb + 3}" width="6" height="{bar - 6}" fill="{c}"/>')
    base = top + bar * len(runs) + 5
    for v in range(int(lo), int(hi) + 1, 10):
        out.append(f'<line x1="{sx(v):.1f}" y1="{top}" x2="{sx(v):.1f}" y2="{base}" stroke="#ccc"/>')
        out.append(f'<text x="{sx(v) - 10:.1f}" y="{base + 15}">{v}</text>')
    for v, name in THESIS:
        out.append(f'<line x1="{sx(v):.1f}" y1="{top}" x2="{sx(v):.1f}" y2="{base}" stroke="black" stroke-dasharray="4,3"/>')
        out.append(f'<text x="{sx(v) - 30:.1f}" y="{base + 32}">thesis {name}</text>')
    out.append("</svg>")
    open(path, "w").write("\n".join(out) + "\n")


def main(args):
    path = None
    if "--svg" in args:
        k = args.index("--svg")
        if k + 1 >= len(args):
            sys.exit("--svg takes a file name")
        path = args[k + 1]
        args = args[:k] + args[k + 2 :]
    runs = []
    for a in args:
        if a.count(":") < 2:
            sys.exit(f"{a}: expected LABEL:ALPHA:RUN_DIR")
        label, alpha, folder = a.rsplit(":", 2)
        runs.append(measure(label, float(alpha), folder))
    if not runs:
        sys.exit("usage: regime.py LABEL:ALPHA:RUN_DIR ... [--svg FILE]")
    print(table(runs))
    if path:
        svg(runs, path)


if __name__ == "__main__":
    main(sys.argv[1:])
