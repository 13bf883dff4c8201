#!/usr/bin/env bash
# Detections on photographs without the object: the negatives of the confidence's fit
# (scripts/fit_confidence.py) and of its test. Each photo of PHOTOS is searched for two models of
# MODELS in turn (photo k: models 2k and 2k+1, by name order), with f = 1.2 × the photo's long side;
# writes OUT/gt/<photo>__<model>.json (ground truth with no objects), OUT/models/, OUT/det/.
#   scripts/empty-photos.sh PHOTOS MODELS OUT
# Environment: FOCAL=estimated searches without a focal length (and ignoring the photos' Exif), for
# the calibration of the focal-estimated mode.
set -euo pipefail
cd "$(dirname "$0")/.."
photos=$1; models=$2; out=$3
bin=${FINEPOSE_BIN:-target/release/finepose}
mkdir -p "$out/gt" "$out/det" "$out/models"
mapfile -t ms < <(ls "$models" | grep '\.glb$' | sort)
cp "$models"/*.glb "$out/models/"
k=0
jobs=()
for p in $(ls "$photos" | grep -Ei '\.(jpg|png)$' | sort); do
  read -r w h < <(python3 -c "import struct,sys
d=open(sys.argv[1],'rb').read()
if d[:8]==b'\x89PNG\r\n\x1a\n': print(*struct.unpack('>II', d[16:24]))
else:
    i=2
    while i < len(d):
        m, l = d[i+1], struct.unpack('>H', d[i+2:i+4])[0]
        if m in (0xC0,0xC1,0xC2): print(struct.unpack('>H',d[i+7:i+9])[0], struct.unpack('>H',d[i+5:i+7])[0]); break
        i += 2 + l" "$photos/$p")
  f=$(python3 -c "print(1.2 * max($w, $h))")
  for m in "${ms[$(((2 * k) % ${#ms[@]}))]}" "${ms[$(((2 * k + 1) % ${#ms[@]}))]}"; do
    stem="${p%.*}__${m%.glb}"
    printf '{"image": "%s.png", "width": %s, "height": %s, "objects": []}\n' "$stem" "$w" "$h" > "$out/gt/$stem.json"
    [ -s "$out/det/$stem.json" ] && continue
    if [ "${FOCAL:-given}" = estimated ]; then focal="--ignore-exif"; else focal="--focal $f"; fi
    jobs+=("$bin detect --model $models/$m --image $photos/$p $focal --out $out/det/$stem.json")
  done
  k=$((k + 1))
done
printf '%s\n' "${jobs[@]}" | xargs -P 2 -I{} sh -c '{} 2>/dev/null || echo "failed: {}" >&2'
echo "empty-photos: $(ls "$out/det" | wc -l) sessions in $out/det"
