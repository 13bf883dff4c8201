#!/usr/bin/env python3
"""Independent cross-check of `finepose eval`: Eq. 9 and PASCAL-VOC AP from scratch, numpy only.

Written from the definitions (docs/METHOD.md, Eq. 9; VOC2010+ all-point AP as in VOCdevkit's VOCap.m),
not from the Rust code. Used by tests/eval_crosscheck.rs; runnable by hand:

    python3 eval_check.py --gt DIR --det DIR --models models.json [--symmetric]

models.json: {"name.glb": {"vertices": [[x, y, z], ...], "order": k, "axis": [x, z]}}; "order" and
"axis" describe a k-fold symmetry about the vertical line x = axis[0], z = axis[1] (k = 1: none).
Prints {"mean": {...}, "per_model": {...}} with the keys of docs/METHOD.md; infinities print as null.
"""
import argparse
import json
import math
import os
import sys

try:
    import numpy as np
except ImportError:
    sys.stderr.write("eval_check.py needs numpy: run the project's test command (it creates the venv), "
                     "or point FINEPOSE_PYTHON at a Python that has numpy\n")
    sys.exit(3)

POSE_T = [0.05, 0.1, 0.2]
SYM_T = [0.05, 0.1]
IOU_T = [0.5, 0.8]


def eq9(X, Re, te, Rg, tg):
    """Sum_i |E_e X_i - E_gt X_i| / Sum_i |E_gt X_i| for X of shape (n, 3)."""
    g = X @ Rg.T + tg
    e = X @ Re.T + te
    den = np.linalg.norm(g, axis=1).sum()
    if not den > 0:
        return math.inf
    return float(np.linalg.norm(e - g, axis=1).sum() / den)


def sym_eq9(X, order, axis, Re, te, Rg, tg):
    c = np.array([axis[0], 0.0, axis[1]])
    best = math.inf
    for j in range(max(order, 1)):
        a = 2.0 * math.pi * j / order
        Ry = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
        best = min(best, eq9(X, Re @ Ry, te + Re @ (c - Ry @ c), Rg, tg))
    return best


def iou(a, b):
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def voc_ap(tp, npos):
    tp = np.asarray(tp, dtype=float)
    fp = 1.0 - tp
    ctp, cfp = np.cumsum(tp), np.cumsum(fp)
    rec = ctp / npos
    prec = ctp / np.maximum(ctp + cfp, np.finfo(float).tiny)
    mrec = np.concatenate([[0.0], rec, [1.0]])
    mpre = np.concatenate([[0.0], prec, [0.0]])
    for i in range(len(mpre) - 2, -1, -1):
        mpre[i] = max(mpre[i], mpre[i + 1])
    idx = np.where(mrec[1:] != mrec[:-1])[0] + 1
    return float(np.sum((mrec[idx] - mrec[idx - 1]) * mpre[idx]))


def load(gt_dir, det_dir):
    d = os.path.join(gt_dir, "gt") if os.path.isdir(os.path.join(gt_dir, "gt")) else gt_dir
    images = []
    for name in sorted(f for f in os.listdir(d) if f.endswith(".json")):
        with open(os.path.join(d, name)) as fh:
            gt = json.load(fh)
        stem = os.path.splitext(os.path.basename(gt["image"]))[0]
        p = os.path.join(det_dir, stem + ".json")
        dets = []
        if os.path.exists(p):
            with open(p) as fh:
                dets = json.load(fh)["detections"]
        images.append((gt, dets))
    return images


def rt(o):
    return np.array(o["R"], dtype=float), np.array(o["t"], dtype=float)


def model_figures(images, name, model, symmetric):
    X = np.array(model["vertices"], dtype=float)
    order, axis = int(model.get("order", 1)), model.get("axis", [0.0, 0.0])
    # One entry per detection of this model: (score, image, index, [(gt id, err, sym err, iou)]).
    entries, top1 = [], []
    gid = 0
    for i, (gt, dets) in enumerate(images):
        objs = []
        for o in gt["objects"]:
            if o["model"] == name:
                objs.append((gid, o))
                gid += 1
        best = None  # (score, err)
        for k, d in enumerate(dets):
            if d["model"] != name:
                continue
            Re, te = rt(d)
            rows = []
            for g, o in objs:
                Rg, tg = rt(o)
                e = eq9(X, Re, te, Rg, tg)
                s = sym_eq9(X, order, axis, Re, te, Rg, tg) if symmetric else math.inf
                rows.append((g, e, s, iou(d["bbox"], o["bbox"])))
            near = min([(r[2] if symmetric else r[1]) for r in rows], default=math.inf)
            if best is None or d["score"] > best[0]:
                best = (d["score"], near)
            entries.append((d["score"], i, k, rows))
        if objs:
            top1.append(math.inf if best is None else best[1])
    npos = gid
    entries.sort(key=lambda e: (-e[0], e[1], e[2]))

    def ap(col, passes, lower_is_better):
        used = [False] * npos
        tp = []
        for _, _, _, rows in entries:
            if not rows:
                tp.append(0)
                continue
            vals = [r[col] for r in rows]
            j = int(np.argmin(vals)) if lower_is_better else int(np.argmax(vals))
            g, v = rows[j][0], vals[j]
            if passes(v) and not used[g]:
                used[g] = True
                tp.append(1)
            else:
                tp.append(0)
        return voc_ap(tp, npos)

    f = {}
    for t in POSE_T:
        f["AP_pose@%g" % t] = ap(1, lambda v, t=t: v < t, True)
    for t in SYM_T:
        f["AP_pose_sym@%g" % t] = ap(2, lambda v, t=t: v < t, True) if symmetric else None
    for t in IOU_T:
        f["AP_bbox@%g" % t] = ap(3, lambda v, t=t: v >= t, False)
    f["median_err"] = float(np.median(np.array(top1)))
    f["top1@0.1"] = float(np.mean(np.array(top1) < 0.1))
    return f


def clean(x):
    return None if x is None or not math.isfinite(x) else x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gt", required=True)
    ap.add_argument("--det", required=True)
    ap.add_argument("--models", required=True)
    ap.add_argument("--symmetric", action="store_true")
    a = ap.parse_args()
    images = load(a.gt, a.det)
    with open(a.models) as fh:
        models = json.load(fh)
    names = sorted({o["model"] for gt, _ in images for o in gt["objects"]})
    per = {n: model_figures(images, n, models[n], a.symmetric) for n in names}
    mean = {}
    for key in per[names[0]]:
        vals = [per[n][key] for n in names]
        mean[key] = None if any(v is None for v in vals) else sum(vals) / len(vals)
    out = {"mean": {k: clean(v) for k, v in mean.items()},
           "per_model": {n: {k: clean(v) for k, v in f.items()} for n, f in per.items()}}
    json.dump(out, sys.stdout, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
