#!/usr/bin/env node
// The wasm session headless in Node, for scripts and teaching notebooks; `node www/cli.mjs --help`
// says how. Prints (or writes) the same detections JSON as `finepose detect`. Needs pkg/
// (scripts/build-wasm.sh).
import { readFileSync, writeFileSync } from "node:fs";
import { dirname, join, basename } from "node:path";
import { fileURLToPath } from "node:url";
import { parseArgs } from "node:util";
import { initSync, Model, Photo, Detector } from "../pkg/finepose.js";

const HELP = `Find a model in a photo with the wasm session (the page's pipeline), headless.

Usage: node www/cli.mjs --model M.glb --image PHOTO [options]

Options:
  --model FILE        the model (.glb, or .gltf with its buffers embedded)
  --image FILE        the photo (JPEG or PNG)
  --focal PX          the photo's focal length in pixels; without it, from the photo's Exif when
                      it states one, else estimated
  --ignore-exif       estimate the focal length even when the photo's Exif states one
  --seed N            the candidate search's random seed (default 1)
  --top N             detections to report (default 5)
  --time-limit S      stop after S seconds, keeping the best detections verified so far (the JSON
                      then says "stopped": true); without it the run goes to its end
  --out FILE          write the detections JSON here (default: standard output)
  --work FILE         write each stage's time and kernel work (renders, pixels rasterised, edge maps,
                      distance transforms, HOG cells, coverage lookups, LM iterations) here as JSON,
                      as \`finepose detect --work\` does
  -h, --help          this text

Progress goes to standard error (one line per stage when it is not a terminal).`;

const number = (name, value, { integer = false, min = 0 } = {}) => {
  if (value === undefined) return undefined;
  const x = Number(value);
  if (!Number.isFinite(x) || x < min || (integer && !Number.isInteger(x))) {
    throw new Error(`--${name} must be ${integer ? "an integer" : "a number"} of at least ${min} (got "${value}")`);
  }
  return x;
};

/** Reads the file at `path` and makes the `what` ("model" or "photo") of it; an error names the file. */
const load = (what, path, make) => {
  let bytes;
  try {
    bytes = readFileSync(path);
  } catch (e) {
    throw new Error(`cannot read the ${what} ${path}: ${e.code === "ENOENT" ? "no such file" : e.message}`);
  }
  try {
    return make(bytes);
  } catch (e) {
    // The core's message names the file by its name (`the model “x.glb”: …`); this one by its path.
    const m = String(e?.message ?? e);
    const prefix = `the ${what} “${basename(path)}”: `;
    throw new Error(`cannot load the ${what} ${path}: ${m.startsWith(prefix) ? m.slice(prefix.length) : m}`);
  }
};

try {
  const { values: a } = parseArgs({
    options: {
      model: { type: "string" }, image: { type: "string" }, focal: { type: "string" },
      "ignore-exif": { type: "boolean" }, seed: { type: "string" }, top: { type: "string" },
      "time-limit": { type: "string" }, out: { type: "string" }, work: { type: "string" }, help: { type: "boolean", short: "h" },
    },
    strict: true,
  });
  if (a.help) {
    process.stdout.write(HELP + "\n");
    process.exit(0);
  }
  if (!a.model || !a.image) throw new Error("--model and --image are needed (node www/cli.mjs --help)");
  const focal = number("focal", a.focal, { min: 1e-9 });
  const seed = number("seed", a.seed, { integer: true }) ?? 1;
  const top = number("top", a.top, { integer: true, min: 1 });
  const limitMs = 1000 * (number("time-limit", a["time-limit"]) ?? Infinity);
  const here = dirname(fileURLToPath(import.meta.url));
  initSync({ module: readFileSync(join(here, "..", "pkg", "finepose_bg.wasm")) });
  const model = load("model", a.model, (bytes) => Model.fromBytes(bytes, basename(a.model)));
  const photo = load("photo", a.image, (bytes) => Photo.decode(bytes, basename(a.image)));
  const useExif = !a["ignore-exif"];
  if (focal === undefined && useExif && photo.exifFocal !== undefined) process.stderr.write(`focal length ${photo.exifFocalNote}\n`);
  const detector = new Detector(model, photo, { focal, useExif, seed, ...(top === undefined ? {} : { top }) });
  const tty = process.stderr.isTTY;
  const t0 = performance.now();
  let p, lastStage = "", json;
  do {
    p = detector.step(Math.min(1000, Math.max(1, limitMs - (performance.now() - t0))));
    if (tty) process.stderr.write(`\r${p.stage}: ${p.done}/${p.total}          `);
    else if (p.stage !== lastStage) process.stderr.write(`${p.stage}\n`);
    lastStage = p.stage;
    if (!p.finished && performance.now() - t0 >= limitMs) {
      json = detector.stop(); // undefined while nothing is verified: the run goes on
      if (json !== undefined) break;
    }
  } while (!p.finished);
  if (tty) process.stderr.write("\n");
  const standIn = detector.standIn();
  if (standIn) {
    process.stderr.write(`${basename(a.model)}: ${standIn.modelTriangles} triangles, rendered as a stand-in of ${standIn.triangles} up to the refinement\n`);
  }
  json ??= detector.result(); // focal_source included ("given", "exif" or "estimated")
  if (JSON.parse(json).stopped) process.stderr.write(`stopped after ${((performance.now() - t0) / 1000).toFixed(1)} s: the best detections verified so far\n`);
  if (a.work) {
    // Per stage its time and counts, each row's keys in order (the native CLI's shape).
    const timings = JSON.parse(json).timings_ms ?? {};
    const rows = Object.entries(detector.work()).map(([stage, counts]) => {
      const row = { ...counts, ms: timings[stage] ?? 0 };
      return [stage, Object.fromEntries(Object.entries(row).sort(([x], [y]) => (x < y ? -1 : 1)))];
    });
    writeFileSync(a.work, JSON.stringify(Object.fromEntries(rows), null, 2));
  }
  detector.free(); photo.free(); model.free();
  if (a.out) writeFileSync(a.out, json); else process.stdout.write(json + "\n");
} catch (e) {
  process.stderr.write(`finepose: ${e.message ?? e}\n`);
  process.exit(1);
}
