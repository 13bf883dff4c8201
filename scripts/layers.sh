#!/usr/bin/env bash
# The layer check of ARCHITECTURE.md (a tier of scripts/test.sh): fails, naming file:line, when a
# module of src/ uses a module of a layer above its own.
#
# Each top-level module of src/ (a directory or a file: src/score/ and src/label.rs are the
# modules `score` and `label`) has a rank, below. A module may use its own code and modules of a
# lower rank only; modules of one rank do not use each other. The faces (the top rank) may use
# anything, each other included, and are not checked; neither are the crate root src/lib.rs and the
# CLI src/bin/ (its own crate, which sees the library as `finepose::`).
#
# What counts as a use: `crate::<module>` anywhere in a line (`use crate::x::...`, a path
# `crate::x::f()`), except in
#   - comment lines (`//`, `///`, `//!`: doc links may point anywhere), and
#   - a file's test part: from a line that is exactly `#[cfg(test)]` (at column 0; the test modules
#     come last in every file) to the end of the file. Test code may use any module (eval's scenes).
# `crate::{...}` and crate-root re-exports (`crate::Mesh`) hide the module, so they fail below the
# faces: name the module (`crate::model::mesh::Mesh`). `super::` paths stay inside a module.
#   scripts/layers.sh          prints the violations, or one line with the number of files checked
set -euo pipefail
cd "$(dirname "$0")/.."

# The ranks (ARCHITECTURE.md states the same order). eval sits beside the pipeline: above session so
# that it may use every stage, below the faces so that no stage may use it.
ranks='
geometry 0
work 0
detection 1
image 1
model 1
rng 1
render 2
detect 3
search 4
score 5
session 6
eval 7
bench 8
error 8
label 8
preview 8
wasm 8
'
faces=8

files=$(find src -name '*.rs' -not -path 'src/bin/*' -not -path src/lib.rs | sort)
# shellcheck disable=SC2086 # one file name per word
awk -v ranks="$ranks" -v faces="$faces" '
BEGIN {
  n = split(ranks, r, "\n")
  for (i = 1; i <= n; i++) if (split(r[i], kv, " ") == 2) rank[kv[1]] = kv[2]
  bad = 0; checked = 0
}
FNR == 1 {
  path = FILENAME; sub(/^src\//, "", path); mod = path; sub(/[\/.].*$/, "", mod)
  skip = 0
  if (!(mod in rank)) { printf "%s: module %s has no layer: add it to scripts/layers.sh and ARCHITECTURE.md\n", FILENAME, mod; bad++; skip = 1 }
  else if (rank[mod] + 0 >= faces + 0) skip = 1
  else checked++
}
skip { next }
/^#\[cfg\(test\)\]$/ { skip = 1; next }
/^[ \t]*\/\// { next }
{
  line = $0
  while (match(line, /(^|[^A-Za-z0-9_$])crate::([a-z_][a-z0-9_]*|[A-Z{])/)) {
    use = substr(line, RSTART, RLENGTH); line = substr(line, RSTART + RLENGTH)
    sub(/^.*crate::/, "", use)
    if (use == mod) continue
    if (!(use in rank)) {
      printf "%s:%d: %s uses crate::%s: name the module (crate::<module>::...)\n", FILENAME, FNR, mod, use; bad++
    } else if (rank[use] + 0 >= rank[mod] + 0) {
      printf "%s:%d: %s (layer %d) uses crate::%s (layer %d)\n", FILENAME, FNR, mod, rank[mod], use, rank[use]; bad++
    }
  }
}
END {
  if (bad) { printf "layers: %d violation(s); the layers are in ARCHITECTURE.md\n", bad; exit 1 }
  printf "layers: ok (%d files below the faces checked)\n", checked
}' $files
