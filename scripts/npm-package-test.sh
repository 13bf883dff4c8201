#!/usr/bin/env bash
# scripts/test.sh tier "npm package": packs pkg/ (scripts/build-wasm.sh's output) with `npm pack`,
# installs the tarball into an empty temporary project (offline: the package has no dependencies),
# and runs a Node script there that imports `finepose` by name, detects the bundled model in the
# bundled photo (focal length given) and checks the result and the package's files and types.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
[ -f pkg/package.json ] || { echo "pkg/package.json is missing: run scripts/build-wasm.sh" >&2; exit 1; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/finepose-npm.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
(cd pkg && npm pack --json --pack-destination "$tmp" >"$tmp/packed.json")
tarball="$tmp/$(node -e 'console.log(JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"))[0].filename)' "$tmp/packed.json")"
files=$(tar tzf "$tarball" | sed 's|^package/||' | sort | tr '\n' ' ')
echo "packed $(basename "$tarball") ($(wc -c <"$tarball") bytes): $files"
for f in package.json README.md finepose.js finepose.d.ts finepose_bg.wasm finepose_bg.wasm.d.ts; do
  case " $files " in *" $f "*) ;; *) echo "the tarball lacks $f" >&2; exit 1 ;; esac
done
mkdir "$tmp/project"
cd "$tmp/project"
printf '{"name": "finepose-consumer", "private": true, "type": "module"}\n' >package.json
npm install --offline --no-audit --no-fund --silent "$tarball"
cp "$root/scripts/package/consumer.mjs" .
FINEPOSE_ROOT=$root node consumer.mjs
