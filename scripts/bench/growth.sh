#!/usr/bin/env bash
# How the native whole-pipeline cost grows (issue 10): `finepose detect` (one thread, f known) on one
# generated scene of lack (the bundled pair's scene, www/assets/default.json, made at 1280 × 960),
#   (a) against image size: that scene resized (PIL, Lanczos) to long sides 320, 640, 960, 1280, f scaled
#       with it (the decoder caps the working size at a long side of 1024, so 1280 is worked on at 1024);
#   (b) against model complexity: at 640 × 480, its model with every triangle split into k × k
#       coplanar ones (scripts/bench/subdivide.py; same shape, outline and creases) for ~1k, 10k, 100k;
#   (c) against the number of candidates scored: at 640 × 480, --score-top 32, 64, 96 (default), 192.
# Prints one table per axis: the median over REPS runs of the wall time (and its minimum, the steadier
# figure on a shared machine) and of each stage's timings_ms from the detections JSON.
#
#   scripts/bench/growth.sh [REPS]        # default 3; needs target/release/finepose, .venv (PIL)
set -euo pipefail
cd "$(dirname "$0")/../.."
reps=${1:-3}
bin=target/release/finepose
py=.venv/bin/python
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores); $reps runs per row, medians"
$bin scenes --out "$tmp/scene" --seed 2026 --first 7 --count 1 --models www/assets/models/lack.glb \
  --backgrounds tests/data/fetched/photos/val --occluded 0 --clean --width 1280 --height 960 >/dev/null 2>&1
for k in 1 3 10 33; do scripts/bench/subdivide.py "$tmp/scene/models/lack.glb" "$tmp/lack_k$k.glb" "$k" 2>/dev/null; done
"$py" - "$tmp" "$bin" "$reps" <<'EOF'
import json, statistics, subprocess, sys, time
from PIL import Image
tmp, bin_, reps = sys.argv[1], sys.argv[2], int(sys.argv[3])
scene = f"{tmp}/scene"
gt = json.load(open(f"{scene}/gt/0007.json"))["objects"][0]
big = Image.open(f"{scene}/images/0007.png").convert("RGB")
f1280 = gt["f"]
stages = ["image", "model", "detectors", "correspondences", "candidates", "scoring", "refinement"]

def image_at(long_side):
    path = f"{tmp}/img{long_side}.png"
    w, h = big.size
    s = long_side / max(w, h)
    (big if s == 1 else big.resize((round(w * s), round(h * s)), Image.LANCZOS)).save(path)
    return path, f1280 * s

def run(model, image, focal, extra=()):
    rows = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run([bin_, "detect", "--model", model, "--image", image, "--focal", f"{focal}",
                        "--out", f"{tmp}/det.json", *extra], check=True, stderr=subprocess.DEVNULL)
        wall = (time.perf_counter() - t0) * 1000
        d = json.load(open(f"{tmp}/det.json"))
        t = d["timings_ms"]
        rows.append([wall, sum(t.values())] + [t.get(s, 0.0) for s in stages])
    cols = list(zip(*rows))
    return [statistics.median(c) for c in cols[:1]] + [min(cols[0])] + [statistics.median(c) for c in cols[1:]]

def table(title, label, cases):
    print(f"\n{title}\n")
    head = [label, "wall ms", "min wall ms", "sum ms"] + [f"{s} ms" for s in stages]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name, args in cases:
        m = run(*args)
        print("| " + " | ".join([name] + [f"{v:.0f}" for v in m]) + " |", flush=True)

model = f"{tmp}/lack_k1.glb"
cases = []
for side in (320, 640, 960, 1280):
    img, f = image_at(side)
    w, h = Image.open(img).size
    cases.append((f"{w} × {h}" + (" (works at 1024 × 768)" if side > 1024 else ""), (model, img, f)))
table("(a) image size (lack, 92 triangles, --score-top 96)", "image", cases)
img640, f640 = image_at(640)
table("(b) model complexity (640 × 480, --score-top 96)", "triangles",
      [(n, (f"{tmp}/lack_k{k}.glb", img640, f640)) for k, n in ((1, "92"), (3, "828"), (10, "9 200"), (33, "100 188"))])
table("(c) candidates scored (640 × 480, lack 92 triangles)", "--score-top",
      [(str(n), (model, img640, f640, ("--score-top", str(n)))) for n in (32, 64, 96, 192)])
EOF
echo
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores)"
