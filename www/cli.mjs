#!/usr/bin/env node
// The wasm session headless in Node, for scripts and teaching notebooks:
//   node www/cli.mjs --model M.glb --image I.png [--focal F] [--ignore-exif 1] [--seed S] [--out det.json]
// Without --focal the focal length comes from the photo's Exif when it states one, else is estimated.
// Prints (or writes) the same detections JSON as `finepose detect`. Needs pkg/ (scripts/build-wasm.sh).
import { readFileSync, writeFileSync } from "node:fs";
import { dirname, join, basename } from "node:path";
import { fileURLToPath } from "node:url";
import { initSync, Model, Photo, Detector } from "../pkg/finepose.js";

function args(argv) {
  const out = {};
  for (let i = 0; i < argv.length; i++) {
    const k = argv[i];
    if (!k.startsWith("--")) throw new Error(`unexpected argument ${k}`);
    out[k.slice(2)] = argv[++i];
    if (out[k.slice(2)] === undefined) throw new Error(`${k} needs a value`);
  }
  return out;
}

try {
  const a = args(process.argv.slice(2));
  if (!a.model || !a.image) throw new Error("usage: node www/cli.mjs --model M.glb --image I.png [--focal F] [--seed S] [--out det.json]");
  const here = dirname(fileURLToPath(import.meta.url));
  initSync({ module: readFileSync(join(here, "..", "pkg", "finepose_bg.wasm")) });
  const model = Model.fromBytes(readFileSync(a.model), basename(a.model));
  const photo = Photo.decode(readFileSync(a.image));
  const focal = a.focal ? Number(a.focal) : undefined;
  const useExif = !a["ignore-exif"];
  if (focal === undefined && useExif && photo.exifFocal !== undefined) process.stderr.write(`focal length ${photo.exifFocalNote}\n`);
  const detector = new Detector(model, photo, { focal, useExif, seed: a.seed ? Number(a.seed) : 1 });
  let p;
  do {
    p = detector.step(1000);
    process.stderr.write(`\r${p.stage}: ${p.done}/${p.total}          `);
  } while (!p.finished);
  process.stderr.write("\n");
  const json = detector.result(); // focal_source included ("given", "exif" or "estimated")
  detector.free(); photo.free(); model.free();
  if (a.out) writeFileSync(a.out, json); else process.stdout.write(json + "\n");
} catch (e) {
  process.stderr.write(`finepose: ${e.message ?? e}\n`);
  process.exit(1);
}
