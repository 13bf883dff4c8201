#!/usr/bin/env bash
# The second validation domain: scenes path-traced by Mitsuba 3 (PyPI), with furniture meshes by
# other authors (Debian's sweethome3d-furniture) beside finepose's catalog, over the project's
# photograph splits. Regenerates a split from its seed; everything it writes is git-ignored.
#   scripts/pathtraced.sh train|val|tests [OUT] [COUNT]
#     train: seed 7101, training photos, catalog + the "train" meshes (default 40 scenes)
#     val:   seed 7001, validation photos, catalog + the "val" meshes (default 40 scenes; never
#            trained or tuned on)
#     tests: seed 7201, validation photos, one scene per catalog model (what tests/pathtraced.rs
#            reads from tests/data/pathtraced/, which is committed)
# Default OUT: /tmp/finepose-pt/<split>. About 25 s per scene on 2 cores. Resumable: scenes whose
# ground truth exists are skipped. scripts/pathtraced/scenes.py says what varies.
set -euo pipefail
cd "$(dirname "$0")/.."
split=${1:?usage: scripts/pathtraced.sh train|val|tests [OUT] [COUNT]}
root=${PT_ROOT:-/tmp/finepose-pt}
out=${2:-$root/$split}
venv=${PT_VENV:-.venv-pt}
bin=${FINEPOSE_BIN:-target/release/finepose}

if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import mitsuba, trimesh, PIL' 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check -r scripts/pathtraced/requirements.txt
fi
[ -d tests/data/fetched/photos/val ] || scripts/fetch_photos.sh
[ -x "$bin" ] || cargo build --release -q

# The meshes by other authors (CC0 / CC-BY 3.0; their licences go beside the models).
meshes=$root/meshes
if [ ! -s "$meshes/val/LICENSES.txt" ]; then
  tmp=$(mktemp -d)
  ( cd "$tmp" && { apt-get download sweethome3d-furniture >/dev/null 2>&1 ||
    { apt-get update -q >/dev/null 2>&1 && apt-get download sweethome3d-furniture >/dev/null 2>&1; }; } ) ||
    { echo "pathtraced: 'apt-get download sweethome3d-furniture' failed" >&2; exit 1; }
  dpkg -x "$tmp"/sweethome3d-furniture_*.deb "$tmp/x"
  "$venv/bin/python" scripts/pathtraced/meshes.py "$tmp/x/usr/share/sweethome3d/furniture" "$meshes"
  cp "$tmp/x/usr/share/doc/sweethome3d-furniture/copyright" "$meshes/COPYRIGHT.debian"
  rm -rf "$tmp"
fi
catalog=$root/catalog
[ -s "$catalog/lack.glb" ] || "$bin" models --out "$catalog" >/dev/null

photos=tests/data/fetched/photos
case $split in
  train) args=(--seed 7101 --count "${3:-40}" --models "$catalog,$meshes/train" --backgrounds "$photos/train") ;;
  val) args=(--seed 7001 --count "${3:-40}" --models "$catalog,$meshes/val" --backgrounds "$photos/val") ;;
  tests) args=(--seed 7201 --count "${3:-9}" --models "$catalog" --one-per-model --backgrounds "$photos/val") ;;
  *) echo "pathtraced: unknown split '$split' (train, val or tests)" >&2; exit 1 ;;
esac
"$venv/bin/python" scripts/pathtraced/scenes.py --out "$out" "${args[@]}"
