// Does a warm-up help wasm? Runs the session (pkg/, the page's package) on a small photo first,
// then on the real one, and prints the real run's time per stage; without "warm" it runs cold.
// In Node, three runs each alternating on the LACK scene of the page bench (session 21): the real
// run 2.81–3.10 s after a 1.1–1.3 s warm-up on a 160 × 120 copy, against 3.44–4.02 s cold (V8's
// tier-up of the hot functions, and the linear memory already grown). Run each case in its own
// process: the module is instantiated once per process.
//
//   scripts/build-wasm.sh --release
//   node scripts/bench/warm.mjs MODEL.glb IMAGE FOCAL SMALL_IMAGE [warm]
//     SMALL_IMAGE: the warm-up photo (e.g. the image scaled to a quarter); its focal length is FOCAL / 4.
import { readFileSync } from "node:fs";
import { join, basename, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { initSync, Model, Photo, Detector } from "../../pkg/finepose.js";

const root = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
const [modelPath, imagePath, focal, smallPath, warm] = process.argv.slice(2);
if (!modelPath || !imagePath || !focal || !smallPath) {
  console.error("usage: node scripts/bench/warm.mjs MODEL.glb IMAGE FOCAL SMALL_IMAGE [warm]");
  process.exit(2);
}
initSync({ module: readFileSync(join(root, "pkg", "finepose_bg.wasm")) });
const model = Model.fromBytes(readFileSync(modelPath), basename(modelPath));

/** One whole session, a unit per step; its wall time and the time per stage (ms). */
function run(path, f) {
  const detector = new Detector(model, Photo.decode(readFileSync(path)), { focal: f, seed: 1 });
  const perStage = {};
  let p = { stage: "image", finished: false };
  const t0 = performance.now();
  while (!p.finished) {
    const stage = p.stage;
    const a = performance.now();
    p = detector.step(0);
    perStage[stage] = (perStage[stage] ?? 0) + performance.now() - a;
  }
  return [performance.now() - t0, perStage];
}

let warmMs = 0;
if (warm === "warm") {
  const a = performance.now();
  run(smallPath, Number(focal) / 4);
  warmMs = performance.now() - a;
}
const [ms, perStage] = run(imagePath, Number(focal));
const stages = Object.entries(perStage).map(([k, v]) => `${k} ${v.toFixed(0)}`).join(", ");
console.log(`warm-up ${warm === "warm" ? `${warmMs.toFixed(0)} ms` : "none"}: run ${ms.toFixed(0)} ms (${stages})`);
