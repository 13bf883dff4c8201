// The detection session in the page: ?run=1 runs the whole pipeline in a module worker while the
// main thread only draws (no long task over 50 ms on it during the run), the state goes running →
// done, the result is the CLI's JSON shape and equals the native CLI's, the feature views draw the
// photo's features (the LBP view its uniform codes, computed here independently), the hits view keeps
// each point's best k with the slider and shows the points on the model and each point's template,
// the result views of Fig. 9
// (normals, a novel view turned by a slider) draw the model inside the detection's box, the score
// table breaks the top scores into VERIFY_DIM terms that sum to them, and Cancel stops a run that
// can then be started again. Without Workers the page runs the session on its main thread (the
// fallback) and gets the same detections.
import test from "node:test";
import { ROOT, serve, browser, checker, watchRequests, pageErrors } from "./harness.mjs";
import { mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { execFileSync } from "node:child_process";
import { join } from "node:path";

// The longest main-thread task during a run, ms: the figure of issue 8 ("none over 50 ms"), which is
// also the Long Tasks API's threshold, so no long task may be reported at all.
const LONGEST_TASK_MS = 50;
// The longest task the main-thread fallback may have: a 12 ms slice ends after the session's longest
// indivisible unit (30-45 ms in wasm: src/session/), but on this 2-core machine under load its
// tasks reached 110 ms (scripts/bench/page.mjs with "main"); a unit that did a whole stage at once
// took 90-260 ms, so this catches the worst of those only; the slice count is the sharper check.
const FALLBACK_TASK_MS = 150;

test("the detection session in the page", async (t) => {
  const check = checker(t);
  const server = await serve();
  const { context, close } = await browser();
  const requests = watchRequests(context);
  try {
    const page = await context.newPage();
    const errors = pageErrors(page);
    // Long tasks on the main thread, recorded from the start of the page, and when the state changes.
    const observe = () => {
      window.__longTaskSpans = [];
      new PerformanceObserver((l) => {
        for (const e of l.getEntries()) window.__longTaskSpans.push([e.startTime, e.duration]);
      }).observe({ type: "longtask", buffered: true });
      window.__states = [];
      new MutationObserver(() => window.__states.push([document.body.dataset.state, performance.now()]))
        .observe(document, { subtree: true, attributes: true, attributeFilter: ["data-state"] });
      // The main thread's long tasks that start between the first "running" and the "done" (or "error")
      // after it (the task that starts the run, here the page's start-up that decodes the inputs, is not the run's).
      window.__runLongTasks = () => {
        const a = window.__states.find(([s]) => s === "running")?.[1] ?? Infinity;
        const b = window.__states.find(([s, t]) => t > a && (s === "done" || s === "error"))?.[1] ?? performance.now();
        return window.__longTaskSpans.filter(([t]) => t > a && t < b).map(([, d]) => d);
      };
    };
    await page.addInitScript(observe);
    const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
    const q = new URLSearchParams({ model: pair.model, image: pair.image, focal: String(pair.view.focal), run: "1" });
    await page.goto(`${server.page}?${q}`);
    const started = await page.waitForFunction(() => document.body.dataset.state === "running", null, { timeout: 30000 }).then(() => true, () => false);
    await check(started, "?run=1 starts a detection");
    await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
    await page.waitForTimeout(200); // long-task entries arrive after their task
    const r = await page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, result: window.finepose.result, long: window.__runLongTasks(), focal: document.getElementById("s-focal").value }));
    await check(r.state === "done", "the run finishes", JSON.stringify({ state: r.state, error: r.error }));
    const d = r.result?.detections ?? [];
    await check(d.length > 0 && d.every((x) => x.model === "lack.glb" && x.R.length === 3 && x.t.length === 3 && x.bbox.length === 4),
      "window.finepose.result holds detections in the CLI's format", JSON.stringify(d[0] ?? null).slice(0, 200));
    await check(d.every((x, i) => i === 0 || d[i - 1].score >= x.score), "detections sorted best first");
    // README's URL API names window.fineposeResult: the same object as window.finepose.result.
    const alias = await page.evaluate(() => window.finepose.result !== undefined && window.fineposeResult === window.finepose.result);
    await check(alias, "window.fineposeResult (the README's URL API) is window.finepose.result");
    await check(Object.keys(r.result?.timings_ms ?? {}).includes("correspondences"), "timings per stage");
    // Determinism across builds: the page's detections equal the native CLI's for the same inputs and
    // seed, number for number (the JSON without the timings); the focal length is the URL's, as given
    // (not the slider's whole pixels).
    const workFile = join(mkdtempSync(join(tmpdir(), "finepose-work-")), "work.json");
    const native = JSON.parse(execFileSync(join(ROOT, "target/release/finepose"),
      ["detect", "--model", join(ROOT, "www", pair.model), "--image", join(ROOT, "www", pair.image), "--focal", String(pair.view.focal), "--seed", "1",
        "--work", workFile], { encoding: "utf8" }));
    await check(JSON.stringify(d) === JSON.stringify(native.detections), "Chromium's detections equal the native CLI's, number for number",
      `${JSON.stringify(d[0] ?? null).slice(0, 160)} vs ${JSON.stringify(native.detections[0] ?? null).slice(0, 160)}`);
    // The kernels' work per stage under the bars (renders, pixels rasterised, ...): the native CLI's
    // counts, to the unit (the CLI's model stage, done at page load in the page, aside).
    const nativeWork = Object.fromEntries(Object.entries(JSON.parse(readFileSync(workFile, "utf8")))
      .filter(([stage]) => stage !== "model").map(([stage, { ms, ...counts }]) => [stage, counts]));
    const pageWork = await page.evaluate(() => ({ work: window.finepose.work, scoring: document.getElementById("w-scoring").textContent }));
    const sameWork = Object.entries(nativeWork).every(([stage, counts]) => JSON.stringify(counts) === JSON.stringify(pageWork.work?.[stage]));
    await check(sameWork && /\d+ renders · [\d.]+ M px rasterised/.test(pageWork.scoring),
      "each stage's bar shows its work, the native CLI's counts to the unit", JSON.stringify({ nativeWork, pageWork }).slice(0, 600));
    // Each detection carries a calibrated confidence, and the list says whether it reaches the line.
    await check(d.every((x) => typeof x.confidence === "number" && x.confidence >= 0 && x.confidence <= 1),
      "every detection carries a confidence in [0, 1]", JSON.stringify(d.map((x) => x.confidence)));
    const verdicts = await page.evaluate(() => ({ line: window.finepose.foundConfidence, items: [...document.querySelectorAll("#results li")].map((li) => [li.dataset.verdict, li.textContent]) }));
    await check(verdicts.line === 0.5 && verdicts.items.length === d.length
      && d.every((x, i) => verdicts.items[i][0] === (x.confidence >= verdicts.line ? "found" : "unsure")
        && verdicts.items[i][1].includes(`confidence ${(100 * x.confidence).toFixed(0)} %`)),
      "each detection is shown with its confidence and labelled found (confidence at or above 0.5) or unsure", JSON.stringify(verdicts));
    console.log(`  info top detection: score ${d[0]?.score.toFixed(2)}, confidence ${d[0]?.confidence?.toFixed(3)}, ${verdicts.items[0]?.[0]}`);
    const longest = Math.max(0, ...r.long);
    const steps = await page.evaluate(() => window.finepose.steps);
    console.log(`  info main thread during the run: ${r.long.length} long tasks${r.long.length ? `, longest ${Math.round(longest)} ms` : ""}; `
      + `${steps.draws} draw steps, longest ${steps.drawLongestMs.toFixed(1)} ms, ${steps.drawTotalMs.toFixed(0)} ms in all; `
      + `the worker (started in ${steps.workerStartMs?.toFixed(0)} ms): ${steps.slices} slices of ${steps.sliceBudgetMs} ms, longest ${steps.sliceLongestMs.toFixed(1)} ms (${steps.sliceLongestStage}), `
      + `wasm memory ${(steps.memoryBytes / 2 ** 20).toFixed(1)} MB`);
    await check(steps.mode === "worker" && steps.slices > 10 && steps.memoryBytes > 0, "the session runs in a worker, in slices", JSON.stringify(steps));
    // The main thread only draws: the progress once per animation frame and the views the worker answers.
    await check(r.long.length === 0, `no main-thread task over ${LONGEST_TASK_MS} ms during the run`, `${r.long.map(Math.round)}`);
    await check(steps.draws > 10 && steps.drawLongestMs <= LONGEST_TASK_MS, `every main-thread draw step within ${LONGEST_TASK_MS} ms`, JSON.stringify(steps));

    // ---- The views of the photo's features: HOG glyphs, distance transform, Hough lines, superpixels ----
    const f = await page.evaluate(async ({ imageUrl }) => {
      const canvas = document.getElementById("view");
      const ctx = canvas.getContext("2d", { willReadFrequently: true });
      const { width: w, height: h } = canvas;
      const select = document.getElementById("stage-view");
      const show = (view) => new Promise((resolve) => setTimeout(async () => {
        select.value = view; select.dispatchEvent(new Event("change")); await window.finepose.drawing; resolve(ctx.getImageData(0, 0, w, h).data);
      }, 20));
      const bmp = await createImageBitmap(await (await fetch(imageUrl)).blob(), { colorSpaceConversion: "none", premultiplyAlpha: "none" });
      const c2 = new OffscreenCanvas(w, h).getContext("2d");
      c2.drawImage(bmp, 0, 0);
      const photo = c2.getImageData(0, 0, w, h).data;
      // The edge map the pipeline reads (after surround inhibition): the HOG, distance and Hough views' source.
      const e = await show("inhibited-edges");
      const edge = new Uint8Array(w * h).map((_, i) => e[4 * i] > 128 ? 1 : 0);
      // Chessboard distance to the nearest edge pixel (two passes).
      const dist = new Float32Array(w * h).map((_, i) => edge[i] ? 0 : 1e9);
      for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
        const i = y * w + x;
        for (const [dx, dy] of [[-1, 0], [-1, -1], [0, -1], [1, -1]]) { const X = x + dx, Y = y + dy; if (X >= 0 && X < w && Y >= 0) dist[i] = Math.min(dist[i], dist[Y * w + X] + 1); }
      }
      for (let y = h - 1; y >= 0; y--) for (let x = w - 1; x >= 0; x--) {
        const i = y * w + x;
        for (const [dx, dy] of [[1, 0], [1, 1], [0, 1], [-1, 1]]) { const X = x + dx, Y = y + dy; if (X >= 0 && X < w && Y < h) dist[i] = Math.min(dist[i], dist[Y * w + X] + 1); }
      }
      const lum = (d, i) => d[4 * i] + d[4 * i + 1] + d[4 * i + 2];
      const out = { edges: edge.reduce((a, b) => a + b, 0) };
      // The photo's plain Canny map: more edges (the texture the inhibition removes), nearly all of
      // the inhibited map's among them (within a pixel).
      const pl = await show("edges");
      const plain = new Uint8Array(w * h).map((_, i) => pl[4 * i] > 128 ? 1 : 0);
      let inhibitedNearPlain = 0;
      for (let i = 0; i < w * h; i++) {
        if (!edge[i]) continue;
        const x = i % w, y = (i - x) / w;
        let near = false;
        for (let dy = -1; dy <= 1 && !near; dy++) for (let dx = -1; dx <= 1 && !near; dx++) {
          const X = x + dx, Y = y + dy;
          if (X >= 0 && X < w && Y >= 0 && Y < h && plain[Y * w + X]) near = true;
        }
        if (near) inhibitedNearPlain++;
      }
      Object.assign(out, { plainEdges: plain.reduce((a, b) => a + b, 0), inhibitedNearPlain });
      // HOG glyphs: a glyph pixel's cell histogram only sees gradients within about 13 px of it.
      const g = await show("hog");
      let glyph = 0, glyphNear = 0;
      for (let i = 0; i < w * h; i++) if (lum(g, i) > 0) { glyph++; if (dist[i] <= 16) glyphNear++; }
      Object.assign(out, { glyph, glyphNear });
      // Distance transform: dark on edges, bright far away, brighter with the distance.
      const dt = await show("distance");
      const mean = (pred) => { let s = 0, n = 0; for (let i = 0; i < w * h; i++) if (pred(dist[i])) { s += lum(dt, i); n++; } return n ? s / n : NaN; };
      Object.assign(out, { dtOnEdge: mean((d) => d === 0), dtNear: mean((d) => d >= 3 && d < 8), dtMid: mean((d) => d >= 12 && d < 20), dtFar: mean((d) => d >= 40) });
      // Hough segments (cyan) over the photo: on the edge map.
      const hl = await show("hough");
      let line = 0, lineOnEdge = 0;
      for (let i = 0; i < w * h; i++) {
        const cyan = hl[4 * i] < 90 && hl[4 * i + 1] > 170 && hl[4 * i + 2] > 200;
        const photoCyan = photo[4 * i] < 90 && photo[4 * i + 1] > 170 && photo[4 * i + 2] > 200;
        if (cyan && !photoCyan) { line++; if (dist[i] <= 2) lineOnEdge++; }
      }
      Object.assign(out, { line, lineOnEdge });
      // Superpixel boundaries (pixels changed from the photo) where the photo's colour changes.
      const sp = await show("superpixels");
      const step = (i) => { // colour change to the right and below, in the photo
        let d = 0;
        for (const j of [i + 1, i + w]) if (j < w * h) d = Math.max(d, Math.abs(photo[4 * i] - photo[4 * j]) + Math.abs(photo[4 * i + 1] - photo[4 * j + 1]) + Math.abs(photo[4 * i + 2] - photo[4 * j + 2]));
        return d;
      };
      let bN = 0, bS = 0, iN = 0, iS = 0;
      for (let y = 0; y < h - 1; y++) for (let x = 0; x < w - 1; x++) {
        const i = y * w + x;
        const changed = Math.abs(sp[4 * i] - photo[4 * i]) + Math.abs(sp[4 * i + 1] - photo[4 * i + 1]) + Math.abs(sp[4 * i + 2] - photo[4 * i + 2]) > 30;
        if (changed) { bN++; bS += step(i); } else { iN++; iS += step(i); }
      }
      Object.assign(out, { boundary: bN, boundaryStep: bS / bN, innerStep: iS / iN });
      // LBP codes (uniform, P = 8, R = 1, as skimage.feature.local_binary_pattern) of the photo's grey
      // (0.299 R + 0.587 G + 0.114 B in f32, as the core), computed here: every pixel of one code must
      // be drawn in one colour, different codes in different colours, the non-uniform code in grey.
      const lb = await show("lbp");
      const legend = { shown: !document.getElementById("lbp-legend").hidden, swatches: document.querySelectorAll("#lbp-swatches i").length };
      const f32 = Math.fround;
      const grey = new Float64Array(w * h).map((_, i) => f32(f32(f32(f32(0.299) * photo[4 * i]) + f32(f32(0.587) * photo[4 * i + 1])) + f32(f32(0.114) * photo[4 * i + 2])));
      const px = (r, c) => (r < 0 || c < 0 || r >= h || c >= w ? 0 : grey[r * w + c]);
      const offs = [...Array(8).keys()].map((p) => [-Math.sin(2 * Math.PI * p / 8), Math.cos(2 * Math.PI * p / 8)].map((v) => Math.round(v * 1e5) / 1e5));
      const colourOf = new Map(); // code -> Map(colour -> count)
      for (let row = 0; row < h; row++) for (let col = 0; col < w; col++) {
        const centre = grey[row * w + col];
        const bits = offs.map(([dr, dc]) => {
          const rr = row + dr, cc = col + dc, r0 = Math.floor(rr), c0 = Math.floor(cc), r1 = Math.ceil(rr), c1 = Math.ceil(cc), fr = rr - r0, fc = cc - c0;
          const v = (1 - fr) * ((1 - fc) * px(r0, c0) + fc * px(r0, c1)) + fr * ((1 - fc) * px(r1, c0) + fc * px(r1, c1));
          return v - centre >= 0 ? 1 : 0;
        });
        let changes = 0;
        for (let p = 1; p < 8; p++) changes += bits[p] !== bits[p - 1] ? 1 : 0;
        const code = changes <= 2 ? bits.reduce((a, b) => a + b, 0) : 9;
        const i = row * w + col, colour = `${lb[4 * i]},${lb[4 * i + 1]},${lb[4 * i + 2]}`;
        const m = colourOf.get(code) ?? new Map();
        m.set(colour, (m.get(colour) ?? 0) + 1);
        colourOf.set(code, m);
      }
      let agree = 0;
      const lbpColours = {}, lbpShare = {};
      for (const [code, m] of colourOf) {
        const [colour, n] = [...m].sort((a, b) => b[1] - a[1])[0];
        agree += n;
        lbpColours[code] = colour;
        lbpShare[code] = [...m.values()].reduce((a, b) => a + b, 0) / (w * h);
      }
      Object.assign(out, { lbpAgree: agree / (w * h), lbpColours, lbpShare, legend });
      // Each view's time is the faster of two draws: on a shared 2-core machine one draw now and
      // then takes a hiccup (session 23: HOG 76 ms and the distance 85 ms once, 6–10 ms usually),
      // while a view that is slow every time still fails.
      const first = { ...window.finepose.viewTimes };
      for (const k of ["hog", "distance", "hough", "superpixels", "lbp"]) await show(k);
      out.times = Object.fromEntries(Object.entries(window.finepose.viewTimes).map(([k, v]) => [k, Math.min(v, first[k] ?? v)]));
      out.firstTimes = first;
      // Keyboard: "]" from the edge map steps to the next view, "[" back.
      await show("edges");
      document.activeElement?.blur?.();
      return out;
    }, { imageUrl: pair.image });
    await page.keyboard.press("]");
    const next = await page.evaluate(() => document.getElementById("stage-view").value);
    await page.keyboard.press("[");
    const back = await page.evaluate(() => document.getElementById("stage-view").value);
    const times = ["hog", "distance", "hough", "superpixels", "lbp"].map((k) => `${k} ${f.times[k]?.toFixed(1)} ms`).join(", ");
    const firstTimes = ["hog", "distance", "hough", "superpixels", "lbp"].map((k) => `${k} ${f.firstTimes[k]?.toFixed(1)} ms`).join(", ");
    console.log(`  info feature views (faster of two draws): ${times}; first draws: ${firstTimes}; ${JSON.stringify({ ...f, times: undefined, firstTimes: undefined })}`);
    await check(f.plainEdges > 1.1 * f.edges && f.inhibitedNearPlain >= 0.95 * f.edges, "the plain Canny view shows more edges than the inhibited one, and nearly all of those", JSON.stringify({ plain: f.plainEdges, inhibited: f.edges, near: f.inhibitedNearPlain }));
    await check(f.glyph > 2000 && f.glyphNear >= 0.995 * f.glyph, "the HOG glyphs are drawn, and only near the edge map's edges", JSON.stringify(f));
    await check(f.dtOnEdge < 30 && f.dtFar > 600 && f.dtNear < f.dtMid && f.dtMid < f.dtFar, "the distance view is dark on edges, brighter with the distance, pale far from them", JSON.stringify(f));
    await check(f.line > 500 && f.lineOnEdge >= 0.9 * f.line, "the Hough lines are drawn and lie on the edge map", JSON.stringify(f));
    await check(f.boundary > 2000 && f.boundaryStep > 2 * f.innerStep, "the superpixel boundaries lie where the photo's colour changes", JSON.stringify(f));
    const lbpCodes = Object.keys(f.lbpColours);
    const [gr, gg, gb] = (f.lbpColours[9] ?? "").split(",").map(Number);
    await check(f.lbpAgree >= 0.999 && new Set(Object.values(f.lbpColours)).size === lbpCodes.length
      && lbpCodes.filter((c) => f.lbpShare[c] >= 0.005).length >= 6 && gr === gg && gg === gb,
    "the LBP view draws the photo's uniform LBP codes, one colour per code (grey: non-uniform)", JSON.stringify({ agree: f.lbpAgree, colours: f.lbpColours, share: f.lbpShare }));
    await check(f.legend.shown && f.legend.swatches === 10, "the LBP view shows its legend, a swatch per code", JSON.stringify(f.legend));
    await check(["hog", "distance", "hough", "superpixels", "lbp"].every((k) => f.times[k] < 50), "each feature view draws within 50 ms", times);
    await check(next === "inhibited-edges" && back === "edges", "] and [ step through the stage views", `${next}, ${back}`);

    // ---- The hits view: each point's best k (slider), the points on the model, each point's template ----
    const hv = await page.evaluate(async ({ imageUrl }) => {
      const canvas = document.getElementById("view");
      const ctx = canvas.getContext("2d", { willReadFrequently: true });
      const { width: w, height: h } = canvas;
      const bmp = await createImageBitmap(await (await fetch(imageUrl)).blob(), { colorSpaceConversion: "none", premultiplyAlpha: "none" });
      const c2 = new OffscreenCanvas(w, h).getContext("2d");
      c2.drawImage(bmp, 0, 0);
      const photo = c2.getImageData(0, 0, w, h).data;
      const select = document.getElementById("stage-view"), slider = document.getElementById("hits-k");
      const tick = () => new Promise((r) => setTimeout(r, 20)).then(() => window.finepose.drawing);
      const changed = () => { const d = ctx.getImageData(0, 0, w, h).data; let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i] !== photo[i] || d[i + 1] !== photo[i + 1] || d[i + 2] !== photo[i + 2]) n++; return n; };
      const setK = async (k) => { slider.value = String(k); slider.dispatchEvent(new Event("input")); await tick(); return { ...window.finepose.hits, pixels: changed() }; };
      select.value = "hits"; select.dispatchEvent(new Event("change")); await tick();
      const panelShown = !document.getElementById("hits-panel").hidden;
      const k10 = await setK(10), k1 = await setK(1);
      // The overview: saturated (point-coloured) pixels over the grey model.
      const m = document.getElementById("hits-model").getContext("2d").getImageData(0, 0, 240, 180).data;
      let dots = 0, model = 0;
      for (let i = 0; i < m.length; i += 4) {
        const hi = Math.max(m[i], m[i + 1], m[i + 2]), lo = Math.min(m[i], m[i + 1], m[i + 2]);
        if (hi - lo > 90) dots++; else if (hi > 60) model++;
      }
      // Each template picture: lit pixels in the patch (top) and in the glyphs (bottom).
      const pics = [...document.querySelectorAll("#hits-templates canvas")].map((c) => {
        const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
        const half = c.width * c.width; // pixels of one square panel
        let top = 0, bottom = 0;
        for (let i = 0; i < c.width * c.height; i++) if (d[4 * i] > 40) { if (i < half) top++; else if (i >= c.width * (c.width + 2)) bottom++; }
        return { top, bottom, w: c.width, h: c.height };
      });
      select.value = "edges"; select.dispatchEvent(new Event("change")); await tick();
      const hiddenElsewhere = document.getElementById("hits-panel").hidden;
      select.value = "hits"; select.dispatchEvent(new Event("change")); await tick();
      slider.focus();
      return { panelShown, k10, k1, dots, model, pics, hiddenElsewhere, time: window.finepose.viewTimes.hits };
    }, { imageUrl: pair.image });
    await page.keyboard.press("ArrowRight");
    await page.evaluate(() => window.finepose.drawing);
    const hk = await page.evaluate(() => ({ value: document.getElementById("hits-k").value, out: document.getElementById("hits-k-out").value, hits: window.finepose.hits }));
    console.log(`  info hits view: ${hv.k10.hits} hits at k = 10, ${hv.k1.hits} at k = 1 (${hv.k10.points} points), ${hv.pics.length} template pictures, ${hv.dots} dot pixels on the model, ${hv.time.toFixed(1)} ms`);
    await check(hv.panelShown && hv.hiddenElsewhere, "the hits panel shows with the hits view only", JSON.stringify(hv));
    await check(hv.k1.hits >= 1 && hv.k1.hits <= hv.k1.points && hv.k1.hits < hv.k10.hits && hv.k10.hits <= 10 * hv.k10.points && hv.k1.pixels < hv.k10.pixels,
      "the top-k slider keeps each point's best k hits: at most one per point at k = 1, fewer drawn than at k = 10", JSON.stringify({ k1: hv.k1, k10: hv.k10 }));
    await check(hv.dots >= 8 * 12 && hv.model > 2000, "the inset shows the model with its interest points as coloured dots", JSON.stringify({ dots: hv.dots, model: hv.model }));
    await check(hv.pics.length >= Math.min(8, hv.k10.points) && hv.pics.every((p) => p.top >= 6 && p.bottom >= 20 && p.h === 2 * p.w + 2),
      "each point's template is drawn: its edge patch and the glyphs of its positive weights", JSON.stringify(hv.pics.slice(0, 6)));
    await check(hk.value === "2" && hk.out === "2" && hk.hits.k === 2 && hk.hits.hits > hv.k1.hits, "the top-k slider answers the keyboard", JSON.stringify(hk));

    // ---- The result views (Fig. 9) and the score by term ----
    const verifyDim = Number(/pub const VERIFY_DIM: usize = (\d+);/.exec(readFileSync(join(ROOT, "src/session/weights.rs"), "utf8"))?.[1]);
    const v = await page.evaluate(async ({ imageUrl }) => {
      const canvas = document.getElementById("view");
      const ctx = canvas.getContext("2d", { willReadFrequently: true });
      const { width: w, height: h } = canvas;
      const pixels = () => ctx.getImageData(0, 0, w, h).data;
      // The photo as decoded by the browser, untouched (a PNG without colour chunks).
      const bmp = await createImageBitmap(await (await fetch(imageUrl)).blob(), { colorSpaceConversion: "none", premultiplyAlpha: "none" });
      const c2 = new OffscreenCanvas(w, h).getContext("2d");
      c2.drawImage(bmp, 0, 0);
      const photo = c2.getImageData(0, 0, w, h).data;
      const scale = w / Number(document.getElementById("s-x").max);
      const [x0, y0, x1, y1] = window.finepose.result.detections[0].bbox.map((b) => b * scale);
      const inBox = (i) => { const x = i % w, y = Math.floor(i / w); return x >= Math.floor(x0) && x < Math.ceil(x1) && y >= Math.floor(y0) && y < Math.ceil(y1); };
      const select = document.getElementById("stage-view");
      const slider = document.getElementById("novel-angle");
      // Each interaction runs in a task of its own (a timer), timed from the input to the view drawn
      // (in the task that gets the worker's answer), and the pixels are read in a later task, so that
      // the long tasks it causes can be told from this analysis code's.
      window.__interactions = [];
      const inTask = (f) => new Promise((resolve) => setTimeout(async () => {
        const t0 = performance.now(); f(); await window.finepose.drawing; window.__interactions.push([t0, performance.now()]);
        setTimeout(() => resolve(pixels()), 0);
      }, 20));
      const show = (view) => inTask(() => { select.value = view; select.dispatchEvent(new Event("change")); });
      const turn = (deg) => inTask(() => { slider.value = String(deg); slider.dispatchEvent(new Event("input")); });
      // The best detection's outline (magenta) lies in its box (the line is 2.5 px wide).
      const o = await show("result");
      let oIn = 0, oOut = 0;
      for (let i = 0; i < w * h; i++) {
        if (!(o[4 * i] > 200 && o[4 * i + 1] < 120 && o[4 * i + 2] > 170) || photo[4 * i] > 200 && photo[4 * i + 1] < 120) continue;
        const x = i % w, y = Math.floor(i / w);
        if (x >= x0 - 3 && x < x1 + 3 && y >= y0 - 3 && y < y1 + 3) oIn++; else oOut++;
      }
      // Normals over the photo: pixels that differ from the photo, inside and outside the box.
      const n = await show("normals");
      const normalsMs = window.finepose.viewTimes.normals;
      let nIn = 0, nOut = 0;
      for (let i = 0; i < w * h; i++) {
        const d = Math.max(Math.abs(n[4 * i] - photo[4 * i]), Math.abs(n[4 * i + 1] - photo[4 * i + 1]), Math.abs(n[4 * i + 2] - photo[4 * i + 2]));
        if (d > 8) { if (inBox(i)) nIn++; else nOut++; }
      }
      // The novel view, unturned: the model's pixels (not the plain background) lie in the box and are the photo's.
      const bg = [27, 31, 36];
      const a = await turn(0);
      const novelMs = window.finepose.viewTimes.novel;
      let aIn = 0, aOut = 0, aSame = 0;
      for (let i = 0; i < w * h; i++) {
        if (a[4 * i] === bg[0] && a[4 * i + 1] === bg[1] && a[4 * i + 2] === bg[2]) continue;
        if (inBox(i)) aIn++; else aOut++;
        if ([0, 1, 2].every((c) => Math.abs(a[4 * i + c] - photo[4 * i + c]) <= 2)) aSame++;
      }
      // Turned by the slider, then one step by the keyboard (ArrowRight on the focused slider).
      const b = await turn(35);
      let changed = 0;
      for (let i = 0; i < a.length; i += 4) if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2]) changed++;
      slider.focus();
      return { oIn, oOut, nIn, nOut, aIn, aOut, aSame, changed, normalsMs, novelMs, view: select.value };
    }, { imageUrl: pair.image });
    await page.keyboard.press("ArrowRight");
    await page.evaluate(() => window.finepose.drawing);
    const key = await page.evaluate(() => ({ angle: document.getElementById("novel-angle").value, out: document.getElementById("novel-angle-out").value, ms: window.finepose.viewTimes.novel }));
    await check(v.oIn > 100 && v.oOut === 0, "the result view outlines the reported best detection, inside its box", JSON.stringify(v));
    await check(v.nIn > 300 && v.nOut === 0, "the normals view colours the model inside the detection's box and nothing outside", JSON.stringify(v));
    await check(v.aIn > 300 && v.aOut === 0, "the unturned novel view draws the model inside the detection's box only", JSON.stringify(v));
    await check(v.aSame >= 0.99 * v.aIn, "unturned, the novel view's texture is the photo under the model", `${v.aSame} of ${v.aIn}`);
    await check(v.changed > 300, "turning the model by the slider changes the novel view", `${v.changed} pixels changed`);
    await check(key.angle === "36" && key.out === "36", "the novel-view slider answers the keyboard", JSON.stringify(key));
    const bars = await page.evaluate(() => {
      const cols = [...document.querySelectorAll("#score-table [data-score]")].map((e) => ({ rank: Number(e.dataset.rank), score: Number(e.dataset.score) }));
      return cols.map((c) => ({ ...c, terms: [...document.querySelectorAll(`#score-table td.term[data-rank="${c.rank}"]`)].map((e) => Number(e.dataset.term)),
        widths: [...document.querySelectorAll(`#score-table td.term[data-rank="${c.rank}"] .bar`)].map((e) => e.getBoundingClientRect().width) }));
    });
    await check(bars.length === Math.min(3, d.length), "score bars for the top detections side by side", `${bars.length} columns for ${d.length} detections`);
    await check(bars.every((c) => c.terms.length === verifyDim), `each column has VERIFY_DIM = ${verifyDim} terms`, JSON.stringify(bars.map((c) => c.terms.length)));
    await check(bars.every((c) => Math.abs(c.terms.reduce((s, x) => s + x, 0) - d[c.rank].score) < 1e-6 && c.score === d[c.rank].score),
      "each column's terms sum to its reported score (within 1e-6)", JSON.stringify(bars.map((c) => [c.terms.reduce((s, x) => s + x, 0), d[c.rank]?.score])));
    await check(bars.every((c) => c.widths.some((x) => x > 5)), "the bars are drawn", JSON.stringify(bars.map((c) => Math.max(...c.widths))));
    // At a phone's width nothing sticks out: the page, the picture and the score table fit 390 px.
    await page.setViewportSize({ width: 390, height: 844 });
    const phone = await page.evaluate(() => {
      const doc = document.documentElement, sc = document.querySelector(".score-scroll");
      const cv = document.getElementById("view").getBoundingClientRect();
      return { page: doc.scrollWidth, client: doc.clientWidth, table: sc.scrollWidth, region: sc.clientWidth, canvasRight: cv.right };
    });
    await check(phone.page <= phone.client && phone.table <= phone.region && phone.canvasRight <= phone.client, "at 390 × 844 the page, the picture and the score table fit the width", JSON.stringify(phone));
    await page.setViewportSize({ width: 1280, height: 800 });
    await page.waitForTimeout(200); // long-task entries arrive after their task
    const longAfter = await page.evaluate(() => window.__longTaskSpans
      .filter(([start, ms]) => window.__interactions.some(([a, b]) => start < b && start + ms > a)).map(([, ms]) => ms));
    console.log(`  info result views: normals ${v.normalsMs.toFixed(1)} ms, novel ${v.novelMs.toFixed(1)} ms (keyboard step ${key.ms.toFixed(1)} ms); long tasks of these interactions: ${longAfter.map(Math.round).join(", ") || "none"}`);
    await check(longAfter.every((x) => x <= LONGEST_TASK_MS), `the result views add no main-thread task over ${LONGEST_TASK_MS} ms`, JSON.stringify(longAfter));

    // Cancel mid-run (in the image stage's slices), then run again to the end. The run Cancel ends
    // is in the first run's worker, kept for it (run.js's spare); the next is in a new worker.
    await page.click("#run");
    await page.waitForFunction(() => document.body.dataset.state === "running" && (window.finepose.steps?.slices ?? 0) > 0, null, { timeout: 30000, polling: 10 });
    const reused = await page.evaluate(() => window.finepose.steps.earlierRuns);
    await check(reused === 1, "a run after a finished one is in that run's worker (kept warm)", String(reused));
    const cancelMs = await page.evaluate(() => new Promise((resolve) => {
      const t0 = performance.now();
      new MutationObserver((_, o) => { if (document.body.dataset.state === "idle") { o.disconnect(); resolve(performance.now() - t0); } })
        .observe(document.body, { attributes: true, attributeFilter: ["data-state"] });
      document.getElementById("cancel").click();
    }));
    console.log(`  info Cancel to idle: ${cancelMs.toFixed(1)} ms`);
    await check(cancelMs < 50, "Cancel stops a run at once (the worker is terminated)", `${cancelMs.toFixed(1)} ms`);
    await page.click("#run");
    await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
    const again = await page.evaluate(() => ({ state: document.body.dataset.state, result: window.finepose.result, earlierRuns: window.finepose.steps.earlierRuns }));
    await check(again.state === "done" && JSON.stringify(again.result.detections) === JSON.stringify(d), "a second run gives the same detections");
    await check(again.earlierRuns === 0, "... in a new worker after a Cancel (the cancelled one was terminated)", String(again.earlierRuns));
    // Stop: before anything is verified the run goes on (and says so); once the refinement has
    // verified a detection, Stop ends the run at once with the best so far, marked stopped.
    await page.click("#run");
    await page.waitForFunction(() => document.body.dataset.state === "running" && (window.finepose.steps?.slices ?? 0) > 0, null, { timeout: 30000, polling: 10 });
    await page.click("#stop");
    await page.waitForFunction(() => /nothing is verified yet/.test(document.getElementById("status").textContent), null, { timeout: 10000 });
    const early = await page.evaluate(() => document.body.dataset.state);
    await check(early === "running", "Stop before anything is verified leaves the run going", early);
    await page.waitForFunction(() => /^refinement:/.test(document.getElementById("status").textContent), null, { timeout: 120000, polling: 20 });
    const refining = await page.evaluate(() => document.getElementById("status").textContent);
    await check(/first verified outline after \d+\.\d\d s/.test(refining), "while the run goes on, the status says when the first outline was verified (the first answer)", refining);
    const stopped = await page.evaluate(() => new Promise((resolve) => {
      const t0 = performance.now();
      const press = () => {
        if (document.body.dataset.state !== "running") {
          resolve({ state: document.body.dataset.state, result: window.finepose.result, status: document.getElementById("status").textContent, ms: performance.now() - t0 });
          return;
        }
        document.getElementById("stop").click();
        setTimeout(press, 100);
      };
      press();
    }));
    console.log(`  info Stop in the refinement: ${stopped.ms.toFixed(0)} ms to ${stopped.state}; ${stopped.status}`);
    await check(stopped.state === "done" && stopped.result?.stopped === true && stopped.result.detections.length > 0,
      "Stop in the refinement ends the run with the best verified detections, marked stopped", JSON.stringify({ state: stopped.state, stopped: stopped.result?.stopped, n: stopped.result?.detections?.length }));
    await check(/^Stopped after/.test(stopped.status), "... and the page says so", stopped.status);
    await check(JSON.stringify(again.result.stopped) === undefined, "a run to the end is not marked stopped");
    await check(errors.length === 0, "no console errors", errors.join(" | "));
    // The worker and everything it loads come from the page's folder (a sub-path, for the site).
    await check(requests.urls.includes(`${server.page}session-worker.js`) && requests.outside(server.scope).length === 0,
      `the worker loads from ${server.page} and no request of the runs leaves ${server.scope}`, JSON.stringify(requests.outside(server.scope)));

    // A worker made ahead warms up on a small copy of the photo while the page waits for the user
    // (run.js's spare); the run Run starts in it, and a second run in the same worker, give the same
    // detections as the cold run above: neither the warm-up nor an earlier run leaves anything behind.
    const warm = await context.newPage();
    const warmErrors = pageErrors(warm);
    await warm.goto(`${server.page}?${new URLSearchParams({ model: pair.model, image: pair.image, focal: String(pair.view.focal) })}`);
    const warmed = await warm.waitForFunction(() => window.finepose.spare?.state === "warm", null, { timeout: 60000, polling: 20 })
      .then(() => warm.evaluate(() => window.finepose.spare.warmUp), () => warm.evaluate(() => window.finepose.spare));
    await check(warmed?.complete === true && warmed.ms > 0, "with nothing to do, the page warms up a worker for the next run", JSON.stringify(warmed));
    const warmRuns = [];
    for (let i = 0; i < 2; i++) {
      await warm.click("#run");
      await warm.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
      warmRuns.push(await warm.evaluate(() => ({ state: document.body.dataset.state, result: window.finepose.result, steps: window.finepose.steps })));
    }
    console.log(`  info warm-up ${warmed?.ms?.toFixed(0)} ms; runs after it ${warmRuns.map((x) => x.steps.worker?.wallMs?.toFixed(0)).join(" and ")} ms (the cold run ${steps.worker?.wallMs?.toFixed(0)} ms)`);
    await check(warmRuns[0].steps.warmUp?.complete === true && warmRuns[0].steps.earlierRuns === 0 && warmRuns[1].steps.earlierRuns === 1,
      "... the first run is in the warmed worker, the second in the same worker", JSON.stringify(warmRuns.map((x) => [x.steps.warmUp, x.steps.earlierRuns])));
    await check(warmRuns.every((x) => x.state === "done" && JSON.stringify(x.result.detections) === JSON.stringify(d)),
      "... and both give the cold run's detections", JSON.stringify(warmRuns.map((x) => x.result?.detections?.[0]?.score)));
    // Run pressed while the warm-up is still going: it gives way at its next slice, and the run (in
    // that worker) gives the same detections.
    await warm.goto(`${server.page}?${new URLSearchParams({ model: pair.model, image: pair.image, focal: String(pair.view.focal) })}`);
    const during = await warm.waitForFunction(() => window.finepose.spare?.state === "warming", null, { timeout: 60000, polling: 5 }).then(() => true, () => false);
    await warm.click("#run");
    await warm.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
    const cut = await warm.evaluate(() => ({ state: document.body.dataset.state, result: window.finepose.result, steps: window.finepose.steps }));
    await check(during && cut.steps.warming === true && cut.steps.warmUp?.complete === false && cut.steps.earlierRuns === 0,
      "Run during the warm-up cuts it short and runs in its worker", JSON.stringify({ during, warming: cut.steps.warming, warmUp: cut.steps.warmUp }));
    await check(cut.state === "done" && JSON.stringify(cut.result.detections) === JSON.stringify(d), "... with the cold run's detections",
      JSON.stringify(cut.result?.detections?.[0]?.score));
    await check(warmErrors.length === 0, "no console errors with the warm-up", warmErrors.join(" | "));
    await warm.close();

    // The fallback: without Workers, the session runs on the main thread, a slice per animation frame,
    // and gives the same detections; its views are drawn too.
    const fallback = await context.newPage();
    const fallbackErrors = [];
    fallback.on("console", (m) => { if (m.type() === "error") fallbackErrors.push(m.text()); });
    fallback.on("pageerror", (e) => fallbackErrors.push(String(e)));
    await fallback.addInitScript(observe);
    await fallback.addInitScript(() => { delete window.Worker; });
    await fallback.goto(`${server.page}?${q}`);
    await fallback.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
    await fallback.waitForTimeout(200);
    const fb = await fallback.evaluate(async () => {
      const out = { state: document.body.dataset.state, error: document.body.dataset.error, result: window.finepose.result, steps: window.finepose.steps, long: window.__runLongTasks() };
      const select = document.getElementById("stage-view");
      select.value = "hits"; select.dispatchEvent(new Event("change")); await window.finepose.drawing;
      out.hits = window.finepose.hits;
      return out;
    });
    await fallback.close();
    console.log(`  info main-thread fallback: ${fb.steps?.slices} frame slices of ${fb.steps?.sliceBudgetMs} ms, longest ${fb.steps?.sliceLongestMs?.toFixed(1)} ms (${fb.steps?.sliceLongestStage}); `
      + `${fb.long.length} long tasks, longest ${Math.round(Math.max(0, ...fb.long))} ms`);
    await check(fb.state === "done" && fb.steps?.mode === "main" && JSON.stringify(fb.result?.detections) === JSON.stringify(d),
      "without Workers the session runs on the main thread and gives the same detections", JSON.stringify({ state: fb.state, error: fb.error, mode: fb.steps?.mode }));
    await check(fb.steps?.slices > 50 && fb.long.every((x) => x <= FALLBACK_TASK_MS), `... a slice per frame, no task over ${FALLBACK_TASK_MS} ms`, JSON.stringify({ steps: fb.steps, long: fb.long }));
    await check(fb.hits?.hits > 0 && fb.hits.templates > 0, "... and its views are drawn (the hits view and its panel)", JSON.stringify(fb.hits));
    await check(fallbackErrors.length === 0, "no console errors in the fallback", fallbackErrors.join(" | "));
  } finally {
    await close();
    server.stop();
  }
});
