#!/usr/bin/env python3
"""The paper's Fig. 7 on the project's validation scenes: recall of images with a correct candidate
(symmetric Eq. 9 below 0.1, and below 0.05) among the top N RANSAC candidates ranked by inliers then D
(our L + D), N = 1 … 2000, known and unknown focal length.

Input: the output of `FP_CANDIDATES_ONLY=1 cargo run --release --example funnel -- SCENES 18 MODE`
per batch and mode. Writes OUT/fig7.md (table) and OUT/fig7.svg (plot; no plotting library needed).

    scripts/fig7.py OUT known:FILE[,FILE...] unknown:FILE[,FILE...]
"""
import sys

NS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000]


def ranks(paths):
    rows = []
    for p in paths:
        for line in open(p):
            parts = line.split()
            if len(parts) < 8 or parts[2] != "candidates":
                continue
            def rank(v):
                return None if v == "-" else int(v)
            rows.append((int(parts[3]), rank(parts[5]), rank(parts[7])))
    return rows


def recall(rows, n, which):
    return sum(1 for r in rows if r[which] is not None and r[which] <= n) / max(len(rows), 1)


def main():
    out = sys.argv[1]
    series = {}
    for arg in sys.argv[2:]:
        mode, files = arg.split(":", 1)
        series[mode] = ranks(files.split(","))
    with open(f"{out}/fig7.md", "w") as f:
        f.write("| f | threshold | images | candidates per image (median) | " + " | ".join(f"N={n}" for n in NS) + " |\n")
        f.write("|---|---|---|---|" + "---|" * len(NS) + "\n")
        for mode, rows in series.items():
            counts = sorted(r[0] for r in rows)
            for which, thr in [(1, "0.1"), (2, "0.05")]:
                f.write(f"| {mode} | {thr} | {len(rows)} | {counts[len(counts) // 2]} | " + " | ".join(f"{recall(rows, n, which):.2f}" for n in NS) + " |\n")
    # The plot: log N on x (1 … 2000), recall on y.
    import math
    w, h, l, b, t, r = 600, 340, 50, 40, 20, 190
    pw, ph = w - l - r, h - t - b
    x = lambda n: l + pw * math.log(n) / math.log(2000)
    y = lambda v: t + ph * (1 - v)
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">',
           f'<rect width="{w}" height="{h}" fill="white"/>']
    for v in [0, 0.25, 0.5, 0.75, 1.0]:
        svg.append(f'<line x1="{l}" y1="{y(v):.1f}" x2="{l + pw}" y2="{y(v):.1f}" stroke="#ddd"/><text x="{l - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{v:g}</text>')
    for n in [1, 10, 100, 1000, 2000]:
        svg.append(f'<line x1="{x(n):.1f}" y1="{t}" x2="{x(n):.1f}" y2="{t + ph}" stroke="#eee"/><text x="{x(n):.1f}" y="{t + ph + 15}" text-anchor="middle">{n}</text>')
    svg.append(f'<text x="{l + pw / 2}" y="{h - 5}" text-anchor="middle">N, candidates kept (ranked by inliers, then D)</text>')
    svg.append(f'<text x="12" y="{t + ph / 2}" transform="rotate(-90 12 {t + ph / 2})" text-anchor="middle">recall of images</text>')
    colours = {"known": "#1f77b4", "unknown": "#d62728"}
    k = 0
    for mode, rows in series.items():
        for which, thr, dash in [(1, "0.1", ""), (2, "0.05", ' stroke-dasharray="5,3"')]:
            pts = []
            for i in range(0, 101):
                n = max(1, round(2000 ** (i / 100)))
                pts.append(f"{x(n):.1f},{y(recall(rows, n, which)):.1f}")
            c = colours.get(mode, "black")
            svg.append(f'<polyline fill="none" stroke="{c}" stroke-width="2"{dash} points="{" ".join(pts)}"/>')
            ly = t + 14 + 16 * k
            svg.append(f'<line x1="{l + pw + 10}" y1="{ly}" x2="{l + pw + 35}" y2="{ly}" stroke="{c}" stroke-width="2"{dash}/><text x="{l + pw + 40}" y="{ly + 4}">{mode} f, Eq. 9 &lt; {thr}</text>')
            k += 1
    svg.append("</svg>")
    open(f"{out}/fig7.svg", "w").write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
