#!/usr/bin/env bash
# The speed/accuracy curve of the issue on speed: for each setting (a set of `finepose detect`
# options), both validation domains — the own renderer's batches clean, 1, 2 (72 scenes) and the
# path-traced validation split (30 scenes) — with two RANSAC seeds, f known (MODE=unknown: f
# estimated); prints per setting and domain the correct tops (symmetric Eq. 9 < 0.1) per seed and
# the median seconds per image (the sum of `timings_ms`, two images in parallel on the machine's
# cores, so read them as ratios between settings of one run).
#   scripts/bench/curve.sh OUT "SETTING_A" "SETTING_B" ...   (a setting: detect options, "" = default)
# Environment: MODE (known, the default, or unknown), PT_VAL (default /tmp/finepose-pt/val, made by
# scripts/pathtraced.sh val), SCENES_ROOT as scripts/eval-batches.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: scripts/bench/curve.sh OUT SETTING...}; shift
pt=${PT_VAL:-/tmp/finepose-pt/val}
mode=${MODE:-known}
case $mode in known | unknown) ;; *) echo "curve: MODE is known or unknown, not '$mode'" >&2; exit 1 ;; esac
[ -s "$pt/scenes.json" ] || { echo "curve: no path-traced validation split at $pt (scripts/pathtraced.sh val $pt 30)" >&2; exit 1; }
mkdir -p "$out"
median_s() {
  python3 - "$@" <<'PY'
import glob, json, statistics, sys
ts = [sum(json.load(open(f))["timings_ms"].values()) / 1000 for d in sys.argv[1:] for f in glob.glob(d + "/det/*.json")]
print(f"{statistics.median(ts):.2f}" if ts else "-")
PY
}
correct() { awk '/\.glb/ && NF >= 13 { c += $2 * $13 } END { printf "%.0f\n", c }' "$1"; }
printf '%-44s %-12s %-14s %s\n' setting domain correct_tops median_s_per_image
for setting in "$@"; do
  tag=$(echo "${setting:-default}" | tr -c 'a-zA-Z0-9\n' '_')
  own_dirs=(); pt_dirs=(); own=(); ptc=()
  mkdir -p "$out/$tag"
  for seed in 1 2; do
    d=$out/$tag/own-s$seed
    # shellcheck disable=SC2086
    BATCHES="clean 1 2" scripts/eval-batches.sh "$d" "$mode" --seed "$seed" $setting > "$d.log" 2>&1
    own+=("$(awk '/^all:/ { print $2 }' "$d.log")")
    for b in clean 1 2; do own_dirs+=("$d/$b"); done
    p=$out/$tag/pt-s$seed
    # shellcheck disable=SC2086
    scripts/eval-scenes.sh "$pt" "$p" "$mode" --seed "$seed" $setting > "$p.log" 2>&1
    ptc+=("$(correct "$p.log")")
    pt_dirs+=("$p")
  done
  printf '%-44s %-12s %-14s %s\n' "${setting:-default}" "own (72)" "${own[0]} / ${own[1]}" "$(median_s "${own_dirs[@]}")"
  printf '%-44s %-12s %-14s %s\n' "${setting:-default}" "pt (30)" "${ptc[0]} / ${ptc[1]}" "$(median_s "${pt_dirs[@]}")"
done
