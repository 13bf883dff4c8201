#!/usr/bin/env bash
# Two or more `finepose detect` builds against each other on the same scenes, f known: per scene a
# discarded warm-up run, then each build in an order rotated from scene to scene (the first run on a
# scene pays a few per cent), user CPU time per run. Prints per build the total user time, the
# ratio of sums and the geometric mean of the per-scene ratios against the first build, and lists
# the scenes where a build's detections (the JSON without its timings) differ from the first's.
#   scripts/bench/ab.sh OUT BIN_A BIN_B [BIN_C ...]
# Environment: SCENES, the images (paths inside `finepose scenes` folders: IMAGE's folder's parent
# holds gt/ and models/); ARGS, extra `finepose detect` options for every run.
set -euo pipefail
out=${1:?usage: scripts/bench/ab.sh OUT BIN_A BIN_B [BIN ...]}; shift
[ $# -ge 2 ] || { echo "ab: give at least two builds" >&2; exit 1; }
: "${SCENES:?set SCENES to the images to run}"
rm -rf "$out"; mkdir -p "$out"
bins=("$@"); nb=${#bins[@]}; s=0
strip() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d.pop("timings_ms",None); print(json.dumps(d,sort_keys=True))' "$1"; }
for img in $SCENES; do
  dir=$(dirname "$(dirname "$img")"); stem=$(basename "$img"); stem=${stem%.*}
  tag="$(basename "$dir")-$stem"
  model=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["objects"][0]["model"])' "$dir/gt/$stem.json")
  run() {
    # shellcheck disable=SC2086
    /usr/bin/time -f "%U" -o "$out/t" "$1" detect --model "$dir/models/$model" --image "$img" \
      --focal-from-gt "$dir/gt" --out "$2" ${ARGS:-} 2>/dev/null
  }
  run "${bins[0]}" /dev/null
  for ((r = 0; r < nb; r++)); do
    k=$(( (r + s) % nb ))
    run "${bins[$k]}" "$out/d$k-$tag.json"
    echo "$k $tag $(cat "$out/t")" >> "$out/times"
    strip "$out/d$k-$tag.json" > "$out/n$k-$tag.json"
  done
  for ((j = 1; j < nb; j++)); do cmp -s "$out/n0-$tag.json" "$out/n$j-$tag.json" || echo "$tag: build $j differs" >> "$out/diffs"; done
  s=$((s + 1))
done
python3 - "$out/times" "${bins[@]}" <<'PY'
import collections, math, sys
t = collections.defaultdict(dict)
for line in open(sys.argv[1]):
    k, tag, v = line.split()
    t[int(k)][tag] = float(v)
base = t[0]
for k in sorted(t):
    r = [t[k][s] / base[s] for s in base if s in t[k] and base[s] > 0]
    g = math.exp(sum(map(math.log, r)) / len(r))
    print(f"{sys.argv[2 + k]:40s} user {sum(t[k].values()):7.1f} s  ratio of sums {sum(t[k].values()) / sum(base.values()):.3f}  geometric mean {g:.3f}  ({len(r)} scenes)")
PY
echo "scenes whose detections differ from the first build's: $(cat "$out/diffs" 2>/dev/null | wc -l)"
cat "$out/diffs" 2>/dev/null || true
