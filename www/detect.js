// The detection session on the page: Run / Cancel, a slice of work per animation frame, progress
// per stage, the stage views (edges, HOG glyphs, distance transform, Hough lines, superpixels, LBP
// codes, detector hits with their panel — top-k slider, interest points on the model, each point's
// template —, candidate outlines, the result), the result views
// of the paper's Fig. 9 (normals at the pose, a novel view textured from the photo) and the score by
// term. All the vision happens in wasm; this module schedules and draws.

const STAGES = ["image", "model", "detectors", "correspondences", "candidates", "scoring", "refinement"];
// Work per animation frame: 12 ms leaves ~4 ms of a 60 Hz frame for drawing (at 8 ms the page spent
// 2.1-2.4x its compute time waiting for frames: scripts/bench/page.mjs).
const FRAME_BUDGET_MS = 12;
// The stage view is redrawn at most this often during a run (drawing hundreds of candidate outlines
// every frame took frame time from the work).
const VIEW_REDRAW_MS = 100;
// How many detections the score table shows side by side.
const SCORE_COLUMNS = 3;
// The views of the photo's features, drawn by the core (drawFeatureView).
const FEATURE_VIEWS = ["hog", "distance", "hough", "superpixels", "lbp"];
// Pixels per HOG cell in the template pictures of the hits panel.
const TEMPLATE_CELL_PX = 16;

/** The colour of 3D interest point `p`: its hits on the photo, its dot on the model, its template's frame. */
export function pointColour(p) {
  return `hsl(${(p * 47) % 360} 90% 55%)`;
}
// The distance (pixels) at which the heat map is palest.
const DISTANCE_CAP_PX = 40;
// The novel view's background (no photo behind it, as in Fig. 9).
const NOVEL_BACKGROUND = "#1b1f24";

export function setupDetection({ fp, app, $, canvas, ctx, setState, status, redraw }) {
  const ui = {
    run: $("run"), cancel: $("cancel"), view: $("stage-view"), bars: $("stage-bars"),
    results: $("results"), exportJson: $("export-json"), exportPng: $("export-png"), useFocal: $("use-focal"),
    angle: $("novel-angle"), angleOut: $("novel-angle-out"), scores: $("score-breakdown"), scoreTable: $("score-table"),
    lbpLegend: $("lbp-legend"), lbpSwatches: $("lbp-swatches"),
    hitsPanel: $("hits-panel"), hitsK: $("hits-k"), hitsKOut: $("hits-k-out"), hitsModel: $("hits-model"), hitsTemplates: $("hits-templates"),
  };
  // What the hits panel shows, so that it is drawn once per detector and stage (not every redraw).
  let panel = { detector: null, overview: false, templatesKey: "" };
  // An off-screen canvas for the RGBA layers the core draws (normals, novel view), composited over the photo.
  const layer = document.createElement("canvas");
  const layerCtx = layer.getContext("2d");
  // The last time (ms) each result view took to compute and draw, for tests and curious users.
  window.fineposeViewTimes = {};
  let job = null; // {detector, started, stageTimes, frame, cancelled}
  let lastResult = null;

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
      bar.value = i < k || p.finished ? 1 : i === k ? (p.total ? p.done / p.total : 0) : 0;
      $(`t-${s}`).value = times[s] ? `${Math.round(times[s])} ms` : "";
    });
  }

  function drawView() {
    const view = ui.view.value;
    const d = job?.detector ?? lastResult?.detector;
    ui.hitsPanel.hidden = view !== "hits" || !d || !app.photo;
    ui.lbpLegend.hidden = view !== "lbp" || !d || !app.photo;
    if (!app.photo || !app.image) return;
    if (view === "pose" || !job && !lastResult) { redraw(); return; }
    ctx.putImageData(app.image, 0, 0);
    if (!d) return;
    const { width, height } = app.photo;
    if (view === "edges") {
      const e = d.edgeMap();
      if (e) {
        const img = ctx.createImageData(width, height);
        for (let i = 0; i < e.length; i++) {
          const v = e[i] ? 255 : 0;
          img.data[4 * i] = v; img.data[4 * i + 1] = v; img.data[4 * i + 2] = v; img.data[4 * i + 3] = 255;
        }
        ctx.putImageData(img, 0, 0);
      }
    } else if (FEATURE_VIEWS.includes(view)) {
      drawFeatureView(d, view, width, height);
    } else if (view === "normals" || view === "novel") {
      drawResultView(d, view, width, height);
    } else if (view === "hits") {
      drawHits(d);
    } else {
      // Candidates (the best brighter) or the result: the reported best detection once finished, the
      // best-scored candidate so far while running.
      const best = view === "result" ? d.detectionOutline(app.model, 0) : null;
      const flat = best ? [best.length / 4, ...best] : d.candidateOutlines(app.model, view === "result" ? 1 : 12);
      let i = 0, rank = 0;
      while (i < flat.length) {
        const k = flat[i++];
        ctx.strokeStyle = view === "result" || rank === 0 ? "#ff2bd6" : `rgba(255, 200, 0, ${Math.max(0.25, 0.9 - rank * 0.07)})`;
        ctx.lineWidth = view === "result" || rank === 0 ? 2.5 : 1.2;
        ctx.beginPath();
        for (let j = 0; j < k; j++, i += 4) { ctx.moveTo(flat[i], flat[i + 1]); ctx.lineTo(flat[i + 2], flat[i + 3]); }
        ctx.stroke();
        rank++;
      }
    }
  }

  /**
   * The photo's features as the core draws them: HOG glyphs and the distance heat map replace the
   * photo, superpixel boundaries and Hough segments go over it. Each is drawn once its stage is done
   * (the photo alone before); its time is kept in window.fineposeViewTimes.
   */
  function drawFeatureView(d, view, width, height) {
    const t0 = performance.now();
    if (view === "hough") {
      const seg = d.houghSegments();
      if (!seg) return;
      ctx.strokeStyle = "#19e3ff";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      for (let i = 0; i + 3 < seg.length; i += 4) { ctx.moveTo(seg[i], seg[i + 1]); ctx.lineTo(seg[i + 2], seg[i + 3]); }
      ctx.stroke();
    } else {
      const rgba = view === "hog" ? d.hogGlyphs() : view === "distance" ? d.distanceMap(DISTANCE_CAP_PX)
        : view === "lbp" ? d.lbpMap() : d.superpixelBoundaries(255, 230, 0, 255);
      if (!rgba) return;
      if (view === "superpixels") drawLayer(rgba, width, height, 1);
      else ctx.putImageData(new ImageData(new Uint8ClampedArray(rgba), width, height), 0, 0);
    }
    window.fineposeViewTimes[view] = performance.now() - t0;
  }

  /**
   * The detectors' hits: each point's best k (the slider) as squares in the point's colour over the
   * photo, and the panel below the picture: the interest points on the model at an overview pose,
   * and each point's template as a picture. Times and counts go to window.fineposeViewTimes.hits
   * and window.fineposeHits.
   */
  function drawHits(d) {
    const t0 = performance.now();
    const k = Number(ui.hitsK.value);
    const c = d.hitsPerPoint(k);
    for (let i = 0; i + 3 < c.length; i += 4) {
      ctx.fillStyle = pointColour(c[i + 2]);
      ctx.fillRect(c[i] - 2, c[i + 1] - 2, 5, 5);
    }
    drawHitsPanel(d);
    window.fineposeHits = { k, hits: c.length / 4, points: d.pointCount(), templates: ui.hitsTemplates.children.length };
    window.fineposeViewTimes.hits = performance.now() - t0;
  }

  function drawHitsPanel(d) {
    if (panel.detector !== d) {
      panel = { detector: d, overview: false, templatesKey: "" };
      ui.hitsTemplates.replaceChildren();
      const m = ui.hitsModel.getContext("2d");
      m.fillStyle = "#222";
      m.fillRect(0, 0, ui.hitsModel.width, ui.hitsModel.height);
    }
    const n = d.pointCount();
    if (!panel.overview && n > 0) {
      const { width: w, height: h } = ui.hitsModel;
      const m = ui.hitsModel.getContext("2d");
      m.putImageData(new ImageData(new Uint8ClampedArray(d.overviewShade(w, h)), w, h), 0, 0);
      const uv = d.overviewPoints(w, h);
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
    // Each point's template: there once the detectors are trained, its cluster final once the
    // correspondences are (the number of hits says which).
    const hits = d.correspondences().length;
    const key = `${n}:${hits}:${d.templateInfo(0) ? 1 : 0}`;
    if (n > 0 && key !== panel.templatesKey) {
      panel.templatesKey = key;
      const figures = [];
      for (let p = 0; p < n; p++) {
        const info = d.templateInfo(p);
        const rgba = info && d.templatePicture(p, TEMPLATE_CELL_PX);
        if (!rgba) continue;
        const side = info.cells * TEMPLATE_CELL_PX;
        const canvas = document.createElement("canvas");
        canvas.width = side;
        canvas.height = rgba.length / 4 / side;
        canvas.getContext("2d").putImageData(new ImageData(new Uint8ClampedArray(rgba), canvas.width, canvas.height), 0, 0);
        canvas.style.borderColor = pointColour(p);
        const fig = document.createElement("figure");
        fig.dataset.point = String(p);
        fig.title = `point ${p}: template ${info.template} (viewpoint cluster ${info.cluster}), ${info.hits} hits; `
          + `it scores ${info.selfScore.toFixed(1)} background standard deviations on its own patch`;
        const cap = document.createElement("figcaption");
        cap.textContent = String(p);
        fig.append(canvas, cap);
        figures.push(fig);
      }
      ui.hitsTemplates.replaceChildren(...figures);
    }
  }

  /** The RGBA layer `rgba` (working size) drawn over what is on the canvas. */
  function drawLayer(rgba, width, height, alpha) {
    if (layer.width !== width || layer.height !== height) { layer.width = width; layer.height = height; }
    layerCtx.putImageData(new ImageData(new Uint8ClampedArray(rgba), width, height), 0, 0);
    ctx.save();
    ctx.globalAlpha = alpha;
    ctx.drawImage(layer, 0, 0);
    ctx.restore();
  }

  /** Fig. 9: the normals of the best detection over the photo, or its novel view on a plain background. */
  function drawResultView(d, view, width, height) {
    const t0 = performance.now();
    const rgba = view === "normals" ? d.normalMap(0) : d.novelView(0, Number(ui.angle.value));
    if (!rgba) return; // no result yet: the photo alone
    if (view === "novel") { ctx.fillStyle = NOVEL_BACKGROUND; ctx.fillRect(0, 0, width, height); }
    drawLayer(rgba, width, height, view === "normals" ? 0.85 : 1);
    window.fineposeViewTimes[view] = performance.now() - t0;
  }

  /** The score table: a row per term, a diverging bar per detection (the top SCORE_COLUMNS). */
  function showScores(d) {
    const s = d.scoreTerms(SCORE_COLUMNS);
    const cols = s.detections;
    if (!cols.length) { ui.scores.hidden = true; return; }
    // One scale for all bars; a single term far larger than the rest (the bias, typically) is clipped
    // at the track's end, marked, so that the others stay readable. The number is always exact.
    const rowMax = s.names.map((_, i) => Math.max(...cols.map((c) => Math.abs(c.terms[i])))).sort((a, b) => b - a);
    const largest = rowMax.length > 1 && rowMax[0] > 2 * rowMax[1] ? rowMax[1] : rowMax[0];
    const scale = Math.max(1e-9, rowMax[0] > largest ? 1.1 * largest : largest);
    const fmt = (v) => (v >= 0 ? "+" : "−") + Math.abs(v).toFixed(2);
    const head = document.createElement("tr");
    head.innerHTML = `<th scope="col">term</th>${cols.map((c) => `<th scope="col">#${c.rank + 1}</th>`).join("")}`;
    const rows = s.names.map((name, i) => {
      const tr = document.createElement("tr");
      const th = document.createElement("th");
      th.scope = "row";
      th.textContent = name;
      th.title = `weight ${s.weights[i]}`;
      tr.append(th);
      for (const c of cols) {
        const v = c.terms[i];
        const td = document.createElement("td");
        td.className = "term";
        td.dataset.rank = String(c.rank);
        td.dataset.term = String(v);
        td.title = `${name}: weight ${s.weights[i].toFixed(3)} × feature ${c.features[i].toFixed(3)} = ${v.toFixed(4)}`;
        const num = document.createElement("span");
        num.className = "num";
        num.textContent = fmt(v);
        const track = document.createElement("span");
        track.className = "track";
        const bar = document.createElement("span");
        const clipped = Math.abs(v) > scale;
        bar.className = `bar ${v >= 0 ? "pos" : "neg"}${clipped ? " clipped" : ""}`;
        bar.style.width = `${(50 * Math.min(Math.abs(v), scale)) / scale}%`;
        track.append(bar);
        const cell = document.createElement("div");
        cell.className = "cell";
        cell.append(num, track);
        td.append(cell);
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

  function showResults(json) {
    const det = JSON.parse(json);
    ui.results.replaceChildren(...det.detections.map((d, i) => {
      const li = document.createElement("li");
      li.textContent = `#${i + 1} score ${d.score.toFixed(3)}, f ${d.f.toFixed(0)} px, box [${d.bbox.map((v) => v.toFixed(0)).join(", ")}]`;
      return li;
    }));
    ui.exportJson.disabled = ui.exportPng.disabled = false;
    return det;
  }

  /** Frees a detector; after a panic inside wasm its handle may stay borrowed and refuse. */
  function release(detector) {
    try { detector?.free(); } catch { /* already unusable: dropped with the page's reference */ }
  }

  function finish(state, message) {
    if (job) cancelAnimationFrame(job.frame);
    ui.run.disabled = false;
    ui.cancel.disabled = true;
    if (state === "done") {
      lastResult = { detector: job.detector, json: job.detector.result() };
      window.fineposeResult = showResults(lastResult.json);
      ui.view.value = "result";
      ui.angle.disabled = false;
      showScores(job.detector);
      setState("done");
      status(`Done in ${Math.round(performance.now() - job.started)} ms: ${window.fineposeResult.detections.length} detections.`);
    } else if (state === "cancelled") {
      release(job.detector);
      setState("idle");
      status("Cancelled.");
    } else {
      release(job.detector);
      setState("error", message);
    }
    job = null;
    drawView();
  }

  function frame() {
    if (!job || job.cancelled) return;
    try {
      const t0 = performance.now();
      const p = job.detector.step(FRAME_BUDGET_MS);
      const ms = performance.now() - t0;
      const steps = window.fineposeSteps;
      steps.count++;
      if (ms > steps.longestMs) { steps.longestMs = ms; steps.longestStage = p.stage; }
      showProgress(p, job.stageTimes(p));
      status(`${p.stage}: ${p.done} / ${p.total} — ${job.detector.candidateCount()} candidates`);
      const now = performance.now();
      if (ui.view.value !== "pose" && (p.finished || p.stage !== job.lastDrawnStage || now - (job.lastDraw ?? 0) >= VIEW_REDRAW_MS)) {
        drawView();
        job.lastDraw = now;
        job.lastDrawnStage = p.stage;
      }
      if (p.finished) { finish("done"); return; }
      job.frame = requestAnimationFrame(frame);
    } catch (e) {
      finish("error", `Detection failed: ${e.message ?? e}`);
    }
  }

  /** Starts a detection; `initial` ({R, t, f}, working pixels) seeds it with a pose (the labelling tool). */
  function start({ initial } = {}) {
    if (!app.model || !app.photo) return;
    if (job) finish("cancelled");
    release(lastResult?.detector);
    lastResult = null;
    window.fineposeResult = undefined;
    resetBars();
    ui.results.replaceChildren();
    ui.scores.hidden = true;
    ui.scoreTable.replaceChildren();
    ui.angle.disabled = true;
    ui.exportJson.disabled = ui.exportPng.disabled = true;
    const focal = ui.useFocal.checked ? Number($("s-focal").value) : undefined;
    let detector;
    try {
      detector = new fp.Detector(app.model, app.photo, { focal, seed: 1, initial });
    } catch (e) {
      setState("error", `Cannot start: ${e.message ?? e}`);
      return;
    }
    const started = performance.now();
    // Each frame's step: how many, and the longest (ms, and the stage it ended in), for tests.
    window.fineposeSteps = { budgetMs: FRAME_BUDGET_MS, count: 0, longestMs: 0, longestStage: "" };
    const marks = {};
    let last = started, lastStage = "image";
    job = {
      detector, started, frame: 0, cancelled: false,
      stageTimes(p) {
        const now = performance.now();
        marks[lastStage] = (marks[lastStage] ?? 0) + (now - last);
        last = now; lastStage = p.stage;
        return marks;
      },
    };
    ui.run.disabled = true;
    ui.cancel.disabled = false;
    if (ui.view.value === "pose") ui.view.value = "candidates";
    setState("running");
    job.frame = requestAnimationFrame(frame);
  }

  function download(name, blob) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }

  ui.run.addEventListener("click", start);
  ui.cancel.addEventListener("click", () => { if (job) { job.cancelled = true; finish("cancelled"); } });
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
    if (job) finish("cancelled");
    if (!lastResult) return;
    release(lastResult.detector);
    lastResult = null;
    window.fineposeResult = undefined;
    ui.results.replaceChildren();
    ui.scores.hidden = true;
    ui.scoreTable.replaceChildren();
    ui.angle.disabled = true;
    ui.exportJson.disabled = ui.exportPng.disabled = true;
    ui.view.value = "pose";
    ui.hitsPanel.hidden = ui.lbpLegend.hidden = true;
  }

  return { start, reset, cancel: () => job && finish("cancelled"), isRunning: () => !!job };
}
