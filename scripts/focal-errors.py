#!/usr/bin/env python3
"""Per image: the top detection's box IoU with the ground truth, and its focal length and depth as
ratios to the truth's (how far an estimated focal length is off, and that the depth follows it).

    scripts/focal-errors.py SCENES_DIR DETECTIONS_DIR
"""
import glob
import json
import os
import sys


def iou(a, b):
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def main():
    scenes, dets = sys.argv[1], sys.argv[2]
    print("image     model              box IoU  f/f_gt  t_z/t_z_gt")
    for path in sorted(glob.glob(os.path.join(dets, "*.json"))):
        stem = os.path.basename(path)[:-5]
        gt = json.load(open(os.path.join(scenes, "gt", stem + ".json")))["objects"][0]
        found = json.load(open(path))["detections"]
        if not found:
            print(f"{stem:9} {gt['model']:18} (none)")
            continue
        top = found[0]
        print(f"{stem:9} {gt['model']:18} {iou(top['bbox'], gt['bbox']):7.2f}  {top['f'] / gt['f']:6.3f}  {top['t'][2] / gt['t'][2]:6.3f}")


if __name__ == "__main__":
    main()
