// Times every indivisible unit of the detection session in wasm (pkg/, the page's package): the
// session is stepped one unit per call (`step(0)` does exactly one unit) and each call is timed with
// performance.now(). Prints per stage the units, their total, median and longest time, and the ten
// longest units overall with their progress (stage, done / total), so that a unit that would block
// an animation frame can be found and split.
//
//   scripts/build-wasm.sh --release
//   node scripts/bench/units.mjs [MODEL.glb IMAGE.png FOCAL]     # default: the page's bundled pair
import { readFileSync } from "node:fs";
import { join, basename, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { initSync, Model, Photo, Detector } from "../../pkg/finepose.js";

const root = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
const pair = JSON.parse(readFileSync(join(root, "www/assets/default.json"), "utf8"));
const [modelPath = join(root, "www", pair.model), imagePath = join(root, "www", pair.image), focalArg = String(Math.round(pair.view.focal))] = process.argv.slice(2);
initSync({ module: readFileSync(join(root, "pkg", "finepose_bg.wasm")) });
const model = Model.fromBytes(readFileSync(modelPath), basename(modelPath));
const photo = Photo.decode(readFileSync(imagePath));
const detector = new Detector(model, photo, { focal: focalArg ? Number(focalArg) : undefined, seed: 1 });

const units = [];
let p = { stage: "image", done: 0, total: 1, finished: false };
const t0 = performance.now();
while (!p.finished) {
  const before = p;
  const a = performance.now();
  p = detector.step(0);
  const ms = performance.now() - a;
  // The unit belongs to the stage the session was in before it (its cursor).
  units.push({ ms, stage: before.finished ? p.stage : before.stage, at: `${before.done}/${before.total}`, after: `${p.stage} ${p.done}/${p.total}` });
}
const wall = performance.now() - t0;
const stages = [...new Set(units.map((u) => u.stage))];
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)] ?? 0; };
console.log(`${units.length} units in ${wall.toFixed(0)} ms (${basename(modelPath)} in ${basename(imagePath)})`);
console.log("stage            units   total ms  median ms  longest ms");
for (const s of stages) {
  const ms = units.filter((u) => u.stage === s).map((u) => u.ms);
  console.log(`${s.padEnd(16)} ${String(ms.length).padStart(5)} ${ms.reduce((a, b) => a + b, 0).toFixed(0).padStart(10)} ${median(ms).toFixed(1).padStart(10)} ${Math.max(...ms).toFixed(1).padStart(11)}`);
}
console.log("longest units:");
for (const u of [...units].sort((a, b) => b.ms - a.ms).slice(0, 12)) console.log(`  ${u.ms.toFixed(1).padStart(7)} ms  ${u.stage} at ${u.at} -> ${u.after}`);
