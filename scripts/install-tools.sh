#!/usr/bin/env bash
# Installs what finepose needs on a fresh machine, skipping whatever is already there.
#   scripts/install-tools.sh demo   # wasm32 target, wasm-bindgen-cli (= Cargo.lock), wasm-pack, npm packages
#   scripts/install-tools.sh test   # the above, plus Chromium (apt) and a Python venv with the references
# Everything comes from the package registries (crates.io, npm, PyPI, Debian); nothing downloads a binary.
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-test}

say() { printf '\033[1m[install]\033[0m %s\n' "$*" >&2; }

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  say "rustup target add wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

for c in clippy rustfmt; do
  if ! rustup component list --installed | grep -q "^$c"; then
    say "rustup component add $c"
    rustup component add "$c"
  fi
done

# wasm-bindgen-cli must equal the wasm-bindgen crate in Cargo.lock. `--locked` fails on these
# registries (a locked dependency is missing), so it is left out on purpose.
want_wb=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $want_wb"; then
  say "cargo install wasm-bindgen-cli --version =$want_wb (2-4 minutes)"
  cargo install wasm-bindgen-cli --version "=$want_wb"
fi
if ! command -v wasm-pack >/dev/null; then
  say "cargo install wasm-pack --locked (about 2 minutes)"
  cargo install wasm-pack --locked
fi

if [ ! -d node_modules ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  say "npm ci"
  npm ci --no-audit --no-fund --loglevel=error
fi

[ "$what" = test ] || exit 0

if [ ! -x /usr/bin/chromium ]; then
  say "apt-get install chromium"
  if [ "$(id -u)" = 0 ]; then apt-get install -y -q chromium >/dev/null || { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }
  else sudo apt-get install -y -q chromium >/dev/null; fi
fi

if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import numpy, cv2, skimage' 2>/dev/null; then
  say "python venv .venv (numpy, opencv-python-headless, scikit-image)"
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r scripts/requirements.txt
fi
