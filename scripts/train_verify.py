#!/usr/bin/env python3
"""Learns the session's scores (src/session/weights.rs, data/score_weights.json) from candidates.

Input: JSON lines from `cargo run --release --example collect_verify -- SCENES N known` (training
scenes only), and validation lines to report on. A candidate is positive when its symmetric Eq. 9
error is below 0.1. The model is a logistic regression on the features (pointwise, so scores stay
comparable across photos, as AP needs), L2-regularised; the regularisation is chosen on the
validation lines by the number of scenes whose top candidate is correct.

    scripts/train_verify.py [--kind refined|pre] [--threshold T] [--k K] [--columns 0,1,2] [--write data/score_weights.json [--key KEY]] TRAIN.jsonl[,TRAIN2.jsonl] VAL.jsonl [VAL2.jsonl ...]

`--lambda L` forces the regularisation (one of the grid's values); `--columns` learns on a subset of the
features (the screening weights: `--kind pre --k 32 --lambda 0.001 --columns 0,1,2,11,13,14,15,16,17`,
the features known before G(P)). `--kind refined` (the default) learns the verification weights from
refined candidates; `--kind pre` learns the preselection weights from the scored candidates before
refinement (positive: error below T, default 0.1), chosen by the number of scenes with a positive
among their top K (default 16).

The chosen weights are printed; `--write data/score_weights.json` also stores them in the file the
session reads (compiled in by src/session/weights.rs: rebuild after writing), rounded to the six
significant digits printed, under the key of their kind: `known_focal.verify` (`--kind refined`),
`known_focal.preselect` (`--kind pre`) or `screen` (`--columns`). `--key` names another, e.g.
`unknown_focal.verify` for weights learnt on unknown-f sessions (the file's `"unknown_focal":
"known_focal"`, the known mode's weights serving both, is then replaced by a copy of them with that
entry changed). The other entries of the file are left as they are.
"""
import json
import sys

import numpy as np


KIND, THRESHOLD, K = "refined", 0.1, 1
FORCED_LAMBDA = [None]
COLUMNS = [None]  # --columns: learn on these feature columns (and the bias) only, the rest weigh 0
WRITE = [None, None]  # --write PATH, --key KEY


def dump_weights(data):
    """The text of data/score_weights.json (the shipped file is written by this function)."""
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


def write_weights(path, key, weights):
    """Stores `weights` (rounded to the printed six significant digits) under `key` of the weights
    file at `path`, e.g. "known_focal.verify"; every other entry keeps its text."""
    with open(path) as f:
        data = json.load(f)
    *parents, last = key.split(".")
    node = data
    for p in parents:
        if node.get(p) == "known_focal":  # the known mode's weights served: now a copy of its own
            node[p] = json.loads(json.dumps(data["known_focal"]))
        node = node[p]
    if len(node[last]) != len(weights):
        sys.exit(f"{path}: {key} has {len(node[last])} entries, the weights {len(weights)}")
    node[last] = [float(f"{v:.6}") for v in weights]
    with open(path, "w") as f:
        f.write(dump_weights(data))
    print(f"wrote {key} of {path}")


def load(paths):
    rows = [json.loads(line) for p in paths for line in open(p) if line.strip()]
    rows = [r for r in rows if r.get("kind", "refined") == KIND]
    x = np.array([r["x"] for r in rows], dtype=float)
    y = np.array([1.0 if r["err"] < THRESHOLD else 0.0 for r in rows])
    scenes = [r["scene"] for r in rows]
    return x, y, scenes


def top1(x, y, scenes, w):
    """Scenes with a positive among their top K by x @ w, and the number of scenes."""
    s = x @ w
    groups = {}
    for i, sc in enumerate(scenes):
        groups.setdefault(sc, []).append(i)
    hits = 0
    for g in groups.values():
        g = sorted(g, key=lambda i: -s[i])[:K]
        hits += int(any(y[i] > 0 for i in g))
    return hits, len(groups)


def fit(x, y, lam, steps=4000, lr=0.5):
    # Standardise (except the bias column), fit, map back.
    mu, sd = x.mean(0), x.std(0)
    mu[-1], sd[-1] = 0.0, 1.0
    sd[sd < 1e-9] = 1.0
    z = (x - mu) / sd
    w = np.zeros(x.shape[1])
    pos = max(y.sum(), 1.0)
    cw = np.where(y > 0, len(y) / (2 * pos), len(y) / (2 * max(len(y) - pos, 1.0)))
    for _ in range(steps):
        p = 1 / (1 + np.exp(-(z @ w)))
        g = z.T @ (cw * (p - y)) / len(y) + lam * np.r_[w[:-1], 0.0]
        w -= lr * g
    wx = w / sd
    wx[-1] = w[-1] - (mu / sd)[:-1] @ w[:-1]
    return wx


def fit_listwise(x, y, scenes, lam, steps=3000, lr=0.3):
    """Per-scene softmax: maximise the probability mass of the correct candidates of each scene
    that has one (only the ranking within a photo is learnt)."""
    mu, sd = x.mean(0), x.std(0)
    mu[-1], sd[-1] = 0.0, 1.0
    sd[sd < 1e-9] = 1.0
    z = (x - mu) / sd
    groups = {}
    for i, sc in enumerate(scenes):
        groups.setdefault(sc, []).append(i)
    groups = [np.array(g) for g in groups.values() if y[g].sum() > 0 and y[g].sum() < len(g)]
    w = np.zeros(x.shape[1])
    for _ in range(steps):
        g_total = lam * np.r_[w[:-1], 0.0]
        for g in groups:
            s = z[g] @ w
            p = np.exp(s - s.max()); p /= p.sum()
            q = p * y[g]; q /= q.sum()
            g_total += z[g].T @ (p - q) / len(groups)
        w -= lr * g_total
    wx = w / sd
    wx[-1] = w[-1] - (mu / sd)[:-1] @ w[:-1]
    return wx


def main():
    global KIND, THRESHOLD, K
    args = sys.argv[1:]
    while args and args[0].startswith("--"):
        flag, value = args[0], args[1]
        args = args[2:]
        if flag == "--kind":
            KIND = value
        elif flag == "--threshold":
            THRESHOLD = float(value)
        elif flag == "--k":
            K = int(value)
        elif flag == "--lambda":
            FORCED_LAMBDA[0] = float(value)
        elif flag == "--columns":
            COLUMNS[0] = [int(c) for c in value.split(",")]
        elif flag == "--write":
            WRITE[0] = value
        elif flag == "--key":
            WRITE[1] = value
    if KIND == "pre" and "--k" not in sys.argv:
        K = 16
    xt, yt, st = load(args[0].split(","))
    xv, yv, sv = load(args[1:])
    if COLUMNS[0] is not None:
        # Zero the unused columns: their weights come out 0 (standardisation leaves them 0).
        keep = np.zeros(xt.shape[1], dtype=bool)
        keep[COLUMNS[0] + [xt.shape[1] - 1]] = True
        xt, xv = xt * keep, xv * keep
    base = np.zeros(xt.shape[1]); base[1] = 1.0
    print(f"train: {len(yt)} candidates, {int(yt.sum())} positive, {len(set(st))} scenes; val: {len(yv)}, {int(yv.sum())} positive, {len(set(sv))} scenes")
    print(f"top-{K} hits below {THRESHOLD} ({KIND})")
    print("coverage at 3 px alone: train %d/%d, val %d/%d" % (*top1(xt, yt, st, base), *top1(xv, yv, sv, base)))
    svm = np.zeros(xt.shape[1]); svm[12] = 1.0
    print("SVM score alone: train %d/%d, val %d/%d" % (*top1(xt, yt, st, svm), *top1(xv, yv, sv, svm)))
    oracle = (yt > 0).astype(float)
    print("oracle: train %d/%d" % (sum(1 for sc in set(st) if any(yt[i] > 0 for i, s2 in enumerate(st) if s2 == sc)), len(set(st))))
    best = None
    for lam in [1e-4, 1e-3, 1e-2, 3e-2, 1e-1, 3e-1]:
        w = fit(xt, yt, lam)
        tr, vl = top1(xt, yt, st, w), top1(xv, yv, sv, w)
        print(f"lambda {lam:g}: train top-1 {tr[0]}/{tr[1]}, val top-1 {vl[0]}/{vl[1]}")
        if FORCED_LAMBDA[0] is not None:
            if abs(lam - FORCED_LAMBDA[0]) < 1e-12:
                best = (vl[0], lam, w)
        elif best is None or vl[0] > best[0]:
            best = (vl[0], lam, w)
    for lam in [1e-3, 1e-2, 3e-2, 1e-1]:
        w = fit_listwise(xt, yt, st, lam)
        tr, vl = top1(xt, yt, st, w), top1(xv, yv, sv, w)
        print(f"listwise lambda {lam:g}: train top-1 {tr[0]}/{tr[1]}, val top-1 {vl[0]}/{vl[1]}")
    print("chosen lambda", best[1])
    key = "screen" if COLUMNS[0] is not None else "known_focal.preselect" if KIND == "pre" else "known_focal.verify"
    print(key + " = [" + ", ".join(f"{v:.6}" for v in best[2]) + "]")
    if WRITE[0] is not None:
        write_weights(WRITE[0], WRITE[1] or key, best[2])


if __name__ == "__main__":
    main()
