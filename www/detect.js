// @ts-check
// The detection panel of the page: Run / Stop / Cancel, progress per stage, the stage views (edges,
// HOG glyphs, distance transform, Hough lines, superpixels, LBP codes, detector hits with their
// panel — top-k slider, interest points on the model, each point's template —, candidate outlines,
// the result), the result views of the paper's Fig. 9 (normals at the pose, a novel view textured
// from the photo), the detections list and the score by term. All the vision happens in wasm.
//
// A run is a Run (run.js: the session in a module worker, or on the main thread without one),
// cancelled by its AbortController; this module schedules what to show: the progress once per
// animation frame, and the view the page shows, asked of the run's session (session-views.js) and
// painted by paint.js; the score table is terms.js's.
//
// Several models run one after the other on the same photo (model-run.js); their detections are
// merged by the core's rule (one object region, one model: the better-scored wins) and the result
// view outlines each model's best kept detection in its colour, with a legend.
import { download } from "./draw.js";
import { scoreTable, shortName } from "./terms.js";
import { Run, DISPOSED, warmUp, spareFigures } from "./run.js";
import { errorText } from "./errors.js";
import { ViewPainter, modelColour } from "./paint.js";
import { $, byId } from "./dom.js";
import { hooks } from "./hooks.js";

export { modelColour };

/** @typedef {import("./run.js").Outcome} Outcome */
/** @typedef {import("./session-views.js").ViewRequest} ViewRequest */
/** @typedef {import("./main.js").App} App */

const STAGES = ["image", "model", "detectors", "correspondences", "candidates", "scoring", "refinement"];
// During a run the stage view is redrawn when the stage changes and, for the views that change within
// a stage (LIVE_VIEWS), at most every VIEW_REDRAW_MS, and in the worker less often if its answers
// would take more than VIEW_SHARE of its time: each answer is work taken from the session (12
// candidate outlines are rendered, 9-18 ms a request in the worker; at 100 ms the views took 7-8 %).
const VIEW_REDRAW_MS = 200;
const VIEW_SHARE = 0.05;
const LIVE_VIEWS = ["candidates"];
// How many detections the score table shows side by side.
const SCORE_COLUMNS = 3;
// How many candidate outlines the candidates view draws (the best brighter).
const CANDIDATE_OUTLINES = 12;
// Pixels per HOG cell in the template pictures of the hits panel.
const TEMPLATE_CELL_PX = 16;

/** What the status line says after a Stop before anything was verified (the run goes on). */
const UNVERIFIED = " (Stop: nothing is verified yet, so the run goes on; Cancel ends it.)";

/**
 * @typedef {object} Job  The running detection, as this panel follows it.
 * @property {Run} run
 * @property {AbortController} controller  aborted by Cancel, new inputs, a new run or the Label tab
 * @property {string} note  appended to the progress line (after a Stop that found nothing verified)
 * @property {number} lastDraw  when the stage view was last asked for, ms
 * @property {string} lastDrawnStage  its model and stage
 * @property {boolean} viewPending  a view is asked for and not drawn yet
 */

/**
 * @typedef {object} Finished  The finished run, whose session answers the views (of model `focus`,
 * the best detection's, for the per-model views) until new inputs or a new run drop it.
 * @property {Run} run
 * @property {string} json  the detections JSON
 * @property {string[]} models  the models' names
 * @property {number[]} shown  each model's outlined rank (-1: none kept)
 * @property {number} focus
 */

/**
 * Builds the detection panel over the picture `canvas` (its context `ctx`). `setState(state,
 * message)` and `status(text)` are the page's; `redraw()` draws the pose view; `onResult()` is called
 * when a result appears or is dropped. Returns {start, reset, cancel, isRunning, teaching, warm}.
 * @param {{fp: typeof import("finepose"), app: App, canvas: HTMLCanvasElement, ctx: CanvasRenderingContext2D,
 *   setState: (state: string, message?: string) => void, status: (text: string) => void, redraw: () => void,
 *   useWorker?: boolean, onResult?: () => void}} page
 */
export function setupDetection({ fp, app, canvas, ctx, setState, status, redraw, useWorker = true, onResult = () => {} }) {
  const ui = {
    run: byId("run", HTMLButtonElement), cancel: byId("cancel", HTMLButtonElement), stop: byId("stop", HTMLButtonElement),
    view: byId("stage-view", HTMLSelectElement), bars: byId("stage-bars", HTMLElement), results: byId("results", HTMLElement),
    exportJson: byId("export-json", HTMLButtonElement), exportPng: byId("export-png", HTMLButtonElement), useFocal: byId("use-focal", HTMLInputElement),
    angle: byId("novel-angle", HTMLInputElement), angleOut: byId("novel-angle-out", HTMLOutputElement),
    scores: byId("score-breakdown", HTMLElement), scoreTable: byId("score-table", HTMLTableElement),
    lbpLegend: byId("lbp-legend", HTMLElement), lbpSwatches: byId("lbp-swatches", HTMLElement),
    modelLegend: byId("model-legend", HTMLElement), modelSwatches: byId("model-swatches", HTMLElement),
    hitsPanel: byId("hits-panel", HTMLElement), hitsK: byId("hits-k", HTMLInputElement), hitsKOut: byId("hits-k-out", HTMLOutputElement),
    hitsModel: byId("hits-model", HTMLCanvasElement), hitsTemplates: byId("hits-templates", HTMLElement),
  };
  const painter = new ViewPainter(ctx, { hitsModel: ui.hitsModel, hitsTemplates: ui.hitsTemplates });
  // The last time (ms) each view took from its request to its pixels, for tests and curious users.
  hooks.viewTimes = {};
  // Settles when the view last asked for is drawn (tests and scripts wait on it).
  hooks.drawing = Promise.resolve();
  /** @type {Job | null} */
  let job = null;
  /** @type {Finished | null} */
  let lastResult = null;
  let viewSeq = 0; // the number of the view last asked for; older answers are not drawn

  // The LBP view's legend: the core's colour per code (8 neighbours), the non-uniform code last.
  const palette = fp.lbpPalette(8);
  ui.lbpSwatches.replaceChildren(...Array.from({ length: palette.length / 3 }, (_, c) => {
    const span = document.createElement("span");
    const swatch = document.createElement("i");
    swatch.style.background = `rgb(${palette[3 * c]} ${palette[3 * c + 1]} ${palette[3 * c + 2]})`;
    span.append(swatch, c < palette.length / 3 - 1 ? String(c) : "other");
    return span;
  }));
  ui.bars.replaceChildren(...STAGES.map((s) => {
    const row = document.createElement("div");
    row.className = "stage-row";
    row.innerHTML = `<span>${s}</span><progress id="p-${s}" max="1" value="0"></progress><output id="t-${s}"></output><small id="w-${s}" class="stage-work"></small>`;
    return row;
  }));
  const bars = STAGES.map((s) => ({ stage: s, bar: byId(`p-${s}`, HTMLProgressElement), time: byId(`t-${s}`, HTMLOutputElement), work: byId(`w-${s}`, HTMLElement) }));

  function resetBars() {
    for (const { bar, time, work } of bars) { bar.value = 0; time.value = ""; work.textContent = ""; }
    hooks.work = undefined;
  }

  /**
   * @param {import("./model-run.js").RunProgress} p
   * @param {Record<string, number>} times
   * @param {Record<string, Record<string, number>> | undefined} kernels  the work per stage
   */
  function showProgress(p, times, kernels) {
    const k = STAGES.indexOf(p.stage);
    bars.forEach(({ stage, bar, time, work }, i) => {
      bar.value = i < k || p.finished || p.modelFinished ? 1 : i === k ? (p.total ? p.done / p.total : 0) : 0;
      time.value = times[stage] ? `${Math.round(times[stage])} ms` : "";
      work.textContent = workText(kernels?.[stage]);
    });
    hooks.work = kernels;
  }

  // ---- The views: a request to the run's session, its answer painted ----

  /** The model whose views the page shows: the running one, or once finished the request's. */
  const viewModel = (/** @type {ViewRequest} */ req) => req.model ?? job?.run.latest?.progress.model ?? 0;

  /**
   * The request for the view the page shows: of the running model, or once finished of the best
   * detection's model (`focus`) at its rank.
   * @param {Run} run
   * @returns {ViewRequest}
   */
  function viewRequest(run) {
    if (!app.photo) throw new Error("no photo");
    const { width, height } = app.photo;
    const view = ui.view.value;
    /** @type {ViewRequest} */
    const req = { view, width, height };
    const done = !job && !!lastResult && lastResult.run === run;
    if (done && lastResult && lastResult.models.length > 1) { req.model = lastResult.focus; req.rank = Math.max(0, lastResult.shown[lastResult.focus] ?? 0); }
    if (view === "hits") Object.assign(req, { k: Number(ui.hitsK.value), cell: TEMPLATE_CELL_PX, ...painter.hitsRequest(run, viewModel(req)) });
    else if (view === "novel") req.angle = Number(ui.angle.value);
    else if (view === "candidates") req.candidates = CANDIDATE_OUTLINES;
    return req;
  }

  /**
   * Draws the view the page shows: the pose view (main.js) or the photo before any run, else the
   * photo and what the session has for the view, once it answers. Returns (and keeps in
   * window.finepose.drawing) a promise that settles when it is drawn.
   */
  function drawView() {
    const seq = ++viewSeq;
    const view = ui.view.value;
    const run = job?.run ?? lastResult?.run;
    ui.hitsPanel.hidden = view !== "hits" || !run || !app.photo;
    ui.lbpLegend.hidden = view !== "lbp" || !run || !app.photo;
    const several = !job && !!lastResult && lastResult.run === run && lastResult.models.length > 1;
    ui.modelLegend.hidden = view !== "result" || !several || !app.photo;
    /** @type {Promise<void>} */
    let drawn = Promise.resolve();
    const image = app.image;
    if (app.photo && image) {
      if (view === "pose" || !run) redraw();
      else if (view === "result" && several) drawn = drawModelOutlines(seq, run, image);
      else {
        const req = viewRequest(run);
        const t0 = performance.now();
        drawn = run.view(req).then((data) => {
          if (seq !== viewSeq) return; // a newer view was asked for meanwhile
          const p0 = performance.now();
          const hits = painter.paint(image, req, data, run, viewModel(req));
          if (hits) hooks.hits = hits;
          const now = performance.now();
          hooks.viewTimes[view] = now - t0;
          run.drew(now - p0);
        }, (e) => { if (e !== DISPOSED && seq === viewSeq) showViewError(view, e); });
      }
    }
    hooks.drawing = drawn;
    return drawn;
  }

  /**
   * The result view of several models: each model's best kept detection outlined in its colour
   * (models whose detections were all explained by others draw nothing), asked of the session per
   * model. Returns a promise that settles when drawn.
   * @param {number} seq
   * @param {Run} run
   * @param {ImageData} image
   * @returns {Promise<void>}
   */
  function drawModelOutlines(seq, run, image) {
    if (!app.photo || !lastResult) return Promise.resolve();
    const { width, height } = app.photo;
    const { shown } = lastResult;
    const asks = shown.flatMap((rank, model) => (rank < 0 ? [] : [{ model, req: { view: "result", width, height, model, rank } }]));
    const t0 = performance.now();
    return Promise.all(asks.map(({ req }) => run.view(req))).then((data) => {
      if (seq !== viewSeq) return;
      // One outline each: [k, x0, y0, x1, y1 (k times)].
      painter.paintModelOutlines(image, data.map((d, k) => ({ model: asks[k].model, outlines: d?.outlines })));
      hooks.viewTimes.result = performance.now() - t0;
    }, (e) => { if (e !== DISPOSED && seq === viewSeq) showViewError("result", e); });
  }

  /**
   * The legend of a run of several models: a swatch per model, and what became of it.
   * @param {string[]} names
   * @param {import("finepose").Detections} det
   */
  function showLegend(names, det) {
    const line = fp.foundConfidence();
    ui.modelSwatches.replaceChildren(...names.map((name, i) => {
      const span = document.createElement("span");
      const swatch = document.createElement("i");
      const colour = modelColour(i);
      swatch.style.background = colour;
      const best = det.detections.find((d) => d.model === name);
      span.dataset.model = name;
      span.dataset.colour = colour;
      const what = !best ? "no detection kept" : `${(best.confidence ?? 0) >= line ? "found" : "unsure"}, confidence ${(100 * (best.confidence ?? 0)).toFixed(0)} %`;
      span.append(swatch, `${name} (${what})`);
      return span;
    }));
  }

  /**
   * A view that cannot be drawn is reported; a running detection goes on.
   * @param {string} view
   * @param {unknown} e
   */
  function showViewError(view, e) {
    const message = `The ${view} view could not be drawn: ${errorText(e)}`;
    if (job) {
      document.body.dataset.error = message;
      byId("error", HTMLElement).textContent = message;
      byId("error", HTMLElement).hidden = false;
    } else setState("error", message);
  }

  /**
   * The detections list (and, for several models, the legend); returns the detections.
   * @param {string} json
   * @param {string[]} names
   * @returns {import("finepose").Detections}
   */
  function showResults(json, names) {
    const det = JSON.parse(json);
    const several = names.length > 1;
    ui.results.replaceChildren(...det.detections.map((/** @type {import("finepose").Detection} */ d, /** @type {number} */ i) => {
      const li = document.createElement("li");
      // The calibrated confidence (P(correct), src/score/confidence.rs) at or above the core's
      // line means "found"; below it the pose is the best guess, and the object may not be there.
      const line = fp.foundConfidence();
      hooks.foundConfidence = line;
      const confidence = d.confidence ?? 0;
      const verdict = confidence >= line ? "found" : "unsure";
      li.dataset.verdict = verdict;
      li.dataset.confidence = String(confidence);
      li.textContent = `#${i + 1} ${several ? `${d.model} ` : ""}${verdict}: confidence ${(100 * confidence).toFixed(0)} %, score ${d.score.toFixed(3)}, f ${d.f.toFixed(0)} px, box [${d.bbox.map((v) => v.toFixed(0)).join(", ")}]`;
      if (several) {
        li.dataset.model = d.model;
        const swatch = document.createElement("i");
        swatch.className = "swatch";
        swatch.style.background = modelColour(names.indexOf(d.model));
        li.prepend(swatch);
      }
      li.title = `confidence: the estimated probability that this pose is right (symmetric Eq. 9 below 0.1), `
        + `calibrated on training scenes of two renderers and on photos without the object; found from ${100 * line} %`;
      return li;
    }));
    ui.exportJson.disabled = ui.exportPng.disabled = false;
    if (several) showLegend(names, det);
    return det;
  }

  // ---- A run: started, its progress drawn, finished ----

  /**
   * Draws the latest progress and, when due, asks for the stage view again.
   * @param {Job} j
   */
  function drawProgress(j) {
    const { run } = j;
    if (!run.latest) return;
    const { progress: p, stageTimes, candidates, work, kernels } = run.latest;
    showProgress(p, stageTimes, kernels);
    // Several models: which one, e.g. "model 2 of 3: kallax — scoring: 3 / 32 — ...".
    const which = run.models.length > 1 ? `model ${(p.model ?? 0) + 1} of ${run.models.length}: ${shortName(run.models[p.model ?? 0])} — ` : "";
    // The first verified outline (the session's first answer, drawn in the candidates view) and when.
    const first = work?.firstVerifiedMs === undefined ? "" : ` — first verified outline after ${(work.firstVerifiedMs / 1000).toFixed(2)} s`;
    status(`${which}${p.stage}: ${p.done} / ${p.total} — ${candidates} candidates${first}${j.note}`);
    const now = performance.now();
    const view = ui.view.value;
    const every = Math.max(VIEW_REDRAW_MS, work?.views ? work.viewMs / work.views / VIEW_SHARE : 0);
    const stageKey = `${p.model ?? 0}:${p.stage}`;
    const due = p.finished || stageKey !== j.lastDrawnStage || LIVE_VIEWS.includes(view) && now - j.lastDraw >= every;
    if (view !== "pose" && !j.viewPending && due) {
      j.lastDraw = now;
      j.lastDrawnStage = stageKey;
      j.viewPending = true;
      drawView().finally(() => { j.viewPending = false; });
    }
  }

  /**
   * Ends the running detection: "done" with its outcome, "cancelled", or "error" with the message.
   * @param {"done" | "cancelled" | "error"} state
   * @param {Outcome | string} [detail]
   */
  function finish(state, detail) {
    const j = job;
    if (!j) return;
    job = null;
    ui.run.disabled = false;
    ui.cancel.disabled = ui.stop.disabled = true;
    if (state === "done" && typeof detail === "object") {
      const { run } = j;
      const det = JSON.parse(detail.result);
      // The per-model views show the best detection's model (the first, with no detection at all).
      const focus = Math.max(0, run.models.indexOf(det.detections[0]?.model));
      lastResult = { run, json: detail.result, models: run.models, shown: detail.shown ?? [0], focus };
      const result = showResults(detail.result, run.models);
      hooks.result = result;
      if (run.latest) showProgress(run.latest.progress, run.latest.stageTimes, run.latest.kernels);
      ui.view.value = "result";
      ui.angle.disabled = false;
      ui.scores.hidden = !scoreTable(ui.scoreTable, detail.scores);
      setState("done");
      onResult();
      const several = run.models.length > 1;
      const standIns = Array.isArray(detail.standIn) ? detail.standIn : [detail.standIn];
      const standIn = standIns.map((st, i) => (st
        ? ` ${several ? `${run.models[i]}: its` : "The model's"} ${st.modelTriangles.toLocaleString()} triangles were rendered through a stand-in of ${st.triangles.toLocaleString()}` +
          ` (simplified within ${(100 * st.errorRel).toFixed(2)} % of its size; silhouette IoU ≥ ${st.worstIou.toFixed(3)}); the scores were verified on the model itself.`
        : "")).join("");
      app.standIn = several ? standIns : (detail.standIn ?? null);
      const n = result.detections.length;
      const ms = Math.round(performance.now() - run.started);
      // Several models stopped: which one was stopped and which were skipped.
      const at = run.latest?.progress.model ?? 0;
      const skipped = run.models.slice(at + 1);
      const where = several && result.stopped
        ? ` (in model ${at + 1} of ${run.models.length}, ${run.models[at]}${skipped.length ? `; skipped: ${skipped.join(", ")}` : ""})`
        : "";
      const of = several ? ` of ${run.models.length} models` : "";
      status(result.stopped
        ? `Stopped after ${ms} ms${where}: kept the best ${n === 1 ? "detection" : `${n} detections`} verified so far.${standIn}`
        : `Done in ${ms} ms: ${n} detections${of}.${standIn}`);
    } else {
      j.controller.abort(); // the run's session ends (a failed one has ended already)
      if (state === "cancelled") { setState("idle"); status("Cancelled."); } else setState("error", typeof detail === "string" ? detail : "");
    }
    drawView();
  }

  /** Drops the last result (its run and its worker with it) and the views of it. */
  function dropResult() {
    const had = !!lastResult;
    lastResult?.run.dispose();
    lastResult = null;
    if (had) onResult();
    hooks.result = undefined;
    ui.results.replaceChildren();
    ui.modelSwatches.replaceChildren();
    ui.modelLegend.hidden = true;
    ui.scores.hidden = true;
    ui.scoreTable.replaceChildren();
    ui.angle.disabled = true;
    ui.exportJson.disabled = ui.exportPng.disabled = true;
  }

  /**
   * Starts a detection; `initial` ({R, t, f}, working pixels) seeds it with a pose (the labelling tool).
   * @param {{initial?: import("finepose").Pose}} [seed]
   */
  function start({ initial } = {}) {
    if (!app.models.length || !app.photo) return;
    if (job) finish("cancelled");
    dropResult();
    resetBars();
    const focal = ui.useFocal.checked ? (app.focalGiven ?? Number(byId("s-focal", HTMLInputElement).value)) : undefined;
    const controller = new AbortController();
    const run = new Run(fp, {
      models: app.models, photo: app.photo, photoBytes: app.photoBytes, photoPixels: app.photoPixels,
      options: { focal, seed: 1, initial }, scoreColumns: SCORE_COLUMNS,
    }, {
      signal: controller.signal, useWorker,
      onProgress: () => { if (job?.run === run) drawProgress(job); },
      onUnverified: () => { if (job?.run === run) { job.note = UNVERIFIED; status(UNVERIFIED); } },
    });
    const j = job = { run, controller, note: "", lastDraw: 0, lastDrawnStage: "", viewPending: false };
    hooks.steps = run.figures;
    run.result.then((outcome) => { if (job === j) finish("done", outcome); }, (e) => { if (job === j) finish("error", errorText(e)); });
    ui.run.disabled = true;
    ui.cancel.disabled = ui.stop.disabled = false;
    if (ui.view.value === "pose") ui.view.value = "candidates";
    setState("running");
    drawView();
  }

  ui.run.addEventListener("click", () => start());
  ui.cancel.addEventListener("click", () => finish("cancelled"));
  // Stop: ends the run keeping the best detections verified so far; before any, says so.
  ui.stop.addEventListener("click", () => job?.run.keep());
  ui.view.addEventListener("change", drawView);
  // "[" and "]" step through the stage views (not while typing in a field; in label mode they
  // select pairs, label.js).
  document.addEventListener("keydown", (e) => {
    if (e.key !== "[" && e.key !== "]" || e.ctrlKey || e.metaKey || e.altKey || document.body.dataset.mode === "label") return;
    if (e.target instanceof HTMLElement && e.target.matches("input:not([type=range]):not([type=checkbox]), textarea")) return;
    const options = [...ui.view.options];
    const k = options.findIndex((o) => o.value === ui.view.value);
    ui.view.value = options[(k + (e.key === "]" ? 1 : options.length - 1)) % options.length].value;
    e.preventDefault();
    drawView();
  });
  ui.hitsK.addEventListener("input", () => {
    ui.hitsKOut.value = ui.hitsK.value;
    if (ui.view.value !== "hits") ui.view.value = "hits";
    drawView();
  });
  ui.angle.addEventListener("input", () => {
    ui.angleOut.value = ui.angle.value;
    if (ui.view.value !== "novel") ui.view.value = "novel";
    drawView();
  });
  ui.exportJson.addEventListener("click", () => lastResult && download(`${app.photoName.replace(/\.[^.]*$/, "")}.json`, new Blob([lastResult.json], { type: "application/json" })));
  ui.exportPng.addEventListener("click", () => canvas.toBlob((b) => b && download("overlay.png", b)));

  /** New inputs: a running detection stops and the last result (its views and scores) is dropped. */
  function reset() {
    finish("cancelled");
    if (!lastResult) return;
    dropResult();
    ui.view.value = "pose";
    ui.hitsPanel.hidden = ui.lbpLegend.hidden = ui.modelLegend.hidden = true;
  }

  /**
   * The finished run for teaching (teach.js): {run, focus (the best detection's model), models
   * (names), json}, or null while running or before any result.
   */
  function teaching() {
    if (job || !lastResult) return null;
    const { run, focus, models, json } = lastResult;
    return { run, focus, models, json };
  }

  /**
   * Warms up a worker for the next run (run.js's spare) on the page's inputs: the first model and the
   * photo shrunk to a short side of about WARM_SIDE pixels, the focal length shrunk with it.
   */
  function warm() {
    if (!useWorker) return;
    hooks.spare = spareFigures;
    warmUp(() => {
      if (!app.models.length || !app.image) return null;
      const k = Math.max(1, Math.floor(Math.min(app.image.width, app.image.height) / WARM_SIDE));
      const { bytes, name } = app.models[0];
      const focal = (app.focalGiven ?? Number(byId("s-focal", HTMLInputElement).value)) / k;
      return { models: [{ bytes, name }], photoPixels: shrink(app.image, k), options: { focal, seed: 1 }, scoreColumns: SCORE_COLUMNS };
    });
  }

  return { start, reset, cancel: () => finish("cancelled"), isRunning: () => !!job, teaching, warm };
}

/** What each counter of a stage's work is called under its bar (wasm `Detector.work()`'s keys). */
const WORK_NAMES = [
  ["renders", "render"], ["pixels_rasterised", "px rasterised"], ["edge_maps", "edge map"],
  ["distance_transforms", "distance transform"], ["hog_cells", "HOG cell"], ["coverage_lookups", "coverage lookup"],
  ["lm_iterations", "LM iteration"],
];

/**
 * A stage's work in a line: "924 renders · 39.7 M px rasterised · …", the counters that are not 0.
 * @param {Record<string, number> | undefined} w
 */
export function workText(w) {
  if (!w) return "";
  const n = (/** @type {number} */ x) => x >= 1e6 ? `${(x / 1e6).toFixed(1)} M` : x >= 1e4 ? `${Math.round(x / 1e3)} k` : String(x);
  // "px" stays as it is; the rest take an "s" but for one.
  const name = (/** @type {string} */ s, /** @type {number} */ x) => x === 1 || s.startsWith("px") ? s : `${s}s`;
  return WORK_NAMES.filter(([key]) => w[key] > 0).map(([key, s]) => `${n(w[key])} ${name(s, w[key])}`).join(" · ");
}

/** The warm-up photo's short side, pixels (a 640 × 480 photo: 160 × 120). */
const WARM_SIDE = 120;

/**
 * `image` shrunk by a whole factor `k` (the rest cut off), each pixel the mean of at most 4 × 4
 * samples spread over its k × k block: a few milliseconds whatever the photo's size.
 * @param {ImageData} image
 * @param {number} k
 * @returns {{rgba: Uint8Array, width: number, height: number}}
 */
export function shrink(image, k) {
  const width = Math.floor(image.width / k), height = Math.floor(image.height / k);
  const rgba = new Uint8Array(width * height * 4);
  const src = image.data, step = Math.ceil(k / 4), per = Math.ceil(k / step);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      for (let c = 0; c < 4; c++) {
        let sum = 0;
        for (let dy = 0; dy < k; dy += step) {
          const row = ((y * k + dy) * image.width + x * k) * 4 + c;
          for (let dx = 0; dx < k; dx += step) sum += src[row + dx * 4];
        }
        rgba[(y * width + x) * 4 + c] = Math.round(sum / (per * per));
      }
    }
  }
  return { rgba, width, height };
}
