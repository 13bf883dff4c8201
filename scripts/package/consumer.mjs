// Run by scripts/npm-package-test.sh in an empty project where the packed `finepose` is installed:
// imports it by name, as a user would, and runs one detection to the end.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { join } from "node:path";
import { initSync, version, Model, Photo, Detector } from "finepose";

const require = createRequire(import.meta.url);
const root = process.env.FINEPOSE_ROOT;
const manifest = JSON.parse(readFileSync(require.resolve("finepose/package.json"), "utf8"));
const cargoVersion = readFileSync(join(root, "Cargo.toml"), "utf8").match(/^version\s*=\s*"([^"]+)"/m)[1];
assert.equal(manifest.version, cargoVersion, "package.json's version is Cargo.toml's");
assert.equal(manifest.type, "module");

initSync({ module: readFileSync(require.resolve("finepose/finepose_bg.wasm")) });
assert.equal(version(), cargoVersion, "version() is the crate's");

const types = readFileSync(join(require.resolve("finepose/package.json"), "..", manifest.types), "utf8");
for (const name of ["DetectorOptions", "Detections", "Detection", "FocalSource"]) {
  assert.match(types, new RegExp(`export (interface|type) ${name}\\b`), `the types declare ${name}`);
}

const pair = JSON.parse(readFileSync(join(root, "www/assets/default.json"), "utf8"));
const model = Model.fromBytes(readFileSync(join(root, "www", pair.model)), "lack.glb");
const photo = Photo.decode(readFileSync(join(root, "www", pair.image)));
assert.throws(() => new Detector(model, photo, { focalPx: 800 }), /focalPx/, "a misspelt option throws, naming it");
const started = Date.now();
const detector = new Detector(model, photo, { focal: pair.view.focal, seed: 1 });
let p, steps = 0;
do {
  p = detector.step(200);
  steps++;
  assert.ok(p.done <= p.total || p.finished, JSON.stringify(p));
} while (!p.finished);
const result = JSON.parse(detector.result());
detector.free();
photo.free();
model.free();
assert.equal(result.focal_source, "given");
assert.ok(result.detections.length >= 1, "at least one detection");
for (const d of result.detections) {
  const numbers = [...d.R.flat(), ...d.t, d.f, ...d.bbox];
  assert.ok(numbers.every(Number.isFinite), `a finite pose: ${JSON.stringify(d)}`);
  assert.ok(d.confidence >= 0 && d.confidence <= 1, `confidence ${d.confidence} in [0, 1]`);
  assert.equal(d.model, "lack.glb");
}
const best = result.detections[0];
console.log(`ok: finepose@${manifest.version} by name; ${result.detections.length} detections in ${steps} steps, ` +
  `${((Date.now() - started) / 1000).toFixed(1)} s; best score ${best.score.toFixed(3)}, confidence ${best.confidence.toFixed(3)}, f ${best.f.toFixed(1)}`);
