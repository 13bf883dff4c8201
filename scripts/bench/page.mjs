// The page in headless Chromium against the native CLI (issue 10): for N generated scenes (640 × 480,
// the project's default scene setting, f known from the ground truth, rounded to the focal slider's
// whole pixels), opens www/?model=…&image=…&focal=F&run=1 in a fresh page, waits for
// body[data-state] = done, and reports per run
//   - page: the detection's wall time (data-state running → done) and the whole visit (navigation →
//     done: wasm init, fetching and decoding the inputs, the detection);
//   - the page's compute: the sum of its timings_ms (time inside Detector.step, per stage), so the
//     rest of the run is the worker's start and its answers to view requests (or, on the main thread,
//     the frame schedule and the drawing);
//   - where the session ran (window.finepose.steps.mode: "worker", a module Web Worker, or "main", the
//     fallback: a slice per animation frame), its slices (count, budget, the longest and its stage) and
//     the main thread's draw steps (count, the longest);
//   - the longest main-thread task during the run (PerformanceObserver "longtask", tasks over 50 ms;
//     "none" if there was none);
//   - the wasm linear memory at the end (memory.buffer.byteLength; it only grows, so this is its peak):
//     the session's instance; in the worker it reports it (finepose.steps.memoryBytes), on the main
//     thread it is read from the instance the page creates (WebAssembly.instantiate* wrapped by an
//     init script);
//   - native: `finepose detect` on the same files, its wall time and the sum of its timings_ms;
//   - the ratios page / native (run wall time, and compute, each against native's sum of stages) and
//     whether the detections agree.
// Native and page runs alternate per scene, in one process, on the same inputs.
//
//   node scripts/bench/page.mjs [N] [SEED] [known|unknown] [worker|main|warm]
//     default 4 scenes of seed 2026, f known, the session in a worker; "unknown" passes no focal length to
//     either (both estimate it); "main" opens the page with ?worker=0 (the main-thread fallback);
//     "warm" opens it without ?run=1, waits until the worker made ahead has warmed up on the small
//     photo (window.finepose.spare, run.js), as it does while a user looks at the page, and presses Run.
//   FRESH=1: a new browser (a new profile) per scene, as for a first-time visitor: no compiled wasm
//     in Chromium's code cache (by default one browser serves every scene, and from the second page
//     on V8 may take the module's optimised code from that cache).
//     Needs pkg/ (scripts/build-wasm.sh --release) and target/release/finepose.
import { ROOT, serve, browser } from "../../tests/browser/harness.mjs";
import { execFileSync } from "node:child_process";
import { mkdirSync, readFileSync, readdirSync, rmSync } from "node:fs";
import { cpus, loadavg } from "node:os";
import { join } from "node:path";
import { performance } from "node:perf_hooks";

const n = Number(process.argv[2] ?? 4);
const seed = process.argv[3] ?? "2026";
const known = (process.argv[4] ?? "known") === "known";
const onMain = process.argv[5] === "main";
const warm = process.argv[5] === "warm";
const bin = join(ROOT, "target/release/finepose");
const dir = join(ROOT, "target/bench-page"); // inside the served root, ignored by git
const load = () => loadavg().map((x) => x.toFixed(2)).join(", ");
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); const m = s.length >> 1; return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2; };

rmSync(dir, { recursive: true, force: true });
mkdirSync(dir, { recursive: true });
execFileSync(bin, ["scenes", "--out", join(dir, "scenes"), "--seed", seed, "--count", String(n),
  "--backgrounds", join(ROOT, "tests/data/fetched/photos/val")], { stdio: "ignore" });
const stems = readdirSync(join(dir, "scenes/images")).map((f) => f.replace(/\.png$/, "")).sort();

console.log(`load average before: ${load()} (${cpus().length} cores); ${n} scenes of seed ${seed}, f ${known ? "known" : "unknown"}${onMain ? ", ?worker=0" : ""}${warm ? ", Run pressed once the worker is warm" : ""}`);
const fresh = process.env.FRESH === "1";
const server = await serve({ layout: "www" }); // the repository root: its scenes are in target/
let { context, close } = await browser();
const rows = [];
try {
  for (const stem of stems) {
    if (fresh && rows.length) { await close(); ({ context, close } = await browser()); }
    const gt = JSON.parse(readFileSync(join(dir, "scenes/gt", `${stem}.json`), "utf8")).objects[0];
    const focal = String(Math.round(gt.f));
    const model = `scenes/models/${gt.model}`, image = `scenes/images/${stem}.png`;

    // Native, the same files and focal length.
    const t0 = performance.now();
    const native = JSON.parse(execFileSync(bin, ["detect", "--model", join(dir, model), "--image", join(dir, image),
      ...(known ? ["--focal", focal] : []), "--seed", "1"], { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] }));
    const nativeWall = performance.now() - t0;

    // The page, in a fresh tab (a fresh wasm instance, so its memory is this run's alone).
    const page = await context.newPage();
    await page.addInitScript(() => {
      window.__states = [];
      window.__longTasks = [];
      new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__longTasks.push([e.startTime, e.duration]); })
        .observe({ type: "longtask", buffered: true });
      const mark = () => window.__states.push([document.body.dataset.state, performance.now()]);
      new MutationObserver(mark).observe(document, { subtree: true, attributes: true, attributeFilter: ["data-state"] });
      const keep = (p) => p.then((r) => { const i = r.instance ?? r; if (i.exports?.memory) window.__wasmMemory = i.exports.memory; return r; });
      const { instantiate, instantiateStreaming } = WebAssembly;
      WebAssembly.instantiate = (...a) => keep(instantiate.apply(WebAssembly, a));
      if (instantiateStreaming) WebAssembly.instantiateStreaming = (...a) => keep(instantiateStreaming.apply(WebAssembly, a));
    });
    const q = new URLSearchParams({ model: `../target/bench-page/${model}`, image: `../target/bench-page/${image}`, ...(known ? { focal } : {}), ...(warm ? {} : { run: "1" }), ...(onMain ? { worker: "0" } : {}) });
    await page.goto(`${server.url}/www/?${q}`);
    let warmUp = null;
    if (warm) {
      await page.waitForFunction(() => window.finepose.spare?.state === "warm", null, { timeout: 120000, polling: 50 });
      warmUp = await page.evaluate(() => window.finepose.spare.warmUp);
      await page.click("#run");
    }
    await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 300000, polling: 50 });
    const r = await page.evaluate(() => ({
      state: document.body.dataset.state, error: document.body.dataset.error, states: window.__states,
      steps: window.finepose.steps, memory: window.__wasmMemory?.buffer.byteLength, result: window.finepose.result,
      nav: performance.timeOrigin, longTasks: window.__longTasks,
    }));
    await page.close();
    if (r.state !== "done") throw new Error(`${stem}: the page ended in ${r.state}: ${r.error}`);
    const at = (s) => r.states.find(([x]) => x === s)?.[1];
    // Long tasks of the run: those that start after data-state turned "running" and before "done" (the
    // task that starts the run, here the page's start-up with ?run=1, which decodes the inputs, is not the run's).
    const inRun = r.longTasks.filter(([t]) => t > at("running") && t < at("done")).map(([, d]) => d);
    // fineposeSteps before the worker (one slice per frame: count, budgetMs, longestMs, longestStage)
    // and after it (mode, slices, sliceBudgetMs, sliceLongestMs, sliceLongestStage, draws, drawLongestMs).
    const st = r.steps;
    const steps = {
      mode: st.mode ?? "main", slices: st.slices ?? st.count, budget: st.sliceBudgetMs ?? st.budgetMs,
      sliceLongest: st.sliceLongestMs ?? st.longestMs, sliceStage: st.sliceLongestStage ?? st.longestStage,
      draws: st.draws ?? st.count, drawLongest: st.drawLongestMs ?? st.longestMs,
    };
    const nativeSum = Object.values(native.timings_ms).reduce((a, b) => a + b, 0);
    const row = {
      stem, model: gt.model, nativeWall, nativeSum, pageRun: at("done") - at("running"), pageVisit: at("done"),
      pageCompute: Object.values(r.result.timings_ms).reduce((a, b) => a + b, 0),
      steps, longTask: inRun.length ? Math.max(...inRun) : 0, memory: st.memoryBytes ?? r.memory, same: JSON.stringify(r.result.detections) === JSON.stringify(native.detections),
      pageStages: r.result.timings_ms, nativeStages: native.timings_ms,
      // From the worker's start message to the slice that verified the first detection (worker only).
      firstVerified: st.worker?.firstVerifiedMs, warmUp,
    };
    rows.push(row);
    console.log(`  ${stem} ${gt.model}: native ${(nativeSum / 1000).toFixed(2)} s, page ${(row.pageRun / 1000).toFixed(2)} s` +
      (row.firstVerified === undefined ? "" : `, first verified outline after ${(row.firstVerified / 1000).toFixed(2)} s`) +
      (warmUp ? ` (after a ${(warmUp.ms / 1000).toFixed(2)} s warm-up${warmUp.complete ? "" : ", cut short"})` : ""));
  }
} finally {
  await close();
  server.stop();
}

const s = (ms) => (ms / 1000).toFixed(2);
console.log("\n| scene | model | native wall s | native stages s | page run s | page visit s | page compute s | run / native | compute / native | session in | slices | longest slice ms (budget, stage) | main-thread draw steps | longest draw step ms | longest main-thread task ms | wasm memory MB | same detections |");
console.log("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
for (const r of rows) {
  console.log(`| ${r.stem} | ${r.model} | ${s(r.nativeWall)} | ${s(r.nativeSum)} | ${s(r.pageRun)} | ${s(r.pageVisit)} | ${s(r.pageCompute)} | ${(r.pageRun / r.nativeSum).toFixed(2)}× | ${(r.pageCompute / r.nativeSum).toFixed(2)}× | ${r.steps.mode} | ${r.steps.slices} | ${r.steps.sliceLongest.toFixed(1)} (${r.steps.budget}, ${r.steps.sliceStage}) | ${r.steps.draws} | ${r.steps.drawLongest.toFixed(1)} | ${r.longTask ? r.longTask.toFixed(0) : "none"} | ${r.memory === undefined ? "?" : (r.memory / 2 ** 20).toFixed(1)} | ${r.same ? "yes" : "NO"} |`);
}
const ratios = rows.map((r) => r.pageRun / r.nativeSum), cratios = rows.map((r) => r.pageCompute / r.nativeSum);
console.log(`\nmedian: native stages ${s(median(rows.map((r) => r.nativeSum)))} s, page run ${s(median(rows.map((r) => r.pageRun)))} s, ` +
  `page compute ${s(median(rows.map((r) => r.pageCompute)))} s; run / native ${median(ratios).toFixed(2)}× (range ${Math.min(...ratios).toFixed(2)}–${Math.max(...ratios).toFixed(2)}×), ` +
  `compute / native ${median(cratios).toFixed(2)}× (range ${Math.min(...cratios).toFixed(2)}–${Math.max(...cratios).toFixed(2)}×), ` +
  `longest slice ${Math.max(...rows.map((r) => r.steps.sliceLongest)).toFixed(1)} ms, longest main-thread draw step ${Math.max(...rows.map((r) => r.steps.drawLongest)).toFixed(1)} ms, ` +
  `first verified outline ${rows.every((r) => r.firstVerified !== undefined) ? `${s(median(rows.map((r) => r.firstVerified)))} s` : "– (main thread)"}, ` +
  `longest main-thread task ${Math.max(...rows.map((r) => r.longTask)) ? `${Math.max(...rows.map((r) => r.longTask)).toFixed(0)} ms` : "none over 50 ms"}, peak wasm memory ${(Math.max(...rows.map((r) => r.memory ?? 0)) / 2 ** 20).toFixed(1)} MB`);

// Per stage, medians over the scenes: the page's own timings_ms (wall time per stage, frames included) against native.
const stages = Object.keys(rows[0].nativeStages);
console.log("\n| stage | native ms | page ms | page / native |");
console.log("|---|---|---|---|");
for (const k of stages) {
  const a = median(rows.map((r) => r.nativeStages[k]));
  // The page loads the model before the run, so its session has no "model" stage.
  if (rows.some((r) => r.pageStages[k] === undefined)) { console.log(`| ${k} | ${a.toFixed(0)} | – (at page load) | – |`); continue; }
  const b = median(rows.map((r) => r.pageStages[k]));
  console.log(`| ${k} | ${a.toFixed(0)} | ${b.toFixed(0)} | ${(b / a).toFixed(2)}× |`);
}
console.log(`\nload average after: ${load()} (${cpus().length} cores)`);
