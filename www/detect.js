// The detection session on the page: Run / Cancel, progress per stage, the stage views (edges, HOG
// glyphs, distance transform, Hough lines, superpixels, LBP codes, detector hits with their panel —
// top-k slider, interest points on the model, each point's template —, candidate outlines, the
// result), the result views of the paper's Fig. 9 (normals at the pose, a novel view textured from
// the photo) and the score by term. All the vision happens in wasm; this module schedules and draws.
//
// The session runs in a module Web Worker (session-worker.js): the worker steps it continuously and
// posts its progress; the main thread draws the progress once per animation frame and asks the worker
// for the arrays of the view it shows (session-views.js), so no session work runs on the main thread.
// Without module workers (or with ?worker=0) the session runs here, a slice per animation frame.
//
// Several models run one after the other on the same photo (model-run.js, in the worker or here);
// their detections are merged by the core's rule (one object region, one model: the better-scored
// wins) and the result view outlines each model's best kept detection in its colour, with a legend.
import { viewData } from "./session-views.js";
import { strokeSegments, download } from "./draw.js";
import { termCell, setTermCell } from "./terms.js";
import { ModelRun } from "./model-run.js";

const STAGES = ["image", "model", "detectors", "correspondences", "candidates", "scoring", "refinement"];
// The worker's script, beside this module.
const WORKER_URL = new URL("./session-worker.js", import.meta.url);
// Work per animation frame when the session runs on the main thread (the fallback): 12 ms leaves ~4 ms
// of a 60 Hz frame for drawing (at 8 ms the page spent 2.1-2.4x its compute time waiting for frames:
// scripts/bench/page.mjs).
const FRAME_BUDGET_MS = 12;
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
// The views of the photo's features, drawn by the core.
const FEATURE_VIEWS = ["hog", "distance", "hough", "superpixels", "lbp"];
// Pixels per HOG cell in the template pictures of the hits panel.
const TEMPLATE_CELL_PX = 16;
// The novel view's background (no photo behind it, as in Fig. 9).
const NOVEL_BACKGROUND = "#1b1f24";

/**
 * The colour of the `i`-th model of a run (the loaded models' order): its outline in the result
 * view, its swatch in the legend and the model list. The first is the one-model result's magenta.
 */
export const MODEL_COLOURS = ["#ff2bd6", "#00e676", "#ff9100", "#2979ff", "#ffea00", "#d500f9", "#00e5ff", "#ff1744"];
export function modelColour(i) { return MODEL_COLOURS[i % MODEL_COLOURS.length]; }

/** A model's name as the progress line says it: its file name without the extension. */
const shortName = (name) => name.replace(/\.(glb|gltf)$/i, "");

/** The colour of 3D interest point `p`: its hits on the photo, its dot on the model, its template's frame. */
export function pointColour(p) {
  return `hsl(${(p * 47) % 360} 90% 55%)`;
}

/** What the status line says after a Stop before anything was verified (the run goes on). */
const UNVERIFIED = " (Stop: nothing is verified yet, so the run goes on; Cancel ends it.)";

/** What a view request is refused with once its session is stopped (not an error: nothing to draw). */
const STOPPED = Symbol("stopped");

/**
 * The session in a module worker: `ready` resolves true once its wasm is up (false if it cannot
 * load: the caller falls back to the main thread), and `sliceMs` is then its slice of work (ms);
 * `start(inputs)` begins the run; `view(req)` resolves with a view's data; `stop()` terminates the
 * worker (its memory is released). `on` gets the worker's progress, done and error messages, and
 * `on.failure(message)` an uncaught error in it. Throws if the browser cannot make a module worker.
 */
function workerSession(on) {
  const worker = new Worker(WORKER_URL, { type: "module" });
  const pending = new Map(); // id -> {resolve, reject}
  let nextId = 0, stopped = false, isReady = false, settle;
  const ready = new Promise((resolve) => { settle = resolve; });
  worker.onmessage = ({ data: m }) => {
    if (m.type === "ready") {
      isReady = true;
      session.sliceMs = m.sliceMs;
      settle(true);
    } else if (m.type === "fatal") settle(false);
    else if (m.type === "reply") {
      const p = pending.get(m.id);
      pending.delete(m.id);
      if (m.error !== undefined) p?.reject(new Error(m.error)); else p?.resolve(m.data);
    } else on[m.type]?.(m);
  };
  worker.onerror = (e) => {
    e.preventDefault();
    if (isReady) on.failure(e.message || "the worker stopped"); else settle(false);
  };
  worker.onmessageerror = () => on.failure("a message from the worker could not be read");
  const session = {
    mode: "worker", ready, sliceMs: undefined,
    start(inputs) { worker.postMessage({ type: "start", ...inputs }); },
    /** Stop keeping the best: the worker answers "done" (stopped) or "unverified". */
    keep() { worker.postMessage({ type: "stop" }); },
    view(req) {
      if (stopped) return Promise.reject(STOPPED);
      const id = ++nextId;
      worker.postMessage({ type: "view", id, req });
      return new Promise((resolve, reject) => pending.set(id, { resolve, reject }));
    },
    stop() {
      stopped = true;
      worker.terminate();
      for (const p of pending.values()) p.reject(STOPPED);
      pending.clear();
    },
  };
  return session;
}

/**
 * The session on the main thread (the fallback): a Detector per model of the page's own wasm
 * instance (model-run.js), stepped by the caller; `view(req)` returns a view's data at once (of
 * model `req.model`, default the current one). Throws what a Detector's constructor throws.
 */
function mainSession(fp, models, photo, options) {
  const run = new ModelRun(fp, models, photo, options, SCORE_COLUMNS);
  return {
    mode: "main",
    step: (budgetMs) => run.step(budgetMs),
    candidates: () => run.candidates(),
    result: () => run.outcome(),
    /** Stop keeping the best: the outcome (stopped), or null while nothing is verified. */
    keep: () => run.stop(),
    view: (req) => { const i = req.model ?? run.current; return viewData(run.detector(i), run.model(i), req).data; },
    // After a panic inside wasm a handle may stay borrowed and refuse: it is dropped with the page's reference.
    stop() { run.free(); },
  };
}

export function setupDetection({ fp, app, $, canvas, ctx, setState, status, redraw, useWorker = true, onResult = () => {} }) {
  const ui = {
    run: $("run"), cancel: $("cancel"), stop: $("stop"), view: $("stage-view"), bars: $("stage-bars"),
    results: $("results"), exportJson: $("export-json"), exportPng: $("export-png"), useFocal: $("use-focal"),
    angle: $("novel-angle"), angleOut: $("novel-angle-out"), scores: $("score-breakdown"), scoreTable: $("score-table"),
    lbpLegend: $("lbp-legend"), lbpSwatches: $("lbp-swatches"), modelLegend: $("model-legend"), modelSwatches: $("model-swatches"),
    hitsPanel: $("hits-panel"), hitsK: $("hits-k"), hitsKOut: $("hits-k-out"), hitsModel: $("hits-model"), hitsTemplates: $("hits-templates"),
  };
  // What the hits panel shows, so that it is drawn once per session, model and stage (not every redraw).
  let panel = { session: null, model: -1, overview: false, templatesKey: "" };
  // An off-screen canvas for the RGBA layers the core draws (normals, novel view), composited over the photo.
  const layer = document.createElement("canvas");
  const layerCtx = layer.getContext("2d");
  // The last time (ms) each view took from its request to its pixels, for tests and curious users.
  window.fineposeViewTimes = {};
  // Settles when the view last asked for is drawn (tests and scripts wait on it).
  window.fineposeDrawing = Promise.resolve();
  // The running detection: {session, started, latest (progress message), frame, steps, ...}.
  let job = null;
  // {session, json, models (names), shown (each model's outlined rank), focus}: the finished run,
  // whose session answers the views (of model `focus`, the best detection's, for the per-model views).
  let lastResult = null;
  let viewSeq = 0; // the number of the view last asked for; older answers are not drawn
  let workersFailed = false; // a module worker could not start once: the main thread from then on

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
    row.innerHTML = `<span>${s}</span><progress id="p-${s}" max="1" value="0"></progress><output id="t-${s}"></output>`;
    return row;
  }));

  function resetBars() {
    for (const s of STAGES) { $(`p-${s}`).value = 0; $(`t-${s}`).value = ""; }
  }

  function showProgress(p, times) {
    const k = STAGES.indexOf(p.stage);
    STAGES.forEach((s, i) => {
      const bar = $(`p-${s}`);
      bar.value = i < k || p.finished || p.modelFinished ? 1 : i === k ? (p.total ? p.done / p.total : 0) : 0;
      $(`t-${s}`).value = times[s] ? `${Math.round(times[s])} ms` : "";
    });
  }

  // ---- The views: a request to the session, its answer drawn ----

  /**
   * The request for the view the page shows: of the running model, or once finished of the best
   * detection's model (`focus`) at its rank.
   */
  function viewRequest(session) {
    const { width, height } = app.photo;
    const view = ui.view.value;
    const req = { view, width, height };
    const done = !job && !!lastResult && lastResult.session === session;
    if (done && lastResult.models.length > 1) { req.model = lastResult.focus; req.rank = Math.max(0, lastResult.shown[lastResult.focus] ?? 0); }
    const model = req.model ?? job?.latest?.progress.model ?? 0;
    if (view === "hits") {
      const same = panel.session === session && panel.model === model;
      Object.assign(req, {
        k: Number(ui.hitsK.value), cell: TEMPLATE_CELL_PX, templatesKey: same ? panel.templatesKey : "",
        overview: same && panel.overview ? null : { width: ui.hitsModel.width, height: ui.hitsModel.height },
      });
    } else if (view === "novel") req.angle = Number(ui.angle.value);
    else if (view === "candidates") req.candidates = CANDIDATE_OUTLINES;
    return req;
  }

  /**
   * Draws the view the page shows: the pose view (main.js) or the photo before any run, else the
   * photo and what the session has for the view, once it answers. Returns (and keeps in
   * window.fineposeDrawing) a promise that settles when it is drawn.
   */
  function drawView() {
    const seq = ++viewSeq;
    const view = ui.view.value;
    const session = job?.session ?? lastResult?.session;
    ui.hitsPanel.hidden = view !== "hits" || !session || !app.photo;
    ui.lbpLegend.hidden = view !== "lbp" || !session || !app.photo;
    const several = !job && !!lastResult && lastResult.session === session && lastResult.models.length > 1;
    ui.modelLegend.hidden = view !== "result" || !several || !app.photo;
    let drawn = Promise.resolve();
    if (app.photo && app.image) {
      if (view === "pose" || !job && !lastResult) redraw();
      else if (!session?.view) ctx.putImageData(app.image, 0, 0); // the worker is still starting
      else if (view === "result" && several) drawn = drawModelOutlines(seq, session);
      else {
        const req = viewRequest(session);
        const t0 = performance.now();
        const paint = (data) => {
          if (seq !== viewSeq) return; // a newer view was asked for meanwhile
          const p0 = performance.now();
          paintView(req, data, session);
          const now = performance.now();
          window.fineposeViewTimes[view] = now - t0;
          if (job?.session === session && session.mode === "worker") job.steps.draw(now - p0);
        };
        const failed = (e) => { if (e !== STOPPED && seq === viewSeq) showViewError(view, e); };
        if (session.mode === "main") {
          try { paint(session.view(req)); } catch (e) { failed(e); }
        } else drawn = session.view(req).then(paint, failed);
      }
    }
    window.fineposeDrawing = drawn;
    return drawn;
  }

  /**
   * The result view of several models: each model's best kept detection outlined in its colour
   * (models whose detections were all explained by others draw nothing), asked of the session per
   * model. Returns a promise that settles when drawn.
   */
  function drawModelOutlines(seq, session) {
    const { width, height } = app.photo;
    const { shown } = lastResult;
    const asks = shown.flatMap((rank, model) => (rank < 0 ? [] : [{ model, req: { view: "result", width, height, model, rank } }]));
    const t0 = performance.now();
    const answers = asks.map(({ req }) => (session.mode === "main" ? Promise.resolve().then(() => session.view(req)) : session.view(req)));
    return Promise.all(answers).then((data) => {
      if (seq !== viewSeq) return;
      ctx.putImageData(app.image, 0, 0);
      data.forEach((d, k) => {
        // One outline: [k, x0, y0, x1, y1 (k times)].
        strokeSegments(ctx, d?.outlines ?? new Float32Array(0), { colour: modelColour(asks[k].model), width: 2.5 }, 1);
      });
      window.fineposeViewTimes.result = performance.now() - t0;
    }, (e) => { if (e !== STOPPED && seq === viewSeq) showViewError("result", e); });
  }

  /** The legend of a run of several models: a swatch per model, and what became of it. */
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

  /** A view that cannot be drawn is reported; a running detection goes on. */
  function showViewError(view, e) {
    const message = `The ${view} view could not be drawn: ${e.message ?? e}`;
    if (job) { document.body.dataset.error = message; $("error").textContent = message; $("error").hidden = false; } else setState("error", message);
  }

  /** The photo, and over it (or instead) view `req.view` from its data; the photo alone without data. */
  function paintView(req, data, session) {
    const { view, width, height } = req;
    ctx.putImageData(app.image, 0, 0);
    if (view === "hits") { paintHits(req, data, session); return; }
    if (!data) return; // its stage is not reached yet, or no result yet: the photo alone
    if (view === "hough") {
      strokeSegments(ctx, data.segments, { colour: "#19e3ff", width: 1.5 });
    } else if (view === "candidates" || view === "result") {
      // The reported best detection once finished, the best-scored candidates so far while running.
      const flat = data.outlines;
      let i = 0, rank = 0;
      while (i < flat.length) {
        const k = flat[i++];
        const best = view === "result" || rank === 0;
        const colour = best ? "#ff2bd6" : `rgba(255, 200, 0, ${Math.max(0.25, 0.9 - rank * 0.07)})`;
        strokeSegments(ctx, flat, { colour, width: best ? 2.5 : 1.2 }, i, i + 4 * k);
        i += 4 * k;
        rank++;
      }
    } else if (view === "superpixels" || view === "normals") {
      drawLayer(data.rgba, width, height, view === "normals" ? 0.85 : 1);
    } else if (view === "novel") {
      // Fig. 9: the model turned by the slider, textured from the photo, on a plain background.
      ctx.fillStyle = NOVEL_BACKGROUND;
      ctx.fillRect(0, 0, width, height);
      drawLayer(data.rgba, width, height, 1);
    } else {
      // The edge map, HOG glyphs, distance heat map and LBP codes replace the photo.
      ctx.putImageData(imageData(data.rgba, width, height), 0, 0);
    }
  }

  /** RGBA bytes as ImageData, without a copy. */
  function imageData(rgba, width, height) {
    return new ImageData(new Uint8ClampedArray(rgba.buffer, rgba.byteOffset, rgba.length), width, height);
  }

  /**
   * The detectors' hits: each point's best k (the slider) as squares in the point's colour over the
   * photo, and the panel below the picture: the interest points on the model at an overview pose,
   * and each point's template as a picture. Counts go to window.fineposeHits.
   */
  function paintHits(req, data, session) {
    const model = req.model ?? job?.latest?.progress.model ?? 0;
    if (panel.session !== session || panel.model !== model) {
      panel = { session, model, overview: false, templatesKey: "" };
      ui.hitsTemplates.replaceChildren();
      const m = ui.hitsModel.getContext("2d");
      m.fillStyle = "#222";
      m.fillRect(0, 0, ui.hitsModel.width, ui.hitsModel.height);
    }
    if (!data) return;
    const c = data.hits;
    for (let i = 0; i + 3 < c.length; i += 4) {
      ctx.fillStyle = pointColour(c[i + 2]);
      ctx.fillRect(c[i] - 2, c[i + 1] - 2, 5, 5);
    }
    if (data.overview) {
      const { shade, uv, width: w, height: h } = data.overview;
      const m = ui.hitsModel.getContext("2d");
      m.putImageData(imageData(shade, w, h), 0, 0);
      for (let i = 0; i + 2 < uv.length; i += 3) {
        if (!Number.isFinite(uv[i])) continue;
        m.beginPath();
        m.arc(uv[i], uv[i + 1], 4, 0, 2 * Math.PI);
        m.lineWidth = 2;
        if (uv[i + 2]) { m.fillStyle = pointColour(i / 3); m.fill(); m.strokeStyle = "#111"; m.lineWidth = 1; }
        else m.strokeStyle = pointColour(i / 3);
        m.stroke();
      }
      panel.overview = true;
    }
    if (data.templates) {
      panel.templatesKey = data.templatesKey;
      ui.hitsTemplates.replaceChildren(...data.templates.map(({ point: p, info, picture }) => {
        const side = info.cells * req.cell;
        const canvas = document.createElement("canvas");
        canvas.width = side;
        canvas.height = picture.length / 4 / side;
        canvas.getContext("2d").putImageData(imageData(picture, canvas.width, canvas.height), 0, 0);
        canvas.style.borderColor = pointColour(p);
        const fig = document.createElement("figure");
        fig.dataset.point = String(p);
        fig.title = `point ${p}: template ${info.template} (viewpoint cluster ${info.cluster}), ${info.hits} hits; `
          + `it scores ${info.selfScore.toFixed(1)} background standard deviations on its own patch`;
        const cap = document.createElement("figcaption");
        cap.textContent = String(p);
        fig.append(canvas, cap);
        return fig;
      }));
    }
    window.fineposeHits = { k: req.k, hits: c.length / 4, points: data.points, templates: ui.hitsTemplates.children.length };
  }

  /** The RGBA layer `rgba` (working size) drawn over what is on the canvas. */
  function drawLayer(rgba, width, height, alpha) {
    if (layer.width !== width || layer.height !== height) { layer.width = width; layer.height = height; }
    layerCtx.putImageData(imageData(rgba, width, height), 0, 0);
    ctx.save();
    ctx.globalAlpha = alpha;
    ctx.drawImage(layer, 0, 0);
    ctx.restore();
  }

  /** The score table from the session's `scoreTerms` `s`: a row per term, a diverging bar per detection. */
  function showScores(s) {
    const cols = s.detections;
    if (!cols.length) { ui.scores.hidden = true; return; }
    // One scale for all bars; a single term far larger than the rest (the bias, typically) is clipped
    // at the track's end, marked, so that the others stay readable. The number is always exact.
    const rowMax = s.names.map((_, i) => Math.max(...cols.map((c) => Math.abs(c.terms[i])))).sort((a, b) => b - a);
    const largest = rowMax.length > 1 && rowMax[0] > 2 * rowMax[1] ? rowMax[1] : rowMax[0];
    const scale = Math.max(1e-9, rowMax[0] > largest ? 1.1 * largest : largest);
    const head = document.createElement("tr");
    head.innerHTML = `<th scope="col">term</th>${cols.map((c) => `<th scope="col">#${c.rank + 1}</th>`).join("")}`;
    // Several models: each column names its detection's model.
    cols.forEach((c, k) => { if (c.model) head.children[k + 1].append(` ${shortName(c.model)}`); });
    const rows = s.names.map((name, i) => {
      const tr = document.createElement("tr");
      const th = document.createElement("th");
      th.scope = "row";
      th.textContent = name;
      th.title = `weight ${s.weights[i]}`;
      tr.append(th);
      for (const c of cols) {
        const v = c.terms[i];
        const td = termCell();
        td.dataset.rank = String(c.rank);
        setTermCell(td, v, scale, `${name}: weight ${s.weights[i].toFixed(3)} × feature ${c.features[i].toFixed(3)} = ${v.toFixed(4)}`);
        tr.append(td);
      }
      return tr;
    });
    const total = document.createElement("tr");
    total.className = "total";
    total.innerHTML = `<th scope="row">score</th>${cols.map((c) => `<td data-rank="${c.rank}" data-score="${c.score}"><span>${c.score.toFixed(3)}</span></td>`).join("")}`;
    ui.scoreTable.replaceChildren(head, ...rows, total);
    ui.scores.hidden = false;
  }

  function showResults(json, names) {
    const det = JSON.parse(json);
    const several = names.length > 1;
    ui.results.replaceChildren(...det.detections.map((d, i) => {
      const li = document.createElement("li");
      // The calibrated confidence (P(correct), src/score/confidence.rs) at or above the core's
      // line means "found"; below it the pose is the best guess, and the object may not be there.
      const line = fp.foundConfidence();
      window.fineposeFoundConfidence = line;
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

  // ---- A run: started, stepped (in the worker or here), finished ----

  /**
   * The figures of a run, for tests and the bench (window.fineposeSteps): where the session runs
   * (`mode`), its slices of work (count, budget, the longest and the stage it started in) and the
   * main thread's draw steps — each animation frame's progress drawing and each view drawn from the
   * worker's answer; on the main thread, each frame's slice and drawing together (count, longest,
   * total ms) —, the worker's wasm memory (bytes), how long it took to start (ms), and where its time
   * went (`worker`: setupMs, sliceMs, viewMs, views, wallMs; session-worker.js).
   */
  function runFigures(mode) {
    const s = {
      mode, sliceBudgetMs: mode === "main" ? FRAME_BUDGET_MS : undefined, slices: 0, sliceLongestMs: 0,
      sliceLongestStage: "", draws: 0, drawLongestMs: 0, drawTotalMs: 0, memoryBytes: undefined, workerStartMs: undefined, worker: undefined,
    };
    window.fineposeSteps = s;
    return {
      figures: s,
      slice(ms, stage) { s.slices++; if (ms > s.sliceLongestMs) { s.sliceLongestMs = ms; s.sliceLongestStage = stage; } },
      draw(ms) { s.draws++; s.drawTotalMs += ms; s.drawLongestMs = Math.max(s.drawLongestMs, ms); },
    };
  }

  /** Draws the latest progress and, when due, asks for the stage view again. */
  function drawProgress(j) {
    const { progress: p, stageTimes, candidates, work } = j.latest;
    showProgress(p, stageTimes);
    // Several models: which one, e.g. "model 2 of 3: kallax — scoring: 3 / 32 — ...".
    const which = j.models.length > 1 ? `model ${(p.model ?? 0) + 1} of ${j.models.length}: ${shortName(j.models[p.model ?? 0])} — ` : "";
    status(`${which}${p.stage}: ${p.done} / ${p.total} — ${candidates} candidates${j.note ?? ""}`);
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

  function finish(state, detail) {
    const j = job;
    if (!j) return;
    job = null;
    cancelAnimationFrame(j.frame);
    ui.run.disabled = false;
    ui.cancel.disabled = ui.stop.disabled = true;
    if (state === "done") {
      const det = JSON.parse(detail.result);
      // The per-model views show the best detection's model (the first, with no detection at all).
      const focus = Math.max(0, j.models.indexOf(det.detections[0]?.model));
      lastResult = { session: j.session, json: detail.result, models: j.models, shown: detail.shown ?? [0], focus };
      window.fineposeResult = showResults(detail.result, j.models);
      if (j.latest) showProgress(j.latest.progress, j.latest.stageTimes);
      ui.view.value = "result";
      ui.angle.disabled = false;
      showScores(detail.scores);
      setState("done");
      onResult();
      const several = j.models.length > 1;
      const standIns = several ? detail.standIn : [detail.standIn];
      const standIn = standIns.map((st, i) => (st
        ? ` ${several ? `${j.models[i]}: its` : "The model's"} ${st.modelTriangles.toLocaleString()} triangles were rendered through a stand-in of ${st.triangles.toLocaleString()}` +
          ` (simplified within ${(100 * st.errorRel).toFixed(2)} % of its size; silhouette IoU ≥ ${st.worstIou.toFixed(3)}).`
        : "")).join("");
      app.standIn = several ? standIns : (detail.standIn ?? null);
      const n = window.fineposeResult.detections.length;
      const ms = Math.round(performance.now() - j.started);
      // Several models stopped: which one was stopped and which were skipped.
      const at = j.latest?.progress.model ?? 0;
      const skipped = j.models.slice(at + 1);
      const where = several && window.fineposeResult.stopped
        ? ` (in model ${at + 1} of ${j.models.length}, ${j.models[at]}${skipped.length ? `; skipped: ${skipped.join(", ")}` : ""})`
        : "";
      const of = several ? ` of ${j.models.length} models` : "";
      status(window.fineposeResult.stopped
        ? `Stopped after ${ms} ms${where}: kept the best ${n === 1 ? "detection" : `${n} detections`} verified so far.${standIn}`
        : `Done in ${ms} ms: ${n} detections${of}.${standIn}`);
    } else {
      j.session?.stop();
      if (state === "cancelled") { setState("idle"); status("Cancelled."); } else setState("error", detail);
    }
    drawView();
  }

  /** The main-thread fallback: a slice of work and the drawing, once per animation frame. */
  function mainFrame(j) {
    if (job !== j) return;
    const t0 = performance.now();
    try {
      const stage = j.latest?.progress.stage ?? "image";
      const p = j.session.step(FRAME_BUDGET_MS);
      j.steps.slice(performance.now() - t0, stage);
      j.latest = { progress: p, stageTimes: j.stageTimes(p), candidates: j.session.candidates() };
      drawProgress(j);
      j.steps.draw(performance.now() - t0);
      if (p.modelFinished && !p.finished) j.resetTimes(); // the next model's bars start afresh
      if (p.finished) { finish("done", j.session.result()); return; }
      j.frame = requestAnimationFrame(() => mainFrame(j));
    } catch (e) {
      finish("error", `Detection failed: ${e.message ?? e}`);
    }
  }

  function startOnMain(j, options) {
    j.steps = runFigures("main");
    try {
      j.session = mainSession(fp, app.models.map(({ model, name }) => ({ model, name })), app.photo, options);
    } catch (e) {
      finish("error", `Cannot start: ${e.message ?? e}`);
      return;
    }
    // Wall time per stage for the progress bars: each frame's time to the stage it ended in.
    let marks = {};
    let last = performance.now(), lastStage = "image";
    j.stageTimes = (p) => {
      const now = performance.now();
      marks[lastStage] = (marks[lastStage] ?? 0) + (now - last);
      last = now; lastStage = p.stage;
      return marks;
    };
    j.resetTimes = () => { marks = {}; lastStage = "image"; };
    j.frame = requestAnimationFrame(() => mainFrame(j));
  }

  function startInWorker(j, options, inputs) {
    j.steps = runFigures("worker");
    const mine = (f) => (m) => { if (job === j) f(m); };
    try {
      j.session = workerSession({
        progress: mine((m) => {
          j.latest = m;
          j.steps.slice(m.sliceMs, m.sliceStage);
          Object.assign(j.steps.figures, { memoryBytes: m.memoryBytes, worker: m.work });
          // The drawing waits for the next animation frame; progress that arrives before it is drawn
          // replaces the older.
          if (!j.frame) j.frame = requestAnimationFrame(() => {
            j.frame = 0;
            if (job !== j) return;
            const t0 = performance.now();
            drawProgress(j);
            j.steps.draw(performance.now() - t0);
          });
        }),
        done: mine((m) => finish("done", m)),
        unverified: mine(() => { j.note = UNVERIFIED; status(UNVERIFIED); }),
        error: mine((m) => finish("error", `${m.during === "start" ? "Cannot start" : "Detection failed"}: ${m.message}`)),
        failure: mine((message) => finish("error", `Detection failed: ${message}`)),
      });
    } catch {
      workersFailed = true; // no module workers here
      startOnMain(j, options);
      return;
    }
    j.session.ready.then((ok) => {
      if (job !== j) return; // ended before the worker was up (it was stopped)
      if (!ok) {
        j.session.stop();
        workersFailed = true;
        startOnMain(j, options);
        return;
      }
      Object.assign(j.steps.figures, { workerStartMs: performance.now() - j.started, sliceBudgetMs: j.session.sliceMs });
      j.session.start({ ...inputs, options, scoreColumns: SCORE_COLUMNS });
    });
  }

  /** Drops the last result (its session and its worker with it) and the views of it. */
  function dropResult() {
    const had = !!lastResult;
    lastResult?.session.stop();
    lastResult = null;
    if (had) onResult();
    window.fineposeResult = undefined;
    ui.results.replaceChildren();
    ui.modelSwatches.replaceChildren();
    ui.modelLegend.hidden = true;
    ui.scores.hidden = true;
    ui.scoreTable.replaceChildren();
    ui.angle.disabled = true;
    ui.exportJson.disabled = ui.exportPng.disabled = true;
  }

  /** Starts a detection; `initial` ({R, t, f}, working pixels) seeds it with a pose (the labelling tool). */
  function start({ initial } = {}) {
    if (!app.models.length || !app.photo) return;
    if (job) finish("cancelled");
    dropResult();
    resetBars();
    const focal = ui.useFocal.checked ? (app.focalGiven ?? Number($("s-focal").value)) : undefined;
    const options = { focal, seed: 1, initial };
    const models = app.models.map((m) => m.name);
    job = { session: null, models, started: performance.now(), latest: null, frame: 0, lastDraw: 0, lastDrawnStage: "", viewPending: false };
    ui.run.disabled = true;
    ui.cancel.disabled = ui.stop.disabled = false;
    if (ui.view.value === "pose") ui.view.value = "candidates";
    setState("running");
    if (useWorker && !workersFailed && typeof Worker === "function") {
      startInWorker(job, options, { models: app.models.map(({ bytes, name }) => ({ bytes, name })), photo: app.photoBytes, photoPixels: app.photoPixels });
    } else startOnMain(job, options);
    drawView();
  }

  /** Stop: ends the run keeping the best detections verified so far; before any, says so. */
  function stopKeeping() {
    const j = job;
    if (!j?.session) return;
    if (j.session.mode === "worker") { j.session.keep(); return; }
    let kept;
    try {
      kept = j.session.keep();
    } catch (e) {
      finish("error", `Detection failed: ${e.message ?? e}`);
      return;
    }
    if (kept) finish("done", kept); else { j.note = UNVERIFIED; status(UNVERIFIED); }
  }

  ui.run.addEventListener("click", () => start());
  ui.cancel.addEventListener("click", () => finish("cancelled"));
  ui.stop.addEventListener("click", stopKeeping);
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
   * The finished run for teaching (teach.js): {session, focus (the best detection's model), models
   * (names), json}, or null while running or before any result.
   */
  function teaching() {
    if (job || !lastResult) return null;
    const { session, focus, models, json } = lastResult;
    return { session, focus, models, json };
  }

  return { start, reset, cancel: () => finish("cancelled"), isRunning: () => !!job, teaching };
}
