// Accuracy in the page, one generated scene per catalog model (issue 8): each scene is made at test
// time by `finepose scenes` (unoccluded, no blur or noise, over the validation photographs, which
// neither the background statistics nor the learnt scores saw), loaded by the URL API with its true
// focal length, run to `done`, and the top detection is scored against the ground truth by the
// native evaluator (symmetric Eq. 9). The floor is the rate measured when the test was written,
// rounded down: a change that loses correct poses in the page fails here. The goal is 80 %;
// docs/RESULTS.md has the rate on 36 such scenes.
import test from "node:test";
import { ROOT, serve, browser, checker } from "./harness.mjs";
import { execFileSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, relative } from "node:path";

const FINEPOSE = join(ROOT, "target/release/finepose");
const SEED = process.env.CATALOG_SEED ?? "8101";
// Scenes (of 9) whose top detection must be within Eq. 9 < 0.1: measured 6 of 9 (seed 8101, 2026-12-16,
// and 2026-12-21 with the outline's colour evidence; natively, 15 of 36 clean unoccluded scenes of
// seed 2001 had a correct top then, 24 of 36 on 2026-12-21), 5 of 9 with the turns (2026-12-21:
// lisabo_round 0.056 → 0.186, while the clean scenes went 24 → 29 of 36; docs/history/RESULTS-log.md, session 10),
// still 5 of 9 with the detectors' edges after surround inhibition (2026-12-22: lisabo_round 0.186 →
// 0.001, kallax 0.006 → 0.258; the clean scenes 29 → 33 of 36), 8 of 9 with the inhibited map
// everywhere (2026-12-22: refinement, coverage and G(P) too; kallax 0.083, linnmon 0.001, micke 0.005;
// malm 0.280 wrong; docs/history/RESULTS-log.md, session 12). 8 of 9 is also the goal (80 %, rounded up).
const FLOOR = 8;

const names = JSON.parse(readFileSync(join(ROOT, "www/assets/models/catalog.json"), "utf8")).models.map((m) => m.file);
const work = mkdtempSync(join(tmpdir(), "finepose-catalog-"));
const backgrounds = join(ROOT, "tests/data/fetched/photos/val");

/** Symmetric Eq. 9 of the page's top detection against the scene's truth, by the native evaluator. */
function topError(dir, detections) {
  const det = join(work, "det");
  rmSync(det, { recursive: true, force: true });
  mkdirSync(det);
  writeFileSync(join(det, "0000.json"), JSON.stringify({ detections: detections.slice(0, 1) }));
  execFileSync(FINEPOSE, ["eval", "--gt", join(dir, "gt"), "--det", det, "--models", join(dir, "models"), "--symmetric", "--json", join(work, "eval.json")], { stdio: "ignore" });
  // One image, one object: the median error is its top detection's.
  return JSON.parse(readFileSync(join(work, "eval.json"), "utf8")).mean.median_err;
}

test("accuracy in the page, one generated scene per catalog model", async (t) => {
  const check = checker(t);
  const server = await serve();
  // The scenes go where the page can fetch them by a relative URL (inside the site's folder when the
  // site is under test).
  const sceneRoot = join(server.scratch, "catalog");
  const { context, close } = await browser();
  try {
    const page = await context.newPage();
    // The main thread's long tasks that start once the run is running (as in detect.test.mjs: the task
    // that starts the run, the page's start-up decoding the inputs, is not the run's).
    await page.addInitScript(() => {
      window.__spans = [];
      window.__runningAt = Infinity;
      new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__spans.push([e.startTime, e.duration]); }).observe({ type: "longtask", buffered: true });
      new MutationObserver(() => { if (document.body.dataset.state === "running" && window.__runningAt === Infinity) window.__runningAt = performance.now(); })
        .observe(document, { subtree: true, attributes: true, attributeFilter: ["data-state"] });
      window.__runLongTasks = () => window.__spans.filter(([t]) => t > window.__runningAt).map(([, d]) => d);
    });
    const rows = [];
    for (const name of names) {
      const dir = join(sceneRoot, name.replace(/\.glb$/, ""));
      execFileSync(FINEPOSE, ["scenes", "--out", dir, "--seed", SEED, "--count", "1", "--models", join(ROOT, "www/assets/models", name),
        "--backgrounds", backgrounds, "--occluded", "0", "--clean"], { stdio: "ignore" });
      const gt = JSON.parse(readFileSync(join(dir, "gt/0000.json"), "utf8")).objects[0];
      const rel = relative(server.pageDir, dir);
      const image = readdirSync(join(dir, "images"))[0];
      const q = new URLSearchParams({ model: `${rel}/models/${name}`, image: `${rel}/images/${image}`, focal: String(gt.f), run: "1" });
      const t0 = Date.now();
      await page.goto(`${server.page}?${q}`);
      await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 180000 });
      const r = await page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, result: window.finepose.result, long: window.__runLongTasks(), sawRunning: window.__runningAt < Infinity }));
      const d = r.result?.detections ?? [];
      const err = r.state === "done" && d.length ? topError(dir, d) : Infinity;
      rows.push({ name, err, seconds: (Date.now() - t0) / 1000, longest: Math.max(0, ...r.long), state: r.state, error: r.error, sawRunning: r.sawRunning });
      console.log(`  info ${name}: top-1 Eq. 9 ${err.toFixed(3)}, ${((Date.now() - t0) / 1000).toFixed(1)} s, longest task ${Math.round(Math.max(0, ...r.long))} ms`);
    }
    await check(rows.every((r) => r.state === "done" && r.sawRunning), "every catalog scene runs (running, then done) in the page", JSON.stringify(rows.filter((r) => r.state !== "done")));
    const correct = rows.filter((r) => r.err < 0.1).length;
    console.log(`  info ${correct} of ${rows.length} top detections within Eq. 9 < 0.1 (goal 80 %)`);
    await check(correct >= FLOOR, `at least ${FLOOR} of ${rows.length} catalog scenes have a correct top detection`, `${correct}`);
    // Reported, not asserted: detect.test.mjs asserts the main thread's long tasks on its run, while
    // here nine page loads back to back meet start-up and scheduler noise (50–118 ms seen on CI).
    console.log(`  info longest main-thread task during the ${rows.length} runs: ${Math.round(Math.max(...rows.map((r) => r.longest)))} ms`);
  } finally {
    await close();
    server.stop();
    rmSync(sceneRoot, { recursive: true, force: true });
    rmSync(work, { recursive: true, force: true });
  }
});
