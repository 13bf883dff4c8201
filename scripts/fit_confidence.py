"""Fits the detections' calibrated confidence (src/score/confidence.rs) and writes
data/confidence.json.

    python scripts/fit_confidence.py --rows NAME=ROWS.jsonl [--rows ...] [--out data/confidence.json]
                                     [--check NAME=ROWS.jsonl ...]

Each ROWS file is what `finepose eval --symmetric --rows` writes for one training set (one line per
detection: score, best_other, error). The model: P(correct) = sigmoid(b + w_s * score + w_m *
clamp(score - best_other, -c, c)), fitted by Newton's method on the log-loss with a small L2 penalty
on the weights; every set weighs the same in the fit (so that no domain dominates by its size),
and every detection counts, not only the tops. "Correct" is the symmetric Eq. 9 below 0.1; a
detection on a photo without its object is wrong. --check prints the target figures on other sets
(never fitted on) without changing the fit.
"""

import argparse
import json
import math
from pathlib import Path

import numpy as np

CAP = 2.0


def load(path: str):
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    x, y, top = [], [], []
    for r in rows:
        margin = CAP if r["best_other"] is None else max(-CAP, min(CAP, r["score"] - r["best_other"]))
        x.append([1.0, r["score"], margin])
        y.append(1.0 if r["error"] is not None and r["error"] < 0.1 else 0.0)
        top.append(r["rank"] == 0)
    return np.array(x), np.array(y), np.array(top)


def fit(sets, l2=1e-2):
    xs = np.concatenate([s[0] for s in sets])
    ys = np.concatenate([s[1] for s in sets])
    ws = np.concatenate([np.full(len(s[1]), 1.0 / len(s[1])) for s in sets])
    ws *= len(ws) / ws.sum()
    w = np.zeros(3)
    reg = np.diag([0.0, l2, l2])
    for _ in range(100):
        p = 1 / (1 + np.exp(-xs @ w))
        g = xs.T @ (ws * (p - ys)) + reg @ w * len(ys)
        h = (xs * (ws * p * (1 - p))[:, None]).T @ xs + reg * len(ys)
        step = np.linalg.solve(h, g)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    return w


def figures(w, x, y, top):
    p = 1 / (1 + np.exp(-x @ w))
    found = top & (p >= 0.5)
    correct_tops = top & (y == 1)
    prec = (found & (y == 1)).sum() / max(found.sum(), 1)
    rec = (found & (y == 1)).sum() / max(correct_tops.sum(), 1)
    brier = np.mean((p - y) ** 2)
    return (
        f"{top.sum():4d} tops, {correct_tops.sum():3d} correct, {found.sum():3d} found "
        f"({prec:.0%} of them correct), {rec:.0%} of the correct found; Brier {brier:.3f}"
    )


def main():
    global CAP
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", action="append", required=True, metavar="NAME=FILE")
    ap.add_argument("--check", action="append", default=[], metavar="NAME=FILE")
    ap.add_argument("--out", default="data/confidence.json")
    ap.add_argument("--cap", type=float, default=2.0, help="the margin's clamp c (default 2)")
    args = ap.parse_args()
    CAP = args.cap
    named = [(a.split("=", 1)[0], load(a.split("=", 1)[1])) for a in args.rows]
    w = fit([s for _, s in named])
    print(f"fit: bias {w[0]:.4f}, score {w[1]:.4f}, margin {w[2]:.4f} (margin cap {CAP})")
    lines = []
    for name, s in named:
        line = f"train {name}: {figures(w, *s)}"
        lines.append(line)
        print(line)
    for a in args.check:
        name, path = a.split("=", 1)
        print(f"check {name}: {figures(w, *load(path))}")
    note = (
        "scripts/fit_confidence.py on "
        + ", ".join(f"{n} ({len(s[1])} detections)" for n, s in named)
        + ". "
        + "; ".join(lines)
    )
    Path(args.out).write_text(
        json.dumps(
            {"bias": w[0], "score": w[1], "margin": w[2], "margin_cap": CAP, "note": note}, indent=2
        )
        + "\n"
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
