// The page under random drops (issue 30 item 2): from a fixed seed, 100 files dropped on the page
// one after another — the bundled models (www/assets/models/*.glb), the bundled photo as PNG and as
// a smaller JPEG made from it, and the hostile models and photos of tests/hostile-corpus.mjs —
// through the file inputs and by a drop on the picture, some while a run is going, with Run,
// Cancel, Stop (sometimes right after Run, while the worker starts), waiting for a run to progress,
// the Label tab and back, removing a model (×) and Export JSON (when enabled) at random between
// them. After every action:
//   - the page answers: a click on something harmless (the page's title) is handled and the next
//     animation frame painted within 100 ms (as hostile.test.mjs measures it; a second click when
//     the first was slower, so that a stall of the shared machine has to strike twice);
//   - no uncaught exception (pageerror) and no console error;
//   - the models and photo last loaded successfully (tracked here: a good file replaces its input,
//     a hostile one leaves both as they were) are the page's: the model list, its active model and
//     the model panel, the photo panel (file, size) and the picture's canvas size;
//   - a hostile file's message is shown and names it; the page's state (idle, running, done,
//     error) and its buttons are those the actions lead to; a Stop is answered within 3 s (done,
//     or "nothing is verified yet");
//   - an exported JSON is the page's result.
// At the end a Run on the last good models and photo ends `done`, with the same detections (timings
// left out) as a fresh page opened on those models and photo. The focal length is given (the
// bundled scene's, scaled for the JPEG: runs are faster and do not estimate it); most runs are
// ended quickly, by the next action.
//
// FINEPOSE_DROPS_SEED=N draws another sequence; FINEPOSE_DROPS_VERBOSE=1 prints every action.
import { readFileSync, readdirSync, writeFileSync } from "node:fs";
import { join, relative } from "node:path";
import test from "node:test";
import { ROOT, serve, browser, checker, pageErrors } from "./harness.mjs";
import { CORPUS } from "../hostile-corpus.mjs";

const SEED = Number(process.env.FINEPOSE_DROPS_SEED ?? 30);
const VERBOSE = process.env.FINEPOSE_DROPS_VERBOSE === "1";
const FILES = 100; // files dropped in all
const MAX_MODELS = 3; // the test removes models (×) to keep the list, and the final runs, this short
const ANSWER_MS = 100;
const SETTLE_MS = 10000; // how long an action may take to show its effect
const STOP_MS = 3000; // how long Stop may take to answer
// The bundled scene's focal length (www/assets/default.json: 1130.70 px), in whole pixels as the
// slider holds it; the JPEG is the photo at 3/4 of its size, its focal length 3/4 of it.
const FOCAL_EXACT = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8")).view.focal;
const FOCAL = Math.round(FOCAL_EXACT);
const JPEG_SCALE = 0.75;

/** mulberry32: a small seeded PRNG, uniform in [0, 1). */
function prng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = Math.imul(a ^ (a >>> 15), 1 | a);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
const random = prng(SEED);
const pick = (list) => list[Math.floor(random() * list.length)];
/** One of the keys of `weights` ({key: weight}), drawn in proportion to its weight. */
function weighted(weights) {
  const entries = Object.entries(weights).filter(([, w]) => w > 0);
  let r = random() * entries.reduce((s, [, w]) => s + w, 0);
  for (const [k, w] of entries) if ((r -= w) < 0) return k;
  return entries[entries.length - 1][0];
}

const MODELS = readdirSync(join(ROOT, "www/assets/models")).filter((f) => f.endsWith(".glb")).sort()
  .map((name) => ({ name, bytes: readFileSync(join(ROOT, "www/assets/models", name)) }));
const PNG = readFileSync(join(ROOT, "www/assets/default.png"));
const mimeOf = (name) => (/\.(glb)$/i.test(name) ? "model/gltf-binary" : /\.gltf$/i.test(name) ? "model/gltf+json"
  : /\.png$/i.test(name) ? "image/png" : /\.webp$/i.test(name) ? "image/webp" : "image/jpeg");

test("the page under random drops", async (t) => {
  const check = checker(t);
  const server = await serve();
  const { context, close } = await browser();
  const started = Date.now();
  const figures = {
    actions: {}, good: 0, hostile: 0, viaInput: 0, viaDrop: 0, multi: 0, duringRun: 0, runs: 0,
    runEnds: {}, answers: [], exports: 0, byKind: {},
  };
  const problems = { answer: [], errors: [], inputs: [], hostile: [], state: [], settle: [], exported: [] };
  try {
    const page = await context.newPage();
    const errors = pageErrors(page, "uncaught: ");
    await page.goto(`${server.page}index.html?focal=${FOCAL}`);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state), null, { timeout: 60000 });
    await check(await page.evaluate(() => document.body.dataset.state) === "idle", "the page opens with the bundled pair");

    // The JPEG: the bundled photo at 3/4 size, encoded by the browser.
    const JPEG = Buffer.from(await page.evaluate(async (scale) => {
      const bitmap = await createImageBitmap(await (await fetch("assets/default.png")).blob());
      const c = document.createElement("canvas");
      c.width = Math.round(bitmap.width * scale); c.height = Math.round(bitmap.height * scale);
      c.getContext("2d").drawImage(bitmap, 0, 0, c.width, c.height);
      const blob = await new Promise((resolve) => c.toBlob(resolve, "image/jpeg", 0.9));
      return Array.from(new Uint8Array(await blob.arrayBuffer()));
    }, JPEG_SCALE));
    const PHOTOS = [
      { ext: "png", bytes: PNG, width: 640, height: 480, focal: FOCAL },
      { ext: "jpg", bytes: JPEG, width: 640 * JPEG_SCALE, height: 480 * JPEG_SCALE, focal: Math.round(FOCAL_EXACT * JPEG_SCALE) },
    ];

    // The answer: a real click (through the input pipeline) on the page's title, timed from the
    // event's creation to the first animation frame after its handler.
    await page.evaluate(() => {
      window.__answers = [];
      document.querySelector("header h1").addEventListener("click", (e) => {
        const created = e.timeStamp;
        requestAnimationFrame(() => window.__answers.push(performance.now() - created));
      });
      // Every write of the state or the error (an action's end: ready(), fail(), finish()).
      window.__writes = 0;
      new MutationObserver((records) => { window.__writes += records.length; })
        .observe(document.body, { attributes: true, attributeFilter: ["data-state", "data-error"] });
    });
    async function answer() {
      const n = await page.evaluate(() => window.__answers.length);
      await page.click("header h1", { timeout: 5000 });
      await page.waitForFunction((k) => window.__answers.length > k, n, { timeout: 5000 });
      return page.evaluate((k) => window.__answers[k], n);
    }

    /** What the page shows. */
    const look = () => page.evaluate(() => {
      const info = (id) => {
        const out = {};
        for (const dt of document.getElementById(id).querySelectorAll("dt")) out[dt.textContent] ??= dt.nextElementSibling?.textContent;
        return out;
      };
      const photo = info("photo-info");
      const view = document.getElementById("view");
      const enabled = (id) => !document.getElementById(id).disabled;
      return {
        models: [...document.querySelectorAll("#model-list li")].map((li) => li.dataset.model),
        active: [...document.querySelectorAll('#model-list button.name[aria-pressed="true"]')].map((b) => b.textContent),
        modelFile: info("model-info").file, photoFile: photo.file, photoSize: photo.size, canvas: `${view.width} × ${view.height}`,
        state: document.body.dataset.state, mode: document.body.dataset.mode, error: document.body.dataset.error ?? "",
        errorShown: !document.getElementById("error").hidden, status: document.getElementById("status").textContent,
        run: enabled("run"), cancel: enabled("cancel"), stop: enabled("stop"), exportJson: enabled("export-json"),
        result: window.finepose.result ? JSON.stringify(window.finepose.result) : null,
      };
    });

    // What the test loaded last, and what the page should be doing.
    const want = {
      models: ["lack.glb"], active: "lack.glb", photo: { name: "default.png", ...PHOTOS[0] },
      mode: "pose", running: false, result: false, state: "idle", hostile: [],
    };

    /** Drops `files` ([{name, bytes}]) through a file input or on the picture. */
    async function deliver(files, via) {
      if (via === "input") {
        const input = /\.(glb|gltf)$/i.test(files[0].name) ? "#model-file" : "#image-file";
        await page.setInputFiles(input, files.map(({ name, bytes }) => ({ name, mimeType: mimeOf(name), buffer: bytes })));
      } else {
        await page.evaluate((files) => {
          const dt = new DataTransfer();
          for (const [name, b64, type] of files) dt.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], name, { type }));
          const target = document.getElementById("drop-target");
          target.dispatchEvent(new DragEvent("dragenter", { dataTransfer: dt, bubbles: true, cancelable: true }));
          target.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
        }, files.map(({ name, bytes }) => [name, bytes.toString("base64"), mimeOf(name)]));
      }
    }

    /** The effect of a good or hostile file on `want`, in the page's order (loadFiles). */
    function expectDrop(files) {
      let good = false;
      want.hostile = [];
      for (const f of files) {
        if (f.hostile) { want.hostile.push(f.name); continue; }
        good = true;
        if (f.photo) want.photo = { name: f.name, ...f.photo };
        else {
          if (!want.models.includes(f.name)) want.models.push(f.name);
          want.active = f.name;
        }
      }
      if (good) Object.assign(want, { running: false, result: false, state: "idle" });
      if (want.hostile.length && !want.running) want.state = "error";
    }

    /** Chooses the next files to drop (one, sometimes two), within the files left. */
    function chooseFiles(left, index) {
      const n = left > 1 && random() < 0.15 ? 2 : 1;
      const files = [];
      const models = [...want.models];
      for (let i = 0; i < n; i++) {
        const kind = weighted({ goodModel: 0.25, goodPhoto: 0.15, hostile: 0.6 });
        if (kind === "hostile") {
          const c = pick(CORPUS);
          files.push({ name: `h${index}${i ? "b" : ""}-${c.name}`, bytes: c.bytes, hostile: true, kind: c.kind });
        } else if (kind === "goodModel") {
          // A new model while the list is full replaces one of the list's (same name, same place).
          let m = pick(MODELS);
          if (!models.includes(m.name) && models.length >= MAX_MODELS) { const name = pick(models); m = MODELS.find((x) => x.name === name); }
          if (!models.includes(m.name)) models.push(m.name);
          files.push({ name: m.name, bytes: m.bytes, kind: "model" });
        } else {
          const p = pick(PHOTOS);
          files.push({ name: `photo-${index}${i ? "b" : ""}.${p.ext}`, bytes: p.bytes, photo: { ext: p.ext, width: p.width, height: p.height, focal: p.focal }, kind: "photo" });
        }
      }
      return files;
    }

    const count = (kind) => { figures.actions[kind] = (figures.actions[kind] ?? 0) + 1; };
    const runEnded = (how) => { figures.runEnds[how] = (figures.runEnds[how] ?? 0) + 1; };
    let n = 0; // the action's number
    const settle = (what, fn, arg) => page.waitForFunction(fn, arg, { timeout: SETTLE_MS })
      .then(() => true, () => { problems.settle.push(`${n} ${what}: nothing within ${SETTLE_MS / 1000} s`); return false; });

    /** Sets the focal length known (the photo's) and presses Run. */
    async function run() {
      if (!await page.isChecked("#use-focal")) await page.click("#use-focal");
      await page.locator("#s-focal").fill(String(want.photo.focal));
      await page.click("#run", { timeout: 5000 });
      figures.runs++;
      Object.assign(want, { running: true, result: false, state: "running" });
      await settle("run", () => document.body.dataset.state !== "idle" && document.body.dataset.state !== "error");
    }

    /** Presses Stop; the worker answers: done (keeping what it verified) or "nothing verified yet" (the run goes on). */
    async function stop() {
      await page.click("#stop", { timeout: 5000 });
      // Within STOP_MS (a slice of the worker is 50 ms): a Stop that is not answered lets the run go on
      // silently.
      await page.waitForFunction(() => document.body.dataset.state !== "running" || /nothing is verified yet/.test(document.getElementById("status").textContent), null, { timeout: STOP_MS })
        .catch(() => problems.settle.push(`${n} stop: no answer within ${STOP_MS / 1000} s (neither done nor "nothing is verified yet")`));
      const { state, stopped } = await page.evaluate(() => ({ state: document.body.dataset.state, stopped: window.finepose.result?.stopped }));
      if (state !== "done") return "stop (nothing verified: goes on)";
      Object.assign(want, { running: false, result: true, state: "done" });
      // Not marked stopped: the run had ended by itself just before.
      runEnded(stopped ? "Stop" : "done by itself");
      return stopped ? "stop (done, stopped)" : "stop (the run was done)";
    }

    /** The checks after action `n` (`what` describes it): {found (the problems, as text), ms (the answer)}. */
    async function verify(n, what) {
      const found = [];
      let ms = await answer().catch(() => Infinity);
      const first = ms;
      if (ms >= ANSWER_MS) ms = Math.min(ms, await answer().catch(() => Infinity));
      figures.answers.push({ first, ms, what });
      if (ms >= ANSWER_MS) { problems.answer.push(`${n} ${what}: ${first.toFixed(0)} / ${ms.toFixed(0)} ms`); found.push(`answer ${ms} ms`); }
      if (errors.length) { problems.errors.push(`${n} ${what}: ${errors.join(" | ")}`); found.push(`errors: ${errors.join(" | ")}`); errors.length = 0; }
      const now = await look();
      // A run ends on its own (done) between actions: allowed while one was going.
      if (want.running && now.state === "done") { Object.assign(want, { running: false, result: true, state: "done" }); runEnded("done by itself"); }
      const w = want.photo;
      const inputs = {
        models: JSON.stringify(now.models) === JSON.stringify(want.models),
        active: now.active.length === 1 && now.active[0] === want.active && now.modelFile === want.active,
        photo: now.photoFile === w.name && now.photoSize === `${w.width} × ${w.height}` && now.canvas === `${w.width} × ${w.height}`,
      };
      if (!inputs.models || !inputs.active || !inputs.photo) {
        const detail = `${n} ${what}: want ${JSON.stringify({ models: want.models, active: want.active, photo: w.name, size: `${w.width} × ${w.height}` })}, page ${JSON.stringify({ models: now.models, active: now.active, modelFile: now.modelFile, photo: now.photoFile, size: now.photoSize, canvas: now.canvas })}`;
        problems.inputs.push(detail); found.push("inputs");
      }
      for (const name of want.hostile) {
        if (!now.errorShown || !now.error.includes(name)) { problems.hostile.push(`${n} ${what}: no message names ${name} (${JSON.stringify(now.error.slice(0, 160))})`); found.push(`message ${name}`); }
      }
      const buttons = now.mode !== "pose" || (now.run === !want.running && now.cancel === want.running && now.stop === want.running
        && now.exportJson === want.result && (now.result !== null) === want.result);
      if (now.state !== want.state || now.mode !== want.mode || !buttons) {
        problems.state.push(`${n} ${what}: want ${JSON.stringify({ state: want.state, mode: want.mode, running: want.running, result: want.result })}, page ${JSON.stringify({ state: now.state, mode: now.mode, run: now.run, cancel: now.cancel, stop: now.stop, exportJson: now.exportJson, result: now.result !== null, status: now.status.slice(0, 120), error: now.error.slice(0, 120) })}`);
        found.push("state");
        // Follow the page from here, so that one surprise is reported once.
        Object.assign(want, { state: now.state, running: now.state === "running", result: now.result !== null, mode: now.mode });
      }
      return { found, ms };
    }

    let dropped = 0;
    while (dropped < FILES) {
      n++;
      const pose = want.mode === "pose";
      const refining = want.running && await page.evaluate(() => document.getElementById("p-refinement").value > 0);
      let kind = weighted({
        drop: want.running ? 3.5 : 6,
        run: pose && !want.running ? 2.5 : 0,
        cancel: pose && want.running ? 1 : 0,
        // Stop more likely once the run is in its refinement (it then keeps what it verified).
        stop: pose && want.running ? (refining ? 4 : 1) : 0,
        wait: pose && want.running && !refining ? 1.5 : 0,
        label: pose ? 0.6 : 0,
        back: pose ? 0 : 3,
        export: pose && want.result ? 4 : 0,
        remove: want.models.length > 1 ? (want.models.length >= MAX_MODELS ? 1.2 : 0.4) : 0,
      });
      let what = kind;
      const w0 = await page.evaluate(() => window.__writes);
      if (kind === "drop") {
        const files = chooseFiles(FILES - dropped, n);
        const via = files.length === 1 && random() < 0.5 ? "input" : "drop";
        // A file input takes one kind (the model input several files, the photo input one).
        const viaUsed = via === "input" && files.length === 1 ? "input" : "drop";
        const during = want.running;
        expectDrop(files);
        what = `drop[${viaUsed}${during ? ", running" : ""}] ${files.map((f) => `${f.hostile ? "hostile" : "good"}:${f.name}`).join(" + ")}`;
        await deliver(files, viaUsed);
        dropped += files.length;
        for (const f of files) {
          if (f.hostile) figures.hostile++; else figures.good++;
          const k = `${f.hostile ? "hostile" : "good"} ${f.kind}s`;
          figures.byKind[k] = (figures.byKind[k] ?? 0) + 1;
        }
        if (viaUsed === "input") figures.viaInput += files.length; else figures.viaDrop += files.length;
        if (files.length > 1) figures.multi++;
        if (during) { figures.duringRun++; if (files.some((f) => !f.hostile)) runEnded("a good file dropped"); }
        await settle(what, ({ w0, hostile, models, photo }) => {
          const list = [...document.querySelectorAll("#model-list li")].map((li) => li.dataset.model);
          const shownPhoto = [...document.querySelectorAll("#photo-info dd")][0]?.textContent;
          return window.__writes > w0 && hostile.every((h) => (document.body.dataset.error ?? "").includes(h))
            && JSON.stringify(list) === JSON.stringify(models) && shownPhoto === photo;
        }, { w0, hostile: want.hostile, models: want.models, photo: want.photo.name });
      } else {
        want.hostile = [];
        if (kind === "run") {
          await run();
          // An impatient user: Stop at once, while the worker is still starting up.
          if (random() < 0.2) { what = `run, ${await stop()} at once`; kind = "run+stop"; }
        }
        else if (kind === "cancel") {
          await page.click("#cancel", { timeout: 5000 });
          runEnded("Cancel");
          Object.assign(want, { running: false, state: "idle" });
        } else if (kind === "stop") what = await stop();
        else if (kind === "wait") {
          // Lets the run go on: a third into its refinement (where Stop keeps what it verified), or with
          // one model (a shorter run) sometimes to its end.
          const until = want.models.length === 1 && random() < 0.5 ? "done" : "refinement";
          what = `wait (${until})`;
          const ok = await page.waitForFunction((until) => document.body.dataset.state !== "running"
            || until === "refinement" && document.getElementById("p-refinement").value >= 0.3, until, { timeout: 120000 }).then(() => true, () => false);
          if (!ok) problems.settle.push(`${n} ${what}: the run did not get there in 120 s`);
        } else if (kind === "label") {
          await page.click("#tab-label", { timeout: 5000 });
          if (want.running) { runEnded("the Label tab"); Object.assign(want, { running: false, state: "idle" }); }
          want.mode = "label";
        } else if (kind === "back") {
          await page.click("#tab-pose", { timeout: 5000 });
          want.mode = "pose";
        } else if (kind === "export") {
          const download = page.waitForEvent("download", { timeout: SETTLE_MS });
          await page.click("#export-json", { timeout: 5000 });
          const text = await download.then((d) => d.path()).then((p) => readFileSync(p, "utf8")).catch((e) => `no download: ${e.message}`);
          const result = await page.evaluate(() => JSON.stringify(window.finepose.result));
          let same = false;
          try { same = JSON.stringify(JSON.parse(text)) === result; } catch { /* not JSON */ }
          if (!same) problems.exported.push(`${n}: ${text.slice(0, 120)}`);
          figures.exports++;
        } else if (kind === "remove") {
          const name = pick(want.models);
          what = `remove ${name}`;
          await page.click(`#model-list li[data-model="${name}"] button.remove`, { timeout: 5000 });
          const k = want.models.indexOf(name);
          want.models.splice(k, 1);
          if (want.active === name) want.active = want.models[Math.min(k, want.models.length - 1)];
          if (want.running) runEnded("a model removed");
          Object.assign(want, { running: false, result: false, state: "idle" });
        }
      }
      count(kind === "drop" ? "drop" : kind);
      const { found, ms } = await verify(n, what);
      if (VERBOSE || found.length) console.log(`  ${found.length ? "PROBLEM" : "info"} ${n} ${what}: ${ms.toFixed(1)} ms${found.length ? ` — ${found.join("; ")}` : ""}`);
      // A pause (up to 0.3 s) before the next action: a run started goes on a little.
      if (random() < 0.5) await page.waitForTimeout(Math.floor(random() * 300));
    }
    figures.randomSeconds = (Date.now() - started) / 1000;

    const longest = figures.answers.reduce((a, b) => (b.ms > a.ms ? b : a));
    const longestFirst = figures.answers.reduce((a, b) => (b.first > a.first ? b : a));
    const retried = figures.answers.filter((a) => a.first >= ANSWER_MS).length;
    await check(problems.answer.length === 0, `every action answered within ${ANSWER_MS} ms (${figures.answers.length} actions; a second click after ${retried} slower ones)`, problems.answer.join(" | "));
    await check(problems.errors.length === 0, "no uncaught exception and no console error", problems.errors.join(" | "));
    await check(problems.settle.length === 0, "every action showed its effect", problems.settle.join(" | "));
    await check(problems.inputs.length === 0, "after every action the last good models and photo are loaded and shown", problems.inputs.join(" | "));
    await check(problems.hostile.length === 0, `every hostile file (${figures.hostile}) was reported by a visible message naming it`, problems.hostile.join(" | "));
    await check(problems.state.length === 0, "after every action the page's state and buttons are the ones it led to", problems.state.join(" | "));
    await check(problems.exported.length === 0, `every Export JSON (${figures.exports}) wrote the page's result`, problems.exported.join(" | "));

    // ---- The final run, and the same models and photo on a fresh page ----
    if (want.mode === "label") await page.click("#tab-pose");
    if (want.running) await page.click("#cancel");
    const finalStart = Date.now();
    await run();
    const end = await page.waitForFunction(() => document.body.dataset.state !== "running", null, { timeout: 240000 })
      .then(() => page.evaluate(() => ({ state: document.body.dataset.state, result: window.finepose.result, status: document.getElementById("status").textContent })))
      .catch(() => page.evaluate(() => ({ state: document.body.dataset.state, status: document.getElementById("status").textContent })));
    figures.finalSeconds = (Date.now() - finalStart) / 1000;
    await check(end.state === "done" && end.result && !end.result.stopped, `a final Run on ${want.models.join(", ")} over ${want.photo.name} ends done`, JSON.stringify(end).slice(0, 300));
    const last = await look();
    await check(JSON.stringify(last.models) === JSON.stringify(want.models) && last.photoFile === want.photo.name, "... on the last good models and photo");
    await check(errors.length === 0, "no uncaught exception and no console error in the final run", errors.join(" | "));

    // The fresh page: the same models (the bundled files, by the same names, in the same order) and the
    // photo's bytes under its name, from its address.
    const photoUrl = want.photo.name === "default.png" ? "assets/default.png" : (() => {
      const file = join(server.scratch, want.photo.name);
      writeFileSync(file, want.photo.ext === "png" ? PNG : JPEG);
      return relative(server.pageDir, file);
    })();
    const query = [...want.models.map((m) => `model=assets/models/${m}`), `image=${photoUrl}`, `focal=${want.photo.focal}`, "run=1"].join("&");
    const fresh = await context.newPage();
    const freshErrors = [];
    fresh.on("console", (m) => { if (m.type() === "error") freshErrors.push(m.text()); });
    fresh.on("pageerror", (e) => freshErrors.push(`uncaught: ${e}`));
    const freshStart = Date.now();
    await fresh.goto(`${server.page}index.html?${query}`);
    const ref = await fresh.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 240000 })
      .then(() => fresh.evaluate(() => ({ state: document.body.dataset.state, result: window.finepose.result, error: document.body.dataset.error })))
      .catch(() => ({ state: "timeout" }));
    figures.freshSeconds = (Date.now() - freshStart) / 1000;
    const strip = (r) => r && JSON.stringify({ ...r, timings_ms: undefined });
    await check(ref.state === "done" && strip(ref.result) === strip(end.result),
      `the same detections as a fresh page on them (${end.result?.detections.length ?? 0} detections, timings left out)`,
      `${ref.state} ${ref.error ?? ""}\n  fresh: ${strip(ref.result)?.slice(0, 400)}\n  drops: ${strip(end.result)?.slice(0, 400)}`);
    await check(freshErrors.length === 0, "the fresh page had no uncaught exception or console error", freshErrors.join(" | "));

    const kinds = Object.entries(figures.actions).map(([k, v]) => `${k} ${v}`).join(", ");
    const ends = Object.entries(figures.runEnds).map(([k, v]) => `${k} ${v}`).join(", ");
    console.log(`  figures: seed ${SEED}; ${figures.answers.length} actions (${kinds}); ${FILES} files dropped: ${figures.good} good, ${figures.hostile} hostile (${Object.entries(figures.byKind).sort().map(([k, v]) => `${v} ${k}`).join(", ")}); `
      + `${figures.viaInput} through the file inputs, ${figures.viaDrop} by a drop on the picture (${figures.multi} drops of two files); ${figures.duringRun} drops during a run`);
    console.log(`  figures: ${figures.runs - 1} runs started (and the final one); ended by ${ends || "nothing"}; ${figures.exports} exports`);
    console.log(`  figures: the longest answer ${longest.ms.toFixed(1)} ms (after ${longest.what}); the longest first click ${longestFirst.first.toFixed(1)} ms (after ${longestFirst.what}); ${retried} first clicks over ${ANSWER_MS} ms`);
    console.log(`  figures: the random part ${figures.randomSeconds.toFixed(1)} s, the final run ${figures.finalSeconds.toFixed(1)} s (${want.models.length} models), the fresh page ${figures.freshSeconds.toFixed(1)} s, ${((Date.now() - started) / 1000).toFixed(1)} s in all`);
  } finally {
    await close();
    server.stop();
  }
});
