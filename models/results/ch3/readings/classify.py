#!/usr/bin/env python3
"""Shape and speed of a chapter-3 run to t = 160 from its folder, as the reading
tables say them: crack speed (summary.json's fit over the steady part), then
`straight` (tip within 2 cells of its first row, one branch), `branched at t ~ T`
(two or more branches in at least a tenth of the samples; T the first of them) or
`other (tip y moves N cells)`, and `slowing (a -> b)` where the speed over
t = 120..160 is below 0.85 of that over t = 60..100.

    python3 classify.py RUN_DIR...
"""
import csv, json, sys


def slope(rows, t0, t1, dx=0.2):
    pts = [(t, x) for t, x, _, _ in rows if t0 <= t <= t1]
    if len(pts) < 3:
        return None
    n = len(pts)
    mt = sum(t for t, _ in pts) / n
    mx = sum(x for _, x in pts) / n
    stt = sum((t - mt) ** 2 for t, _ in pts)
    return dx * sum((t - mt) * (x - mx) for t, x in pts) / stt


def describe(folder):
    s = json.load(open(f"{folder}/summary.json"))
    rows = []
    with open(f"{folder}/tip.csv") as f:
        for r in csv.DictReader(f):
            if r["x_tip"]:
                rows.append((float(r["t"]), float(r["x_tip"]), float(r["y_tip"]), int(r["branches"])))
    speed = s.get("crack_speed")
    words = []
    many = [t for t, _, _, b in rows if b >= 2]
    drift = max(abs(y - rows[0][2]) for _, _, y, _ in rows)
    if len(many) >= len(rows) / 10:
        words.append(f"branched at t ~ {many[0]:.0f}")
    elif drift <= 2:
        words.append("straight")
    else:
        words.append(f"other (tip y moves {drift:.0f} cells)")
    early, late = slope(rows, 60, 100), slope(rows, 120, 160)
    if early and late is not None and late < 0.85 * early:
        words.append(f"slowing ({early:.2f} -> {late:.2f})")
    head = f"{speed:.3f}" if speed else "no speed"
    return f"{head}, {', '.join(words)}"


for folder in sys.argv[1:]:
    try:
        open(f"{folder}/summary.json").close()
    except OSError:
        print(f"{folder}: not finished")
        continue
    print(f"{folder}: {describe(folder)}")
