#!/usr/bin/env node
// Makes pkg/ (wasm-bindgen's output of scripts/build-wasm.sh) an npm package: writes pkg/package.json
// from Cargo.toml's [package] (name, version, description, license) and copies the package README.
// The repository has no LICENSE file (Cargo.toml's license field is the licence), so none is shipped.
import { readFileSync, writeFileSync, copyFileSync, existsSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const root = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
const pkg = join(root, "pkg");
const cargo = readFileSync(join(root, "Cargo.toml"), "utf8");
const section = cargo.split(/^\[/m).find((s) => s.startsWith("package]"));
const field = (k) => {
  const m = section?.match(new RegExp(`^${k}\\s*=\\s*"([^"]*)"`, "m"));
  if (!m) throw new Error(`Cargo.toml's [package] has no ${k}`);
  return m[1];
};
for (const f of ["finepose.js", "finepose.d.ts", "finepose_bg.wasm", "finepose_bg.wasm.d.ts"]) {
  if (!existsSync(join(pkg, f))) throw new Error(`pkg/${f} is missing: run wasm-pack first`);
}
// wasm-bindgen types the raw exports' externref parameters (in `InitOutput`, finepose_bg.wasm.d.ts)
// `any`; they are opaque to a caller, so say `unknown`. Every export a user calls has its own type
// (src/wasm/: unchecked_param_type / unchecked_return_type and the typescript_custom_section).
for (const f of ["finepose.d.ts", "finepose_bg.wasm.d.ts"]) {
  const text = readFileSync(join(pkg, f), "utf8");
  const fixed = text.replace(/^(\s*(?:readonly|export const) \w+: \(.*)$/gm, (line) => line.replace(/: any\b/g, ": unknown"));
  if (/\bany\b/.test(fixed.replace(/\/\*[\s\S]*?\*\/|\/\/.*$/gm, ""))) throw new Error(`pkg/${f} still has an \`any\` type`);
  writeFileSync(join(pkg, f), fixed);
}
const license = ["LICENSE", "LICENSE.md", "LICENSE-MIT", "LICENSE-APACHE"].filter((f) => existsSync(join(root, f)));
for (const f of license) copyFileSync(join(root, f), join(pkg, f));
copyFileSync(join(root, "scripts", "package", "README.md"), join(pkg, "README.md"));
const manifest = {
  name: field("name"),
  version: field("version"),
  description: field("description"),
  license: field("license"),
  type: "module",
  main: "finepose.js",
  module: "finepose.js",
  types: "finepose.d.ts",
  exports: {
    ".": { types: "./finepose.d.ts", default: "./finepose.js" },
    "./finepose_bg.wasm": "./finepose_bg.wasm",
    "./package.json": "./package.json",
  },
  files: ["finepose.js", "finepose.d.ts", "finepose_bg.wasm", "finepose_bg.wasm.d.ts", "README.md", ...license],
  keywords: ["pose-estimation", "computer-vision", "webassembly", "gltf", "3d"],
  engines: { node: ">=18" },
};
writeFileSync(join(pkg, "package.json"), JSON.stringify(manifest, null, 2) + "\n");
process.stderr.write(`pkg/package.json: ${manifest.name}@${manifest.version}\n`);
