"""Medians of a chapter-4 tip record over spans of time: `python3 models/results/ch4/tip_spans.py RUN/tip.csv`.
Prints, for each span, the number of records, the median and range of the phase-field tip y and of
the largest-energy y, and the most branches seen; then the last record."""
import csv, sys, statistics as st
rows = list(csv.DictReader(open(sys.argv[1])))
def seg(a, b):
    r = [x for x in rows if a <= float(x['t']) < b]
    if not r: return None
    yt = [float(x['y_tip']) for x in r]
    ye = [float(x['y_energy']) for x in r if x['y_energy'] not in ('', 'nan')]
    br = max(int(x['branches']) for x in r)
    return len(r), st.median(yt), min(yt), max(yt), (st.median(ye) if ye else None), (min(ye) if ye else None), (max(ye) if ye else None), br
for a, b in [(200, 1000), (1000, 1800), (1800, 3000), (3000, 5000), (5000, 7500), (7500, 10001)]:
    s = seg(a, b)
    if s: print(f"t {a}-{b}: n={s[0]} tip y median {s[1]:.2f} [{s[2]:.2f}, {s[3]:.2f}]  energy y median {s[4]:.2f} [{s[5]:.2f}, {s[6]:.2f}]  max branches {s[7]}")
last = rows[-1]
print("last", {k: last[k] for k in ('t', 'x_tip', 'y_tip', 'y_energy', 'branches')})
