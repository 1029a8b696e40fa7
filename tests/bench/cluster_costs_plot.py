#!/usr/bin/env python3
"""Fits seconds = a * N^b per stage to tests/bench/cluster_costs.sh's measurements, prints the
table with the extrapolation to 10,000 and 100,000 photos, and draws the curves (log-log) as SVG.
Standard library only.   usage: cluster_costs_plot.py costs.jsonl out.svg"""
import json, math, sys

rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
rows.sort(key=lambda r: r["views"])
stages = ["features", "match", "sfm"]
colours = {"features": "#1f77b4", "match": "#2ca02c", "sfm": "#d62728"}

def fit(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(max(y, 1e-3)) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    b = sum((a - mx) * (c - my) for a, c in zip(lx, ly)) / max(sum((a - mx) ** 2 for a in lx), 1e-12)
    return math.exp(my - b * mx), b

fits = {s: fit([r["views"] for r in rows], [r["seconds"][s] for r in rows]) for s in stages}
print(f"{'views':>7} " + " ".join(f"{s + ' s':>11}" for s in stages) + f" {'pairs':>8} {'peak MB (sfm)':>14} {'db MB':>8} {'registered':>11}")
for r in rows:
    print(f"{r['views']:>7} " + " ".join(f"{r['seconds'][s]:>11.1f}" for s in stages) +
          f" {r['pairs']:>8} {r['peak_mb']['sfm']:>14.0f} {r['database_mb']:>8.1f} {r['registered']:>11}")
print("fit seconds = a * N^b:  " + ",  ".join(f"{s}: a={fits[s][0]:.3g} b={fits[s][1]:.2f}" for s in stages))
for n in (10000, 100000):
    print(f"{n:>7} " + " ".join(f"{fits[s][0] * n ** fits[s][1]:>11.0f}" for s in stages) + "   (extrapolated, one 2-core machine)")

# The plot: log-log, measured points and fitted lines out to 100,000 photos.
W, H, L, R, T, B = 720, 460, 70, 20, 30, 50
x0, x1 = math.log10(30), math.log10(1.2e5)
ys = [r["seconds"][s] for r in rows for s in stages] + [fits[s][0] * 1e5 ** fits[s][1] for s in stages]
y0, y1 = math.floor(math.log10(max(min(ys), 1e-2))), math.ceil(math.log10(max(ys)))
px = lambda n: L + (math.log10(n) - x0) / (x1 - x0) * (W - L - R)
py = lambda s: H - B - (math.log10(max(s, 10 ** y0)) - y0) / (y1 - y0) * (H - T - B)
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="DejaVu Sans, sans-serif" font-size="12">',
       f'<rect width="{W}" height="{H}" fill="white"/>',
       f'<text x="{W / 2}" y="18" text-anchor="middle" font-size="14">Sparse stages: seconds against photo count (2 cores, 320x240 sample; lines: fit a*N^b)</text>']
for e in range(y0, y1 + 1):
    y = py(10 ** e)
    svg += [f'<line x1="{L}" y1="{y:.1f}" x2="{W - R}" y2="{y:.1f}" stroke="#ddd"/>',
            f'<text x="{L - 6}" y="{y + 4:.1f}" text-anchor="end">{(f"{10 ** e:,.0f}" if e >= 0 else f"{10 ** e:g}")}</text>']
for n in (100, 1000, 10000, 100000):
    x = px(n)
    svg += [f'<line x1="{x:.1f}" y1="{T}" x2="{x:.1f}" y2="{H - B}" stroke="#ddd"/>',
            f'<text x="{x:.1f}" y="{H - B + 16}" text-anchor="middle">{n:,}</text>']
svg += [f'<text x="{W / 2}" y="{H - 12}" text-anchor="middle">photos</text>',
        f'<text x="16" y="{H / 2}" text-anchor="middle" transform="rotate(-90 16 {H / 2})">seconds</text>']
for k, s in enumerate(stages):
    a, b = fits[s]
    pts = " ".join(f"{px(n):.1f},{py(a * n ** b):.1f}" for n in [30 * 1.2 ** i for i in range(50) if 30 * 1.2 ** i <= 1.2e5])
    svg.append(f'<polyline points="{pts}" fill="none" stroke="{colours[s]}" stroke-width="2" stroke-dasharray="6 4"/>')
    for r in rows:
        svg.append(f'<circle cx="{px(r["views"]):.1f}" cy="{py(r["seconds"][s]):.1f}" r="4" fill="{colours[s]}"/>')
    svg.append(f'<text x="{L + 12}" y="{T + 18 + 16 * k}" fill="{colours[s]}">{s}: {a:.3g} * N^{b:.2f}</text>')
svg.append("</svg>")
open(sys.argv[2], "w").write("\n".join(svg) + "\n")
print("wrote", sys.argv[2])
