#!/usr/bin/env bash
# Writes the demo as a self-contained static folder (default site/): the page at OUT/index.html, its ES
# modules and style sheet, assets/ (models, the default pair, their licence file) and pkg/ with only
# finepose.js and finepose_bg.wasm. Every URL in it is relative, so the folder works from any static
# host and from any sub-path (https://example.org/some/where/). Expects pkg/ built
# (scripts/build-wasm.sh); same inputs, same bytes; OUT is replaced as a whole.
set -euo pipefail
# OUT is taken from the caller's directory; the default, site/, is the repository's.
out=${1:+$(realpath -m -- "$1")}
cd "$(dirname "$0")/.."
out=${out:-site}

for f in pkg/finepose.js pkg/finepose_bg.wasm; do
  [ -s "$f" ] || { echo "build-site: $f is missing: build the wasm package first (scripts/build-wasm.sh --release)" >&2; exit 1; }
done
# OUT is deleted and rewritten: refuse a folder that is not empty and not an earlier site, so that a
# wrong argument (., www, $HOME) cannot delete anything else.
if [ -e "$out" ]; then
  if [ ! -d "$out" ] || { [ -n "$(ls -A "$out")" ] && ! { [ -f "$out/index.html" ] && [ -f "$out/pkg/finepose_bg.wasm" ]; }; }; then
    echo "build-site: $out exists and is not a site written by this script; not replacing it" >&2
    exit 1
  fi
fi

# Build beside OUT, then swap it in: a failed build leaves the previous site as it was.
mkdir -p "$(dirname "$out")"
tmp=$(mktemp -d "$(dirname "$out")/.site.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/pkg"
cp www/index.html www/style.css www/*.js "$tmp/" # the page's modules; www/cli.mjs is the Node CLI, not the site's
cp -R www/assets "$tmp/assets"
cp pkg/finepose.js pkg/finepose_bg.wasm "$tmp/pkg/"

# In the repository the page sits in www/ beside pkg/; in the site pkg/ is inside the page's folder.
# The import is the only URL that differs, so it is rewritten here, and a source that stops matching
# fails the build rather than shipping a page that cannot load its wasm.
for f in main.js session-worker.js; do
  grep -q '"\.\./pkg/finepose\.js"' "$tmp/$f" || { echo "build-site: www/$f no longer imports \"../pkg/finepose.js\"; update scripts/build-site.sh" >&2; exit 1; }
  sed -i 's#"\.\./pkg/finepose\.js"#"./pkg/finepose.js"#g' "$tmp/$f"
done

# Every URL must stay inside the folder: no parent paths, no root-absolute ones (a host serving the
# site under a sub-path would send those elsewhere), in the modules and in the page.
bad=$(grep -nE '\.\./|(from|import\(|fetch\(|new URL\(|href=|src=) *["'"'"'`]/[^/]' "$tmp"/*.js "$tmp/index.html" || true)
if [ -n "$bad" ]; then
  echo "build-site: URLs outside the site folder:" >&2
  echo "$bad" | sed "s#$tmp/##" >&2
  exit 1
fi
# And every relative module, worker, style sheet and script the page names exists in the folder.
missing=0
for ref in $(grep -ohE '(from|import\(|new URL\() *"\./[^"]+"' "$tmp"/*.js | grep -oE '\./[^"]+' | sort -u) \
           $(grep -ohE '(href|src)="[^":#]+"' "$tmp/index.html" | sed -E 's/^(href|src)="//; s/"$//' | sort -u); do
  [ -f "$tmp/${ref#./}" ] || { echo "build-site: the page refers to $ref, which is not in the site" >&2; missing=1; }
done
[ "$missing" -eq 0 ] || exit 1

chmod -R u=rwX,go=rX "$tmp" # mktemp's 0700 would hide the folder from a web server running as another user
rm -rf "$out"
mv "$tmp" "$out"
trap - EXIT
bytes=$(find "$out" -type f -exec cat {} + | wc -c)
printf '%s/: %s files, %s bytes (%s MB; the wasm %s bytes)\n' "$out" "$(find "$out" -type f | wc -l)" \
  "$bytes" "$(awk "BEGIN { printf \"%.1f\", $bytes / 1e6 }")" "$(wc -c < "$out/pkg/finepose_bg.wasm")"
