// The kernels' work per stage (finepose::work) against the time per stage, natively and in wasm
// (issue 27's "profile that counts"). For each of N scenes of `finepose scenes` (the page bench's
// setting, f known unless "unknown"), runs `finepose detect --work` and the same session in wasm
// in Node (pkg/, a unit per step, each unit's time to its stage), checks that both count the same
// work, and prints per stage the counts (sums over the scenes) and the time: native ms, wasm ms,
// wasm / native, and native and wasm nanoseconds per rasterised pixel where the stage renders.
//
//   node scripts/bench/work.mjs [N] [SEED] [known|unknown]
//     default 4 scenes of seed 2026 (those of scripts/bench/page.mjs), f known.
//     Needs pkg/ (scripts/build-wasm.sh --release) and target/release/finepose.
import { execFileSync } from "node:child_process";
import { mkdirSync, readFileSync, readdirSync, rmSync } from "node:fs";
import { cpus, loadavg, tmpdir } from "node:os";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { performance } from "node:perf_hooks";
import { initSync, Model, Photo, Detector } from "../../pkg/finepose.js";

const root = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
const n = Number(process.argv[2] ?? 4);
const seed = process.argv[3] ?? "2026";
const known = (process.argv[4] ?? "known") === "known";
const bin = join(root, "target/release/finepose");
const dir = join(tmpdir(), `finepose-work-${process.pid}`);
const KERNELS = ["renders", "pixels_rasterised", "edge_maps", "distance_transforms", "hog_cells", "coverage_lookups", "lm_iterations"];

rmSync(dir, { recursive: true, force: true });
mkdirSync(dir, { recursive: true });
execFileSync(bin, ["scenes", "--out", join(dir, "scenes"), "--seed", seed, "--count", String(n),
  "--backgrounds", join(root, "tests/data/fetched/photos/val")], { stdio: "ignore" });
initSync({ module: readFileSync(join(root, "pkg", "finepose_bg.wasm")) });
console.log(`load average before: ${loadavg().map((x) => x.toFixed(2)).join(", ")} (${cpus().length} cores); ${n} scenes of seed ${seed}, f ${known ? "known" : "unknown"}`);

/** @type {Record<string, {native: Record<string, number>, wasm: Record<string, number>, nativeMs: number, wasmMs: number}>} */
const sums = {};
let same = 0;
for (const file of readdirSync(join(dir, "scenes/images")).sort()) {
  const stem = file.replace(/\.png$/, "");
  const gt = JSON.parse(readFileSync(join(dir, "scenes/gt", `${stem}.json`), "utf8")).objects[0];
  const model = join(dir, "scenes/models", gt.model), image = join(dir, "scenes/images", file);
  const focal = Math.round(gt.f);
  const workFile = join(dir, `${stem}-work.json`);
  execFileSync(bin, ["detect", "--model", model, "--image", image, ...(known ? ["--focal", String(focal)] : []), "--seed", "1",
    "--work", workFile], { stdio: ["ignore", "ignore", "ignore"] });
  const native = JSON.parse(readFileSync(workFile, "utf8"));

  const detector = new Detector(Model.fromBytes(readFileSync(model), gt.model), Photo.decode(readFileSync(image)),
    { focal: known ? focal : undefined, seed: 1 });
  /** @type {Record<string, number>} */
  const wasmMs = {};
  let p = { stage: "image", finished: false };
  while (!p.finished) {
    const stage = p.stage, t0 = performance.now();
    p = detector.step(0);
    wasmMs[stage] = (wasmMs[stage] ?? 0) + performance.now() - t0;
  }
  const wasm = detector.work();
  detector.free();
  const agree = Object.keys(native).every((s) => KERNELS.every((k) => native[s][k] === (wasm[s]?.[k] ?? 0)));
  same += agree ? 1 : 0;
  for (const [stage, row] of Object.entries(native)) {
    const acc = sums[stage] ??= { native: {}, wasm: {}, nativeMs: 0, wasmMs: 0 };
    for (const k of KERNELS) {
      acc.native[k] = (acc.native[k] ?? 0) + row[k];
      acc.wasm[k] = (acc.wasm[k] ?? 0) + (wasm[stage]?.[k] ?? 0);
    }
    acc.nativeMs += row.ms;
    acc.wasmMs += wasmMs[stage] ?? 0;
  }
  console.log(`  ${stem} ${gt.model}: native ${Object.values(native).reduce((a, r) => a + r.ms, 0).toFixed(0)} ms, wasm ${Object.values(wasmMs).reduce((a, b) => a + b, 0).toFixed(0)} ms, same work: ${agree ? "yes" : "NO"}`);
}
rmSync(dir, { recursive: true, force: true });

const order = ["image", "model", "detectors", "correspondences", "candidates", "scoring", "refinement"];
console.log(`\nsums over ${n} scenes; the same work natively and in wasm in ${same} of ${n}\n`);
console.log(`| stage | ${KERNELS.join(" | ")} | native ms | wasm ms | wasm / native | ns per rasterised pixel, native / wasm |`);
console.log(`|---|${KERNELS.map(() => "---").join("|")}|---|---|---|---|`);
for (const stage of order.filter((s) => sums[s])) {
  const r = sums[stage], px = r.native.pixels_rasterised;
  const perPx = px > 0 ? `${(1e6 * r.nativeMs / px).toFixed(1)} / ${(1e6 * r.wasmMs / px).toFixed(1)}` : "–";
  console.log(`| ${stage} | ${KERNELS.map((k) => r.native[k].toLocaleString("en")).join(" | ")} | ${r.nativeMs.toFixed(0)} | ${r.wasmMs.toFixed(0)} | ${(r.wasmMs / r.nativeMs).toFixed(2)}× | ${perPx} |`);
}
console.log(`\nload average after: ${loadavg().map((x) => x.toFixed(2)).join(", ")}`);
