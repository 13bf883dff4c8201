// Several models in the page (issue 28 item 3): a generated scene with two catalog models standing
// apart in one photo (`finepose scenes --objects 2`, exact ground truth for both) is loaded by the
// URL API with both models (?model=A&model=B) and run: the page runs one Detector per model, one
// after the other in the worker, and says which model it is on; both models are found (each model's
// top detection within symmetric Eq. 9 < 0.1 of its truth, by the native evaluator); the page's
// merged detections equal the native CLI's with both --model, number for number, and equal the
// cross-model rule applied here to each model's own detections (CLI runs with one --model each):
// one object region is explained by one model, the better-scored wins (IoU above 0.5 with a
// better-scored detection of another model drops a detection; src/detection.rs); the legend lists
// both models in distinct colours and the result view draws each model's outline in its colour
// inside its box; Stop in the first model keeps what it verified and skips the second (marked
// stopped, the page says so), Stop as the second starts keeps the first's detections; Cancel in the
// second model ends the run; without Workers the main thread gives the same; the model list
// removes a model.
//
// It needs the scenes generator's --objects and the CLI's rule: FINEPOSE names the native binary
// (default target/release/finepose).
import test from "node:test";
import { ROOT, serve, browser, checker, watchRequests, pageErrors } from "./harness.mjs";
import { execFileSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, relative } from "node:path";

const FINEPOSE = process.env.FINEPOSE ?? join(ROOT, "target/release/finepose");
// Scene 15 of the batch seed 9101 with KALLAX and LACK (picked when the test was written among 18:
// both tops right natively, confidence 0.93 / 0.63, and the rule drops one of the detections).
const SEED = "9101";
const INDEX = "15";
const MODELS = ["kallax.glb", "lack.glb"];
// The rule's threshold (src/detection.rs, CROSS_MODEL_MAX_IOU).
const MAX_IOU = 0.5;

const work = mkdtempSync(join(tmpdir(), "finepose-models-"));
const run = (args) => execFileSync(FINEPOSE, args, { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] });

function iou(a, b) {
  const w = Math.max(0, Math.min(a[2], b[2]) - Math.max(a[0], b[0]));
  const h = Math.max(0, Math.min(a[3], b[3]) - Math.max(a[1], b[1]));
  const inter = w * h, union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter;
  return union > 0 ? inter / union : 0;
}

/** The cross-model rule, written here from its statement: best score first (stable), a detection is
 * dropped when it overlaps a kept detection of another model by more than MAX_IOU. */
function oneModelPerRegion(detections) {
  const kept = [];
  for (const d of detections.map((d, i) => [d, i]).sort((x, y) => y[0].score - x[0].score || x[1] - y[1]).map(([d]) => d)) {
    if (!kept.some((k) => k.model !== d.model && iou(k.bbox, d.bbox) > MAX_IOU)) kept.push(d);
  }
  return kept;
}

/** Symmetric Eq. 9 of `detection` against the truth of its model's object, by the native evaluator. */
function eq9(dir, gt, detection) {
  const g = join(work, "gt"), det = join(work, "det");
  for (const d of [g, det]) { rmSync(d, { recursive: true, force: true }); mkdirSync(d); }
  const stem = gt.image.replace(/\.png$/, "");
  writeFileSync(join(g, `${stem}.json`), JSON.stringify({ ...gt, objects: gt.objects.filter((o) => o.model === detection.model) }));
  writeFileSync(join(det, `${stem}.json`), JSON.stringify({ detections: [detection] }));
  execFileSync(FINEPOSE, ["eval", "--gt", g, "--det", det, "--models", join(dir, "models"), "--symmetric", "--json", join(work, "eval.json")], { stdio: "ignore" });
  return JSON.parse(readFileSync(join(work, "eval.json"), "utf8")).mean.median_err;
}

test("several models in the page", async (t) => {
  const check = checker(t);
  const server = await serve();
  const dir = join(server.scratch, "two-models");
  const { context, close } = await browser();
  const requests = watchRequests(context);
  try {
    // The scene and the native detections.
    run(["scenes", "--out", dir, "--seed", SEED, "--first", INDEX, "--count", "1", "--objects", "2",
      "--models", MODELS.map((m) => join(ROOT, "www/assets/models", m)).join(","),
      "--backgrounds", join(ROOT, "tests/data/fetched/photos/val"), "--clean"]);
    const stem = INDEX.padStart(4, "0");
    const gt = JSON.parse(readFileSync(join(dir, "gt", `${stem}.json`), "utf8"));
    await check(gt.objects.length === 2 && MODELS.every((m) => gt.objects.some((o) => o.model === m)) && iou(gt.objects[0].bbox, gt.objects[1].bbox) === 0,
      "the generated scene has ground truth for both models, apart", JSON.stringify(gt.objects.map((o) => [o.model, o.bbox])));
    const image = join(dir, "images", `${stem}.png`);
    const focal = String(gt.objects[0].f);
    const detect = (models) => JSON.parse(run(["detect", ...models.flatMap((m) => ["--model", join(dir, "models", m)]), "--image", image, "--focal", focal, "--seed", "1"]));
    const t0 = Date.now();
    const native = detect(MODELS);
    const own = MODELS.map((m) => detect([m]).detections);
    console.log(`  info native: ${((Date.now() - t0) / 1000).toFixed(1)} s for the two models together and each alone`);

    // The page: both models by the URL API, run to the end.
    const page = await context.newPage();
    const errors = pageErrors(page);
    // Every status line the page shows (the progress names the model).
    await page.addInitScript(() => {
      window.__statuses = new Set();
      new MutationObserver(() => window.__statuses.add(document.getElementById("status")?.textContent ?? ""))
        .observe(document, { subtree: true, childList: true, characterData: true });
    });
    const rel = relative(server.pageDir, dir);
    const q = new URLSearchParams([...MODELS.map((m) => ["model", `${rel}/models/${m}`]), ["image", `${rel}/images/${stem}.png`], ["focal", focal], ["run", "1"]]);
    const p0 = Date.now();
    await page.goto(`${server.page}?${q}`);
    await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 300000 });
    const seconds = (Date.now() - p0) / 1000;
    const r = await page.evaluate(() => ({
      state: document.body.dataset.state, error: document.body.dataset.error, result: window.finepose.result,
      statuses: [...window.__statuses], status: document.getElementById("status").textContent,
      list: [...document.querySelectorAll("#model-list li")].map((li) => li.dataset.model),
      steps: window.finepose.steps,
    }));
    console.log(`  info page: ${seconds.toFixed(1)} s; ${r.status}`);
    await check(r.state === "done", "the run of both models finishes", JSON.stringify({ state: r.state, error: r.error }));
    await check(JSON.stringify(r.list) === JSON.stringify(MODELS), "?model=A&model=B loads both models, listed in that order", JSON.stringify(r.list));
    await check(r.steps?.mode === "worker", "the models run in the worker", r.steps?.mode);
    const progress = (k) => r.statuses.some((s) => new RegExp(`^model ${k} of 2: ${MODELS[k - 1].replace(".glb", "")} — (image|model|detectors|correspondences|candidates|scoring|refinement):`).test(s));
    await check(progress(1) && progress(2), "the progress says which model of how many (model 1 of 2: kallax — ...)", JSON.stringify(r.statuses.filter((s) => /^model/.test(s)).slice(0, 3)));
    const d = r.result?.detections ?? [];
    await check(MODELS.every((m) => d.some((x) => x.model === m)) && d.every((x) => MODELS.includes(x.model)),
      "window.finepose.result lists detections of both models, each naming its model", JSON.stringify(d.map((x) => x.model)));
    await check(JSON.stringify(d) === JSON.stringify(native.detections), "the page's merged detections equal the native CLI's with both --model, number for number",
      `${d.length} vs ${native.detections.length}`);
    const expected = oneModelPerRegion(own.flat());
    const dropped = own.flat().length - expected.length;
    console.log(`  info the rule kept ${expected.length} of ${own.flat().length} detections (${own.map((o, i) => `${MODELS[i]} ${o.length}`).join(", ")}), dropped ${dropped}`);
    await check(JSON.stringify(d) === JSON.stringify(expected) && dropped > 0,
      "they are each model's own detections merged by the rule (a detection over a better-scored one of another model, IoU > 0.5, dropped)", `${dropped} dropped`);
    const clash = d.flatMap((a, i) => d.slice(0, i).filter((b) => b.model !== a.model && iou(a.bbox, b.bbox) > MAX_IOU).map((b) => [b.model, a.model]));
    await check(clash.length === 0, "no two detections of different models explain one region", JSON.stringify(clash));
    await check(d.every((x, i) => i === 0 || d[i - 1].score >= x.score), "detections sorted best first");
    await check(Object.keys(r.result?.timings_ms ?? {}).some((k) => k === "refinement (lack.glb)"), "timings per stage and model, as the CLI names them", JSON.stringify(Object.keys(r.result?.timings_ms ?? {})));
    const errs = MODELS.map((m) => { const top = d.find((x) => x.model === m); return top ? eq9(dir, gt, top) : Infinity; });
    console.log(`  info top detection per model, symmetric Eq. 9: ${MODELS.map((m, i) => `${m} ${errs[i].toFixed(3)}`).join(", ")}`);
    await check(errs.every((e) => e < 0.1), "both models are found: each model's top detection within Eq. 9 < 0.1 of its truth", JSON.stringify(errs));

    // The legend and the outlines, each model in its colour inside its best detection's box.
    const v = await page.evaluate(async () => {
      const select = document.getElementById("stage-view");
      select.value = "result"; select.dispatchEvent(new Event("change")); await window.finepose.drawing;
      await new Promise((r) => setTimeout(r, 50));
      const canvas = document.getElementById("view");
      const { width: w, height: h } = canvas;
      const px = canvas.getContext("2d", { willReadFrequently: true }).getImageData(0, 0, w, h).data;
      const legend = [...document.querySelectorAll("#model-swatches span")].map((s) => ({ model: s.dataset.model, colour: s.dataset.colour, text: s.textContent }));
      const scale = w / Number(document.getElementById("s-x").max);
      const rgb = (hex) => [1, 3, 5].map((k) => parseInt(hex.slice(k, k + 2), 16));
      const outlines = legend.map(({ model, colour }) => {
        const [r, g, b] = rgb(colour);
        const box = window.finepose.result.detections.find((x) => x.model === model).bbox.map((v) => v * scale);
        let inside = 0, outside = 0;
        for (let i = 0; i < w * h; i++) {
          if (Math.abs(px[4 * i] - r) + Math.abs(px[4 * i + 1] - g) + Math.abs(px[4 * i + 2] - b) > 40) continue;
          const x = i % w, y = Math.floor(i / w);
          if (x >= box[0] - 3 && x < box[2] + 3 && y >= box[1] - 3 && y < box[3] + 3) inside++; else outside++;
        }
        return { model, inside, outside };
      });
      return { shown: !document.getElementById("model-legend").hidden, legend, outlines, items: [...document.querySelectorAll("#results li")].map((li) => li.dataset.model) };
    });
    console.log(`  info legend: ${v.legend.map((l) => `${l.text} ${l.colour}`).join("; ")}; outline pixels ${JSON.stringify(v.outlines)}`);
    await check(v.shown && JSON.stringify(v.legend.map((l) => l.model)) === JSON.stringify(MODELS) && new Set(v.legend.map((l) => l.colour)).size === 2,
      "the result view shows a legend: both models, in distinct colours", JSON.stringify(v.legend));
    await check(v.outlines.every((o) => o.inside > 100 && o.outside < 0.02 * o.inside), "each model's outline is drawn in its colour, inside its detection's box", JSON.stringify(v.outlines));
    await check(JSON.stringify(v.items) === JSON.stringify(d.map((x) => x.model)), "the detections list names each detection's model", JSON.stringify(v.items));

    // Stop in the first model's refinement: its verified detections are kept, the second is skipped.
    await page.click("#run");
    await page.waitForFunction(() => /^model 1 of 2: kallax — refinement:/.test(document.getElementById("status").textContent), null, { timeout: 180000, polling: 20 });
    const stopped = await page.evaluate(() => new Promise((resolve) => {
      const press = () => {
        if (document.body.dataset.state !== "running") {
          resolve({ state: document.body.dataset.state, result: window.finepose.result, status: document.getElementById("status").textContent });
          return;
        }
        document.getElementById("stop").click();
        setTimeout(press, 100);
      };
      press();
    }));
    console.log(`  info Stop in model 1: ${stopped.status}`);
    await check(stopped.state === "done" && stopped.result?.stopped === true && stopped.result.detections.length > 0 && stopped.result.detections.every((x) => x.model === MODELS[0]),
      "Stop in the first model keeps its verified detections and skips the second, marked stopped", JSON.stringify({ state: stopped.state, stopped: stopped.result?.stopped, models: stopped.result?.detections?.map((x) => x.model) }));
    await check(/^Stopped after \d+ ms \(in model 1 of 2, kallax\.glb; skipped: lack\.glb\)/.test(stopped.status), "... and the page says which model was stopped and which skipped", stopped.status);

    // Stop as the second model starts (nothing of it verified yet): the run ends with the first
    // model's detections, marked stopped (the second's skipped), its timings still named per model.
    await page.click("#run");
    await page.waitForFunction(() => /^model 2 of 2:/.test(document.getElementById("status").textContent), null, { timeout: 180000, polling: 20 });
    await page.click("#stop");
    await page.waitForFunction(() => document.body.dataset.state !== "running", null, { timeout: 10000 }).catch(() => {});
    const second = await page.evaluate(() => ({ state: document.body.dataset.state, result: window.finepose.result, status: document.getElementById("status").textContent }));
    console.log(`  info Stop as model 2 starts: ${second.status}`);
    const first = d.filter((x) => x.model === MODELS[0]);
    await check(second.state === "done" && second.result?.stopped === true && JSON.stringify(second.result.detections) === JSON.stringify(own[0])
      && Object.keys(second.result.timings_ms).every((k) => k.endsWith(` (${MODELS[0]})`)),
    "Stop before the second model verified anything keeps the first model's detections (all of them, none explained away), marked stopped",
    JSON.stringify({ state: second.state, stopped: second.result?.stopped, n: second.result?.detections?.length, first: first.length, timings: Object.keys(second.result?.timings_ms ?? {}) }));
    await check(/^Stopped after \d+ ms \(in model 2 of 2, lack\.glb\)/.test(second.status), "... and the page says so", second.status);

    // Cancel in the second model ends the run.
    await page.click("#run");
    await page.waitForFunction(() => /^model 2 of 2:/.test(document.getElementById("status").textContent), null, { timeout: 180000, polling: 20 });
    await page.click("#cancel");
    await page.waitForFunction(() => document.body.dataset.state === "idle", null, { timeout: 5000 }).catch(() => {});
    await check(await page.evaluate(() => document.body.dataset.state === "idle" && document.getElementById("status").textContent === "Cancelled."), "Cancel in the second model ends the run");

    // Without Workers (?worker=0) the models run one after the other on the main thread: the same.
    const fallback = await context.newPage();
    fallback.on("console", (m) => { if (m.type() === "error") errors.push(`fallback: ${m.text()}`); });
    fallback.on("pageerror", (e) => errors.push(`fallback: ${e}`));
    await fallback.goto(`${server.page}?${q}&worker=0`);
    await fallback.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 300000 });
    await fallback.evaluate(async () => { const s = document.getElementById("stage-view"); s.value = "result"; s.dispatchEvent(new Event("change")); await window.finepose.drawing; });
    const fb = await fallback.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, result: window.finepose.result, mode: window.finepose.steps?.mode, legend: document.querySelectorAll("#model-swatches span").length, drawn: window.finepose.viewTimes.result !== undefined }));
    await fallback.close();
    await check(fb.state === "done" && fb.mode === "main" && JSON.stringify(fb.result?.detections) === JSON.stringify(d) && fb.legend === 2 && fb.drawn,
      "without Workers the models run on the main thread, with the same merged detections and legend", JSON.stringify({ state: fb.state, error: fb.error, mode: fb.mode, legend: fb.legend }));

    // The model list: a model removed, the last one cannot be.
    await page.click(`#model-list li[data-model="${MODELS[0]}"] .remove`);
    const after = await page.evaluate(() => ({
      list: [...document.querySelectorAll("#model-list li")].map((li) => li.dataset.model),
      lastRemovable: !document.querySelector("#model-list li .remove").disabled,
      info: document.getElementById("model-info").textContent,
    }));
    await check(JSON.stringify(after.list) === JSON.stringify([MODELS[1]]) && !after.lastRemovable && after.info.includes(MODELS[1]),
      "a model is removed from the list; the last one stays", JSON.stringify(after));
    await check(errors.length === 0, "no console errors", errors.join(" | "));
    await check(requests.outside(server.scope).length === 0, `no request leaves ${server.scope}`, JSON.stringify(requests.outside(server.scope)));
  } finally {
    await close();
    server.stop();
    rmSync(work, { recursive: true, force: true });
  }
});
