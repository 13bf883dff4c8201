// The page survives hostile files (issue 11): broken models and photos are dropped on it one after
// another, through the file inputs and through a drop on the picture. Each must show a message (a
// sentence naming the file and its problem), leave the page responsive (a click answered, and the
// next frame painted, within 100 ms) and keep both inputs the user had (the model and photo shown,
// the outline still drawn). Afterwards the bundled pair still runs: Run progresses, Cancel stops it,
// and a second Run finishes; after a (simulated) panic inside wasm, in the session's worker and on
// the main thread (the fallback without Workers), a new run starts. No uncaught
// exception and no console error throughout.
import { readFileSync } from "node:fs";
import { join } from "node:path";
import test from "node:test";
import { ROOT, serve, browser, checker, pageErrors } from "./harness.mjs";
// The hostile files: the page's ten of the shared corpus, [file name, kind, bytes, what the message
// must mention] each (tests/hostile-corpus.mjs; tests/browser/faces.test.mjs gives all of it to every face).
import { PAGE_HOSTILE as HOSTILE } from "../hostile-corpus.mjs";

const lack = readFileSync(join(ROOT, "www/assets/models/lack.glb"));
const text = Buffer.from("These are my shopping notes, not a model and not a photograph.\n");

// ---- The page ---------------------------------------------------------------------------------------

test("the page survives hostile files", async (t) => {
  const check = checker(t);
  const server = await serve();
  const { context, close } = await browser();
  const started = Date.now();
  try {
    const page = await context.newPage();
    const errors = pageErrors(page, "uncaught: ");
    await page.goto(server.page);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state), null, { timeout: 30000 });
    await check(await page.evaluate(() => document.body.dataset.state) === "idle", "the page opens with the bundled pair");

    // What the user has loaded: the model and photo panels, and the outline drawn over the photo.
    const inputs = () => page.evaluate(() => ({
      model: document.getElementById("model-info").textContent,
      photo: document.getElementById("photo-info").textContent,
      segments: window.finepose.outline?.segments.length ?? 0,
    }));
    const before = await inputs();
    await check(/lack\.glb/.test(before.model) && /default\.png/.test(before.photo) && before.segments > 40,
      "the bundled model and photo are shown with their outline", JSON.stringify(before).slice(0, 200));

    // Responsiveness: a real click (through the input pipeline) on the focal checkbox, timed from the
    // event's creation to the first animation frame after its handler. Clicked twice: no side effect.
    await page.evaluate(() => {
      const box = document.getElementById("use-focal");
      window.__clickLatency = [];
      box.addEventListener("click", (e) => {
        const created = e.timeStamp;
        requestAnimationFrame(() => window.__clickLatency.push(performance.now() - created));
      });
    });
    async function clickLatency() {
      const n = await page.evaluate(() => window.__clickLatency.length);
      await page.click("#use-focal", { timeout: 2000 });
      await page.click("#use-focal", { timeout: 2000 });
      await page.waitForFunction((k) => window.__clickLatency.length >= k + 2, n, { timeout: 2000 });
      return Math.max(...await page.evaluate((k) => window.__clickLatency.slice(k), n));
    }

    /** Drops files ([name, bytes, mimeType] each) on the picture, as a drag from the desktop does. */
    async function drop(...files) {
      await page.evaluate((files) => {
        const dt = new DataTransfer();
        for (const [name, data, type] of files) dt.items.add(new File([new Uint8Array(data)], name, { type }));
        const target = document.getElementById("drop-target");
        target.dispatchEvent(new DragEvent("dragenter", { dataTransfer: dt, bubbles: true, cancelable: true }));
        target.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
      }, files.map(([name, bytes, type]) => [name, Array.from(bytes), type]));
    }
    const shownError = (name) => page.waitForFunction((n) => document.body.dataset.error?.includes(n), name, { timeout: 5000 })
      .then(() => page.evaluate(() => {
        const el = document.getElementById("error");
        return el.hidden || el.getClientRects().length === 0 ? "" : el.textContent;
      }))
      .catch(() => "");

    let i = 0, worstLatency = 0;
    for (const [file, kind, bytes, mentions] of HOSTILE) {
      for (const via of ["input", "drop"]) {
        const name = `${via}-${file}`;
        const mimeType = kind === "model" ? "model/gltf-binary" : file.endsWith(".png") ? "image/png" : "image/jpeg";
        if (via === "input") await page.setInputFiles(kind === "model" ? "#model-file" : "#image-file", { name, mimeType, buffer: bytes });
        else await drop([name, bytes, mimeType]);
        const message = await shownError(name);
        if (via === "input") console.log(`  info ${file}: ${message}`);
        const sentence = /^[A-Z].{30,}/.test(message) && message.includes(name) && mentions.test(message.replace(name, ""));
        await check(sentence, `${name}: a visible message names the file and its problem`, JSON.stringify(message));
        const latency = await clickLatency().catch((e) => Infinity);
        await check(latency < 100, `${name}: a click is answered within 100 ms`, `${latency} ms`);
        worstLatency = Math.max(worstLatency, latency);
        // Redraw (a slider nudged and put back) and check both inputs are still the ones loaded.
        await page.locator("#s-azimuth").fill(String(10 + (i++ % 2)));
        const now = await inputs();
        await check(now.model === before.model && now.photo === before.photo && now.segments > 40,
          `${name}: the loaded model and photo are kept and the outline drawn`, JSON.stringify(now).slice(0, 200));
      }
    }

    console.log(`  info slowest click after a hostile file: ${worstLatency.toFixed(1)} ms`);

    // A file list with nothing in it (a cancelled file dialog) changes nothing.
    await page.setInputFiles("#model-file", []);
    await check(await page.evaluate(() => document.body.dataset.state) === "error", "an empty file selection leaves the page as it was");

    // A good photo and a bad model dropped together: the photo is loaded, the model kept, the bad
    // one reported.
    const png = readFileSync(join(ROOT, "www/assets/default.png"));
    await drop(["again.png", png, "image/png"], ["also-truncated.glb", lack.subarray(0, 60), "model/gltf-binary"]);
    const both = await shownError("also-truncated.glb");
    await page.waitForFunction(() => document.getElementById("photo-info").textContent.includes("again.png"), null, { timeout: 5000 }).catch(() => {});
    const mixed = await inputs();
    await check(both.length > 30 && mixed.photo.includes("again.png") && mixed.model === before.model && mixed.segments > 40,
      "a good photo and a bad model dropped together: the photo is loaded, the model kept, the error shown", JSON.stringify({ both, ...mixed }).slice(0, 300));

    // A valid run afterwards, on the bundled pair: Run progresses, Cancel stops it, Run again finishes.
    const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
    await page.locator("#s-azimuth").fill(String(pair.view.azimuth));
    await page.click("#run");
    await page.waitForFunction(() => document.body.dataset.state === "running", null, { timeout: 5000 });
    await check(await page.evaluate(() => document.getElementById("error").hidden), "Run clears the last error");
    const progressed = await page.waitForFunction(() => document.getElementById("p-image").value === 1, null, { timeout: 30000 }).then(() => true, () => false);
    await check(progressed, "the run progresses past the image stage");
    const during = await clickLatency().catch(() => Infinity);
    await check(during < 100, "a click is answered within 100 ms during the run", `${during} ms`);
    await page.click("#cancel");
    const cancelled = await page.waitForFunction(() => document.body.dataset.state === "idle", null, { timeout: 5000 }).then(() => true, () => false);
    await check(cancelled, "Cancel stops the run");
    await page.click("#run");
    // A hostile file during the run: reported, and the run (on the inputs it was given) goes on.
    await page.waitForFunction(() => document.body.dataset.state === "running", null, { timeout: 5000 });
    await drop(["during-run.glb", text, "model/gltf-binary"]);
    await check((await shownError("during-run.glb")).length > 30, "a hostile file dropped during a run is reported");
    await check(await page.evaluate(() => document.body.dataset.state) === "running", "... and the run goes on");
    const budget = Math.max(20000, 85000 - (Date.now() - started));
    const end = await page.waitForFunction(() => ["done", "error", "idle"].includes(document.body.dataset.state), null, { timeout: budget })
      .then(() => page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, n: window.finepose.result?.detections.length ?? 0 })))
      .catch(() => page.evaluate(() => ({ state: document.body.dataset.state, status: document.getElementById("status").textContent })));
    await check(end.state === "done" && end.n > 0, "a second run of the bundled pair finishes with detections", JSON.stringify(end));

    // A panic inside wasm, simulated: step throws what a trap throws. In the session's worker (a
    // wrapper worker patches the Detector of the worker's wasm module, then runs the real worker script),
    // and on the main thread without Workers (the fallback), where the handle also refuses to be freed
    // (a panic leaves it borrowed). Each run is reported as failed, and a new one starts.
    // The wasm module by the URL the page itself imports it from (one module instance to patch).
    await page.evaluate((pkgPath) => {
      const Real = window.Worker;
      const pkg = new URL(pkgPath, location.href).href;
      window.Worker = class extends Real {
        constructor(url, options) {
          const src = `const m = await import(${JSON.stringify(pkg)});
          m.Detector.prototype.step = function () { throw new WebAssembly.RuntimeError("unreachable"); };
          await import(${JSON.stringify(String(url))});`;
          super(URL.createObjectURL(new Blob([src], { type: "text/javascript" })), options);
        }
      };
      window.__restoreWorker = () => { window.Worker = Real; };
    }, server.pkg);
    await page.click("#run");
    const panicked = await shownError("Detection failed");
    await check(/unreachable/.test(panicked) && await page.evaluate(() => document.body.dataset.state === "error" && !document.getElementById("run").disabled),
      "a panic inside wasm (in the worker) is reported and Run is enabled again", panicked);
    await page.evaluate(async (pkgPath) => {
      window.__restoreWorker();
      const Real = window.Worker;
      delete window.Worker;
      const m = await import(new URL(pkgPath, location.href).href);
      const { step, free } = m.Detector.prototype;
      m.Detector.prototype.step = function () { throw new WebAssembly.RuntimeError("unreachable"); };
      m.Detector.prototype.free = function () { throw new Error("recursive use of an object detected which would lead to unsafe aliasing in rust"); };
      window.__restoreDetector = () => { Object.assign(m.Detector.prototype, { step, free }); window.Worker = Real; };
    }, server.pkg);
    await page.click("#run");
    const panickedMain = await shownError("Detection failed");
    await check(/unreachable/.test(panickedMain) && await page.evaluate(() => document.body.dataset.state === "error" && !document.getElementById("run").disabled && window.finepose.steps.mode === "main"),
      "a panic inside wasm on the main thread (no Workers) is reported and Run is enabled again", panickedMain);
    await page.evaluate(() => window.__restoreDetector());
    await page.click("#run");
    await page.waitForFunction(() => document.body.dataset.state === "running" && document.getElementById("p-image").value === 1 && window.finepose.steps.mode === "worker", null, { timeout: 30000 })
      .then(() => true, () => false).then((ok) => check(ok, "after them, a new run starts (in a worker) and progresses"));
    await page.click("#cancel");
    await check(errors.length === 0, "no uncaught exception and no console error", errors.join(" | "));
    console.log(`  info ${HOSTILE.length * 2} hostile loads, ${((Date.now() - started) / 1000).toFixed(1)} s`);
  } finally {
    await close();
    server.stop();
  }
});
