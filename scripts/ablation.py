#!/usr/bin/env python3
"""Table 1 (the paper's ablation D+L, +HOG, +Region, full) and leave-models-out, on the final ranking.

Input: JSON lines of refined candidates from `examples/collect_verify` (training scenes, then
validation scenes; the same features the session's verification score reads, VERIFY_NAMES in
src/session/weights.rs). For each feature subset a logistic verification score is learnt on the training
lines only (scripts/train_verify.py's fit, fixed regularisation) and the validation scenes are ranked
by it: a scene counts as correct when its top candidate's symmetric Eq. 9 error is below 0.1 (or
0.05), and "top-1 AP" is the average precision of those top candidates over scenes, ranked by their
score (every scene holds one object, so recall is over scenes) — the pose AP of one detection per
image. Which candidates reach refinement is the session's (its preselection uses all features), so
this ablates the final score, as the paper's Table 1 ablates Eq. 1's terms.

Leave-models-out: for each model, the full score learnt on the training scenes of the other models,
tested on the validation scenes of that model, against the score learnt on all models.

    scripts/ablation.py TRAIN.jsonl [TRAIN2.jsonl ...] -- VAL.jsonl [VAL2.jsonl ...]
"""
import json
import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from train_verify import fit  # noqa: E402

NAMES = ["coverage 1.5 px", "coverage 3 px", "coverage 5 px", "HOG cosine", "HOG cosine (in proposal)", "region",
         "chamfer 10", "chamfer 25", "chamfer 50", "chamfer inf", "texture", "inliers / 20", "SVM score (Eq. 1)",
         "covered edge pixels (log)", "projected size (log)", "colour χ² 3 px", "colour χ² wide", "colour steps", "bias"]
LAMBDA = 1e-2
ROWS = [
    ("D+L (inliers of the search)", [11]),
    ("+HOG (Eq. 6)", [11, 3, 4]),
    ("+Region (Eq. 7)", [11, 3, 4, 5]),
    ("full Eq. 1 terms (+edges Eq. 8, texture, SVM score)", [11, 3, 4, 5, 6, 7, 8, 9, 10, 12]),
    ("+oriented coverage, size (session 8's finepose)", list(range(15))),
    ("finepose (+the outline's colour evidence)", list(range(18))),
]


def load(paths):
    rows = [json.loads(line) for p in paths for line in open(p) if line.strip()]
    rows = [r for r in rows if r.get("kind", "refined") == "refined"]
    x = np.array([r["x"] for r in rows], dtype=float)
    err = np.array([r["err"] for r in rows])
    scenes = [r["scene"] for r in rows]
    models = [r["model"] for r in rows]
    return x, err, scenes, models


def evaluate(x, err, scenes, w, keep=None):
    """(correct at 0.1, correct at 0.05, top-1 AP at 0.1, scenes) over the scenes in `keep` (all)."""
    s = x @ w
    groups = {}
    for i, sc in enumerate(scenes):
        if keep is None or keep(i):
            groups.setdefault(sc, []).append(i)
    tops = [max(g, key=lambda i: s[i]) for g in groups.values()]
    n = len(tops)
    c1 = sum(err[i] < 0.1 for i in tops)
    c05 = sum(err[i] < 0.05 for i in tops)
    order = sorted(tops, key=lambda i: -s[i])
    hits, ap = 0, 0.0
    for rank, i in enumerate(order, 1):
        if err[i] < 0.1:
            hits += 1
            ap += hits / rank
    return c1, c05, (ap / n if n else 0.0), n


def subset_weights(x, y, cols):
    cols = cols + [x.shape[1] - 1]  # the bias
    w = np.zeros(x.shape[1])
    w[cols] = fit(x[:, cols], y, LAMBDA)
    return w


def main():
    args = sys.argv[1:]
    cut = args.index("--")
    xt, et, st, mt = load(args[:cut])
    xv, ev, sv, mv = load(args[cut + 1:])
    yt = (et < 0.1).astype(float)
    print(f"training: {len(set(st))} scenes, {len(yt)} refined candidates ({int(yt.sum())} correct); "
          f"validation: {len(set(sv))} scenes, {len(ev)} candidates")
    best_possible = len({sv[i] for i in range(len(sv)) if ev[i] < 0.1})
    print(f"scenes with a correct refined candidate (the ceiling of any score): {best_possible} of {len(set(sv))}\n")
    print("| score | correct at 0.1 | correct at 0.05 | top-1 AP@0.1 |")
    print("|---|---|---|---|")
    for name, cols in ROWS:
        w = subset_weights(xt, yt, cols)
        c1, c05, ap, n = evaluate(xv, ev, sv, w)
        print(f"| {name} | {c1}/{n} | {c05}/{n} | {ap:.3f} |")
    print("\nLeave-models-out (the finepose score; SVM score feature included, its own weights were trained on all models):\n")
    print("| held-out model | val scenes | correct at 0.1, trained on all | trained without the model |")
    print("|---|---|---|---|")
    full = list(range(18))
    w_all = subset_weights(xt, yt, full)
    tot_all = tot_out = tot_n = 0
    for m in sorted(set(mv)):
        keep_t = np.array([mm != m for mm in mt])
        w_out = subset_weights(xt[keep_t], yt[keep_t], full)
        a = evaluate(xv, ev, sv, w_all, keep=lambda i: mv[i] == m)
        b = evaluate(xv, ev, sv, w_out, keep=lambda i: mv[i] == m)
        tot_all += a[0]; tot_out += b[0]; tot_n += a[3]
        print(f"| {m} | {a[3]} | {a[0]} | {b[0]} |")
    print(f"| all | {tot_n} | {tot_all} | {tot_out} |")


if __name__ == "__main__":
    main()
