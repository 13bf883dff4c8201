"""Reliability diagrams of the detections' confidence, one panel per domain (docs/reliability.png).

    python scripts/reliability_figure.py --out docs/reliability.png NAME=ROWS.jsonl [NAME=ROWS.jsonl ...]

ROWS files are what `finepose eval --symmetric --rows` writes (validation sets: one line per
detection with its confidence and its error). Each panel: the share of detections correct
(symmetric Eq. 9 below 0.1) per confidence bin of width 0.1, against the diagonal a calibrated
confidence follows; the bar's width grows with the bin's count, printed above it.
"""

import argparse
import json
from pathlib import Path

from PIL import Image, ImageDraw

PANEL, PAD = 300, 40


def bins(path):
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    out = [[0, 0, 0.0] for _ in range(10)]  # count, correct, sum of confidence
    tops = [0, 0, 0, 0]  # tops, correct tops, found tops, found correct tops
    for r in rows:
        c = r.get("confidence")
        if c is None:
            continue
        ok = r["error"] is not None and r["error"] < 0.1
        b = out[min(int(c * 10), 9)]
        b[0] += 1
        b[1] += ok
        b[2] += c
        if r["rank"] == 0:
            tops[0] += 1
            tops[1] += ok
            tops[2] += c >= 0.5
            tops[3] += ok and c >= 0.5
    return out, tops


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("sets", nargs="+", metavar="NAME=FILE")
    args = ap.parse_args()
    n = len(args.sets)
    img = Image.new("RGB", (n * (PANEL + PAD) + PAD, PANEL + 3 * PAD), "white")
    d = ImageDraw.Draw(img)
    for k, s in enumerate(args.sets):
        name, path = s.split("=", 1)
        b, tops = bins(path)
        x0, y0 = PAD + k * (PANEL + PAD), PAD
        d.rectangle([x0, y0, x0 + PANEL, y0 + PANEL], outline="black")
        d.line([x0, y0 + PANEL, x0 + PANEL, y0], fill=(150, 150, 150), width=1)
        total = max(1, sum(c for c, _, _ in b))
        for i, (count, correct, _) in enumerate(b):
            if count == 0:
                continue
            share = correct / count
            cx = x0 + (i + 0.5) * PANEL / 10
            half = max(2, min(PANEL / 20 - 1, PANEL / 20 * (count / total) ** 0.5 * 3))
            d.rectangle([cx - half, y0 + PANEL * (1 - share), cx + half, y0 + PANEL], fill=(70, 110, 200))
            d.text((cx - 8, y0 + PANEL * (1 - share) - 12), str(count), fill="black")
        prec = f"{tops[3]}/{tops[2]}" if tops[2] else "-"
        d.text((x0, y0 - 30), f"{name}: {tops[0]} tops, {tops[1]} correct", fill="black")
        d.text((x0, y0 - 16), f"found (>= 0.5): {tops[2]}, correct {prec}", fill="black")
        d.text((x0, y0 + PANEL + 6), "confidence 0 .. 1 (bins of 0.1); bars: share correct", fill="black")
    img.save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
