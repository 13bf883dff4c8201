// The detection session in the page: ?run=1 runs the whole pipeline a slice per animation frame,
// the state goes running → done, the result is the CLI's JSON shape, and Cancel stops a run that
// can then be started again.
import { ROOT, serve, browser, checks } from "./harness.mjs";
import { readFileSync } from "node:fs";
import { execFileSync } from "node:child_process";
import { join } from "node:path";

const t = checks();
const server = await serve();
const { context, close } = await browser();
try {
  const page = await context.newPage();
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  // Long tasks: recorded from the start of the page.
  await page.addInitScript(() => {
    window.__longTasks = [];
    new PerformanceObserver((l) => { for (const e of l.getEntries()) window.__longTasks.push(e.duration); }).observe({ type: "longtask", buffered: true });
  });
  const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
  const q = new URLSearchParams({ model: pair.model, image: pair.image, focal: String(pair.view.focal), run: "1" });
  await page.goto(`${server.url}/www/?${q}`);
  await page.waitForFunction(() => document.body.dataset.state === "running", null, { timeout: 30000 });
  t.ok(true, "?run=1 starts a detection");
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
  const r = await page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, result: window.fineposeResult, long: window.__longTasks, focal: document.getElementById("s-focal").value }));
  t.ok(r.state === "done", "the run finishes", JSON.stringify({ state: r.state, error: r.error }));
  const d = r.result?.detections ?? [];
  t.ok(d.length > 0 && d.every((x) => x.model === "lack.glb" && x.R.length === 3 && x.t.length === 3 && x.bbox.length === 4),
    "window.fineposeResult holds detections in the CLI's format", JSON.stringify(d[0] ?? null).slice(0, 200));
  t.ok(d.every((x, i) => i === 0 || d[i - 1].score >= x.score), "detections sorted best first");
  t.ok(Object.keys(r.result?.timings_ms ?? {}).includes("correspondences"), "timings per stage");
  // Determinism across builds: the page's detections equal the native CLI's for the same inputs and
  // seed, number for number (the JSON without the timings); the focal length is the slider's (whole pixels).
  const native = JSON.parse(execFileSync(join(ROOT, "target/release/finepose"),
    ["detect", "--model", join(ROOT, "www", pair.model), "--image", join(ROOT, "www", pair.image), "--focal", String(r.focal), "--seed", "1"], { encoding: "utf8" }));
  t.ok(JSON.stringify(d) === JSON.stringify(native.detections), "Chromium's detections equal the native CLI's, number for number",
    `${JSON.stringify(d[0] ?? null).slice(0, 160)} vs ${JSON.stringify(native.detections[0] ?? null).slice(0, 160)}`);
  const longest = Math.max(0, ...r.long);
  console.log(`  info long tasks: ${r.long.length}, longest ${Math.round(longest)} ms`);

  // Cancel mid-run, then run again to the end.
  await page.click("#run");
  await page.waitForFunction(() => document.body.dataset.state === "running");
  await page.click("#cancel");
  await page.waitForFunction(() => document.body.dataset.state === "idle");
  t.ok(true, "Cancel stops a run");
  await page.click("#run");
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
  const again = await page.evaluate(() => ({ state: document.body.dataset.state, result: window.fineposeResult }));
  t.ok(again.state === "done" && JSON.stringify(again.result.detections) === JSON.stringify(d), "a second run gives the same detections");
  t.ok(errors.length === 0, "no console errors", errors.join(" | "));
} finally {
  await close();
  server.stop();
}
t.finish();
