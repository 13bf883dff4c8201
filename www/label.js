// @ts-check
// The labelling tool (the paper's Fig. 4): the model on the left (drag to orbit, right- or
// shift-drag to pan, wheel to zoom, click to pick a 3D point), the photo on the right (click to
// place the matching 2D point, drag a point to move it, wheel to zoom, right-drag to pan). From 4
// pairs (known focal length) or 5 the core fits the pose and the outline is drawn at once; every
// change refits. Picking, fitting, projecting and the file format are the core's (wasm); this module
// keeps the pairs, the undo history and the two views, and draws.

import { download } from "./draw.js";
import { hooks } from "./hooks.js";
import { byId } from "./dom.js";
import { errorText } from "./errors.js";
import { imageData } from "./paint.js";

/**
 * @typedef {object} Pair  A labelled pair: the model point (metres, model frame) and the photo point
 *   (working pixels), either missing while the pair is being placed.
 * @property {number[] | null} model  [X, Y, Z]
 * @property {number[] | null} pixel  [u, v]
 */

const MV = { width: 640, height: 480, focal: 700 }; // the model view's camera (its own, not the photo's)
const MARKER_PX = 9; // how near (canvas pixels) a press must be to grab a 2D point
const DRAG_PX = 3; // movement below this is a click

const colour = (/** @type {number} */ i) => `hsl(${(i * 137.508) % 360} 85% 55%)`;
/** @param {Pair[]} pairs @returns {Pair[]} */
const clone = (pairs) => pairs.map((p) => ({ model: p.model && [...p.model], pixel: p.pixel && [...p.pixel] }));
const complete = (/** @type {Pair} */ p) => p.model && p.pixel;
/** A complete pair's model point then its pixel, `[X, Y, Z, u, v]`. @param {Pair} p */
const flatPair = (p) => [...(p.model ?? []), ...(p.pixel ?? [])];

/**
 * @typedef {object} LabelState  The tool's state.
 * @property {boolean} active
 * @property {import("finepose").Labeller | null} labeller  for the model `forModel`
 * @property {import("finepose").Model | null} forModel
 * @property {import("finepose").Photo | null} forPhoto
 * @property {HTMLCanvasElement | null} photoCanvas  the photo `forPhoto`, to draw zoomed
 * @property {Float64Array} [interest]  the model's interest points, [X, Y, Z, ...]
 * @property {Pair[]} pairs
 * @property {Pair[][]} history  undo
 * @property {Pair[][]} future  redo
 * @property {number} selected  the selected pair, -1: none
 * @property {import("finepose").PoseFit | null} fit
 * @property {(number | null)[]} residuals  per pair, px (null: not fitted)
 * @property {Float32Array | null} outline  the fitted pose's
 * @property {Float32Array | null} reference  an imported file's pose's outline (dashed)
 * @property {string} message
 * @property {{azimuth: number, elevation: number, distance: number, x: number, y: number}} view  the model view's orbit
 * @property {{s: number, ox: number, oy: number}} zoom  the photo view's scale and offset
 * @property {number[]} refitMs
 * @property {number[]} updateMs
 * @property {string | null} exported  the last exported file
 * @property {number} frame  the animation frame asked for, 0: none
 */

/**
 * Builds the labelling tool. `onRefine(pose)` starts a detection from the fitted pose.
 * @param {{fp: typeof import("finepose"), app: import("./main.js").App, onRefine?: (pose: import("finepose").Pose) => void}} page
 */
export function setupLabel({ fp, app, onRefine }) {
  const button = (/** @type {string} */ id) => byId(id, HTMLButtonElement);
  const input = (/** @type {string} */ id) => byId(id, HTMLInputElement);
  const ui = {
    split: byId("label-split", HTMLElement), model: byId("label-model", HTMLCanvasElement), photo: byId("label-photo", HTMLCanvasElement),
    status: byId("label-status", HTMLElement), pairs: byId("label-pairs", HTMLElement),
    focalKnown: input("label-focal-known"), focal: input("label-focal"), snap: input("label-snap"),
    undo: button("label-undo"), redo: button("label-redo"), del: button("label-delete"), clear: button("label-clear"),
    exportJson: button("label-export"), importFile: input("label-import"), refine: button("label-refine"),
  };
  const mctx = /** @type {CanvasRenderingContext2D} */ (ui.model.getContext("2d"));
  const pctx = /** @type {CanvasRenderingContext2D} */ (ui.photo.getContext("2d"));
  /** @type {LabelState} */
  const L = {
    active: false, labeller: null, forModel: null, forPhoto: null, photoCanvas: null,
    pairs: [], history: [], future: [], selected: -1,
    fit: null, residuals: [], outline: null, reference: null, message: "",
    view: { azimuth: 30, elevation: 20, distance: 3, x: MV.width / 2, y: MV.height / 2 },
    zoom: { s: 1, ox: 0, oy: 0 },
    refitMs: [], updateMs: [], exported: null, frame: 0,
  };
  ui.model.width = MV.width; ui.model.height = MV.height;

  // ---- state ----

  /**
   * The model and photo the tool works on (and the page's outline renderer); throws before the
   * page has them (the tool's callers run after it has).
   */
  function inputs() {
    const { model, photo, viewer } = app;
    if (!model || !photo || !viewer) throw new Error("the labelling tool has no model and photo yet");
    return { model, photo, viewer };
  }

  /** The tool's Labeller (for the model it was reset to); throws before reset(). */
  function labeller() {
    if (!L.labeller) throw new Error("the labelling tool has no model yet");
    return L.labeller;
  }

  function modelViewPose() {
    return fp.poseFromOrbit(inputs().model, { ...L.view, roll: 0, focal: MV.focal, width: MV.width, height: MV.height });
  }

  function resetModelView() {
    const size = inputs().model.info().size;
    const diag = Math.hypot(...size);
    L.view = { azimuth: 30, elevation: 20, distance: (diag * MV.focal) / (0.8 * MV.height), x: MV.width / 2, y: MV.height / 2 };
  }

  function resetZoom() { L.zoom = { s: 1, ox: 0, oy: 0 }; }

  /** Called whenever the model or the photo changes: new snap targets, no pairs. */
  function reset() {
    const { model, photo, image } = app;
    if (!model || !photo) return;
    if (L.forModel !== model) {
      L.labeller?.free();
      L.labeller = new fp.Labeller(model);
      L.interest = L.labeller.interestPoints();
      L.forModel = model;
      resetModelView();
    }
    if (L.forPhoto !== photo) {
      const c = document.createElement("canvas");
      c.width = photo.width; c.height = photo.height;
      /** @type {CanvasRenderingContext2D} */ (c.getContext("2d")).putImageData(/** @type {ImageData} the photo's, made with it */ (image), 0, 0);
      L.photoCanvas = c;
      L.forPhoto = photo;
      ui.photo.width = photo.width; ui.photo.height = photo.height;
      resetZoom();
    }
    if (!ui.focal.value) ui.focal.value = byId("s-focal", HTMLInputElement).value;
    L.pairs = []; L.history = []; L.future = []; L.selected = -1; L.reference = null;
    changed();
  }

  /** @param {() => void} mutate  changes the pairs, as one step of the undo history */
  function commit(mutate) {
    L.history.push(clone(L.pairs));
    L.future = [];
    mutate();
    changed();
  }

  function undo() {
    if (!L.history.length) return;
    L.future.push(clone(L.pairs));
    L.pairs = /** @type {Pair[]} */ (L.history.pop());
    L.selected = Math.min(L.selected, L.pairs.length - 1);
    changed();
  }

  function redo() {
    if (!L.future.length) return;
    L.history.push(clone(L.pairs));
    L.pairs = /** @type {Pair[]} */ (L.future.pop());
    changed();
  }

  /** @param {number} i */
  function removePair(i) {
    if (i < 0 || i >= L.pairs.length) return;
    commit(() => { L.pairs.splice(i, 1); L.selected = -1; });
  }

  /** The focal length the fit uses (working pixels), or undefined to estimate it. */
  function knownFocal() {
    const f = Number(ui.focal.value);
    return ui.focalKnown.checked && f > 0 ? f * inputs().photo.scale : undefined;
  }

  /** The pairs that `keep` keeps, each with its index. @param {(p: Pair) => unknown} keep */
  const indexed = (keep) => L.pairs.map((p, i) => /** @type {[Pair, number]} */ ([p, i])).filter(([p]) => keep(p));

  function refit() {
    const done = indexed(complete);
    const focal = knownFocal();
    const need = focal ? 4 : 5;
    L.residuals = L.pairs.map(() => null);
    if (done.length < need) {
      L.fit = null; L.outline = null;
      L.message = `${done.length} complete pair${done.length === 1 ? "" : "s"}: place ${need - done.length} more to fit the pose (${focal ? "known" : "unknown"} focal length).`;
      return;
    }
    const flat = new Float64Array(done.flatMap(([p]) => flatPair(p)));
    const t0 = performance.now();
    try {
      const { model, photo, viewer } = inputs();
      const fit = fp.fitPose(flat, photo.width, photo.height, focal);
      L.outline = viewer.outline(model, fit, photo.width, photo.height);
      L.fit = fit;
      done.forEach(([, i], k) => { L.residuals[i] = fit.residuals[k]; });
      const ms = performance.now() - t0;
      L.refitMs.push(ms);
      L.message = `Fit on ${done.length} pairs: RMS ${fit.rms.toFixed(2)} px, f ${(fit.f / photo.scale).toFixed(0)} px${focal ? " (given)" : ""}; ${ms.toFixed(1)} ms.`;
    } catch (e) {
      L.fit = null; L.outline = null;
      L.message = `No pose yet: ${errorText(e)}`;
    }
  }

  function changed() {
    const t0 = performance.now();
    refit();
    draw();
    showPairs();
    L.updateMs.push(performance.now() - t0);
    publish();
  }

  function publish() {
    hooks.label = {
      pairs: clone(L.pairs), selected: L.selected, fit: L.fit, residuals: [...L.residuals], message: L.message,
      modelView: L.forModel ? { pose: modelViewPose(), width: MV.width, height: MV.height } : null,
      photoView: { ...L.zoom, width: ui.photo.width, height: ui.photo.height },
      interest: L.interest ? Array.from(L.interest) : [], outline: L.outline ? Array.from(L.outline) : null,
      refitMs: [...L.refitMs], updateMs: [...L.updateMs], exported: L.exported,
    };
  }

  // ---- adding points ----

  const samePoint = (/** @type {number[]} */ a, /** @type {number[]} */ b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) < 1e-9;

  /** @param {number} x @param {number} y @param {boolean} snap */
  function pickAt(x, y, snap) {
    const p = labeller().pick(inputs().model, x, y, snap);
    if (!p) { L.message = "Nothing of the model under the cursor."; showStatus(); return; }
    const existing = L.pairs.findIndex((q) => q.model && samePoint(q.model, p.point));
    if (existing >= 0) { select(existing); return; }
    commit(() => {
      // Fill the pair that waits for its model point, else replace a pending model point, else a new pair.
      let i = L.pairs.findIndex((q) => q.pixel && !q.model);
      if (i < 0 && L.pairs.length && !L.pairs[L.pairs.length - 1].pixel) i = L.pairs.length - 1;
      if (i < 0) { L.pairs.push({ model: p.point, pixel: null }); i = L.pairs.length - 1; } else L.pairs[i].model = p.point;
      L.selected = i;
    });
  }

  /** @param {number} u @param {number} v */
  function placePixel(u, v) {
    commit(() => {
      let i = L.pairs.findIndex((q) => q.model && !q.pixel);
      if (i < 0 && L.pairs.length && !L.pairs[L.pairs.length - 1].model) i = L.pairs.length - 1;
      if (i < 0) { L.pairs.push({ model: null, pixel: [u, v] }); i = L.pairs.length - 1; } else L.pairs[i].pixel = [u, v];
      L.selected = i;
    });
  }

  /** @param {number} i */
  function select(i) {
    L.selected = i;
    draw(); showPairs(); publish();
  }

  // ---- drawing ----

  function draw() {
    if (!L.active || !L.forModel || !L.forPhoto) return;
    drawModel();
    drawPhoto();
  }

  /**
   * Pair `i`'s marker at (x, y): filled when the pair is complete, its number beside it.
   * @param {CanvasRenderingContext2D} ctx @param {number} x @param {number} y @param {number} i @param {boolean} filled
   */
  function marker(ctx, x, y, i, filled) {
    ctx.beginPath();
    ctx.arc(x, y, 6, 0, 2 * Math.PI);
    ctx.fillStyle = filled ? colour(i) : "rgba(0,0,0,0.35)";
    ctx.strokeStyle = i === L.selected ? "#fff" : colour(i);
    ctx.lineWidth = i === L.selected ? 3 : 2;
    ctx.fill(); ctx.stroke();
    ctx.font = "bold 13px system-ui, sans-serif";
    ctx.lineWidth = 3; ctx.strokeStyle = "#000"; ctx.fillStyle = "#fff";
    ctx.strokeText(String(i + 1), x + 8, y - 8); ctx.fillText(String(i + 1), x + 8, y - 8);
  }

  function drawModel() {
    const pose = modelViewPose();
    const rgba = labeller().shade(inputs().model, pose, MV.width, MV.height);
    mctx.putImageData(imageData(rgba, MV.width, MV.height), 0, 0);
    const snapUv = fp.projectPoints(pose, MV.width, MV.height, L.interest ?? new Float64Array(0));
    mctx.fillStyle = "rgba(255, 200, 0, 0.8)";
    for (let k = 0; k + 1 < snapUv.length; k += 2) mctx.fillRect(snapUv[k] - 1.5, snapUv[k + 1] - 1.5, 3, 3);
    const idx = indexed((p) => p.model);
    const uv = fp.projectPoints(pose, MV.width, MV.height, new Float64Array(idx.flatMap(([p]) => p.model ?? [])));
    idx.forEach(([p, i], k) => { if (Number.isFinite(uv[2 * k])) marker(mctx, uv[2 * k], uv[2 * k + 1], i, !!p.pixel); });
  }

  /** @param {number} u @param {number} v @returns {[number, number]} */
  const toScreen = (u, v) => [(u - L.zoom.ox) * L.zoom.s, (v - L.zoom.oy) * L.zoom.s];
  /** @param {number} x @param {number} y @returns {[number, number]} */
  const toImage = (x, y) => [x / L.zoom.s + L.zoom.ox, y / L.zoom.s + L.zoom.oy];

  /**
   * Strokes segments given in photo pixels on the zoomed photo view (widths in screen pixels).
   * @param {CanvasRenderingContext2D} ctx @param {ArrayLike<number>} seg @param {string} style @param {number} width @param {number[]} [dash]
   */
  function strokeSegments(ctx, seg, style, width, dash = []) {
    ctx.save();
    ctx.setTransform(L.zoom.s, 0, 0, L.zoom.s, -L.zoom.ox * L.zoom.s, -L.zoom.oy * L.zoom.s);
    ctx.strokeStyle = style; ctx.lineWidth = width / L.zoom.s; ctx.lineCap = "round"; ctx.setLineDash(dash.map((d) => d / L.zoom.s));
    ctx.beginPath();
    for (let i = 0; i + 3 < seg.length; i += 4) { ctx.moveTo(seg[i], seg[i + 1]); ctx.lineTo(seg[i + 2], seg[i + 3]); }
    ctx.stroke();
    ctx.restore();
  }

  function drawPhoto() {
    const { s, ox, oy } = L.zoom;
    pctx.save();
    pctx.fillStyle = "#222"; pctx.fillRect(0, 0, ui.photo.width, ui.photo.height);
    pctx.imageSmoothingEnabled = s < 3;
    pctx.setTransform(s, 0, 0, s, -ox * s, -oy * s);
    if (L.photoCanvas) pctx.drawImage(L.photoCanvas, 0, 0);
    pctx.restore();
    if (L.reference) strokeSegments(pctx, L.reference, "rgba(255,255,255,0.7)", 1.2, [5, 4]);
    if (L.outline) strokeSegments(pctx, L.outline, "#00e5ff", Math.max(1.5, ui.photo.width / 400));
    // Each pair: the clicked point, and a line to where the fitted pose projects its 3D point.
    const idx = indexed((p) => p.pixel);
    const { photo } = inputs();
    const proj = L.fit ? fp.projectPoints(L.fit, photo.width, photo.height, new Float64Array(idx.flatMap(([p]) => p.model ?? [NaN, NaN, NaN]))) : null;
    idx.forEach(([p, i], k) => {
      const pixel = /** @type {number[]} kept for its pixel */ (p.pixel);
      const [x, y] = toScreen(pixel[0], pixel[1]);
      if (proj && Number.isFinite(proj[2 * k])) {
        const [px, py] = toScreen(proj[2 * k], proj[2 * k + 1]);
        pctx.strokeStyle = "#ff2bd6"; pctx.lineWidth = 2;
        pctx.beginPath(); pctx.moveTo(x, y); pctx.lineTo(px, py); pctx.stroke();
      }
      marker(pctx, x, y, i, !!p.model);
    });
  }

  function showStatus() { ui.status.textContent = L.message; }

  function showPairs() {
    showStatus();
    ui.pairs.replaceChildren(...L.pairs.map((p, i) => {
      const li = document.createElement("li");
      li.className = i === L.selected ? "selected" : "";
      const r = L.residuals[i];
      const what = !p.model ? "photo only — pick its model point" : !p.pixel ? "model only — click it in the photo" : r == null ? "not fitted" : `${r.toFixed(2)} px`;
      li.innerHTML = `<span class="swatch" style="background:${colour(i)}"></span><span>#${i + 1}</span><span class="residual">${what}</span><button type="button" title="Delete pair ${i + 1}" aria-label="Delete pair ${i + 1}">×</button>`;
      li.addEventListener("click", (e) => { if (e.target instanceof Element && e.target.tagName === "BUTTON") removePair(i); else select(i); });
      return li;
    }));
    ui.undo.disabled = !L.history.length;
    ui.redo.disabled = !L.future.length;
    ui.del.disabled = L.selected < 0;
    ui.exportJson.disabled = !L.fit;
    ui.refine.disabled = !L.fit || !onRefine;
  }

  function schedule() {
    if (L.frame) return;
    L.frame = requestAnimationFrame(() => { L.frame = 0; draw(); publish(); });
  }

  // ---- input ----

  /** The canvas pixel under a pointer. @param {HTMLCanvasElement} canvas @param {MouseEvent} e @returns {[number, number]} */
  function canvasXY(canvas, e) {
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * (canvas.width / r.width), (e.clientY - r.top) * (canvas.height / r.height)];
  }

  /**
   * The press in progress: on the model view (an orbit, a pan or a click) or on the photo view (a
   * point dragged, a pan or a click), where it started and what the view was then.
   * @type {{on: "model", x: number, y: number, pan: boolean, moved: boolean, view: LabelState["view"]}
   *   | {on: "photo", x: number, y: number, pan: boolean, hit: number, moved: boolean, zoom: LabelState["zoom"], before: Pair[]}
   *   | null}
   */
  let press = null;
  ui.model.addEventListener("contextmenu", (e) => e.preventDefault());
  ui.photo.addEventListener("contextmenu", (e) => e.preventDefault());

  ui.model.addEventListener("pointerdown", (e) => {
    if (!L.forModel) return;
    ui.model.setPointerCapture(e.pointerId);
    const [x, y] = canvasXY(ui.model, e);
    press = { on: "model", x, y, pan: e.button !== 0 || e.shiftKey, moved: false, view: { ...L.view } };
  });
  ui.model.addEventListener("pointermove", (e) => {
    if (press?.on !== "model") return;
    const [x, y] = canvasXY(ui.model, e);
    const [dx, dy] = [x - press.x, y - press.y];
    if (!press.moved && Math.hypot(dx, dy) < DRAG_PX) return;
    press.moved = true;
    if (press.pan) { L.view.x = press.view.x + dx; L.view.y = press.view.y + dy; }
    else {
      L.view.azimuth = ((press.view.azimuth - dx * 0.4 + 540) % 360) - 180;
      L.view.elevation = Math.max(-89, Math.min(89, press.view.elevation + dy * 0.4));
    }
    schedule();
  });
  ui.model.addEventListener("pointerup", (e) => {
    if (press?.on !== "model") return;
    const p = press; press = null;
    if (!p.moved && e.button === 0 && !p.pan) pickAt(p.x, p.y, ui.snap.checked && !e.altKey);
  });
  ui.model.addEventListener("wheel", (e) => {
    e.preventDefault();
    L.view.distance *= Math.exp(e.deltaY * 0.0015);
    schedule();
  }, { passive: false });

  /** @param {number} x @param {number} y */
  function nearestMarker(x, y) {
    let best = -1, bd = MARKER_PX;
    L.pairs.forEach((p, i) => {
      if (!p.pixel) return;
      const [sx, sy] = toScreen(p.pixel[0], p.pixel[1]);
      const d = Math.hypot(sx - x, sy - y);
      if (d <= bd) { best = i; bd = d; }
    });
    return best;
  }

  ui.photo.addEventListener("pointerdown", (e) => {
    if (!L.forPhoto) return;
    ui.photo.setPointerCapture(e.pointerId);
    const [x, y] = canvasXY(ui.photo, e);
    const pan = e.button !== 0 || e.shiftKey;
    const hit = pan ? -1 : nearestMarker(x, y);
    press = { on: "photo", x, y, pan, hit, moved: false, zoom: { ...L.zoom }, before: clone(L.pairs) };
  });
  ui.photo.addEventListener("pointermove", (e) => {
    if (press?.on !== "photo") return;
    const [x, y] = canvasXY(ui.photo, e);
    const [dx, dy] = [x - press.x, y - press.y];
    if (!press.moved && Math.hypot(dx, dy) < DRAG_PX) return;
    press.moved = true;
    if (press.hit >= 0) {
      // Drag a 2D point: refit on every move (the outline follows the hand).
      L.pairs[press.hit].pixel = toImage(x, y);
      L.selected = press.hit;
      refit(); schedule(); showPairs();
    } else {
      L.zoom.ox = press.zoom.ox - dx / L.zoom.s;
      L.zoom.oy = press.zoom.oy - dy / L.zoom.s;
      clampZoom();
      schedule();
    }
  });
  ui.photo.addEventListener("pointerup", (e) => {
    if (press?.on !== "photo") return;
    const p = press; press = null;
    if (p.hit >= 0 && p.moved) {
      L.history.push(p.before); L.future = [];
      changed();
    } else if (p.hit >= 0 && !L.pairs.some((q) => q.model && !q.pixel)) {
      select(p.hit); // a click on a marker selects it, unless a model point waits for its photo point
    } else if (!p.moved && !p.pan && e.button === 0) {
      placePixel(...toImage(p.x, p.y));
    }
  });
  function clampZoom() {
    const { width: w, height: h } = ui.photo;
    L.zoom.ox = Math.max(0, Math.min(w - w / L.zoom.s, L.zoom.ox));
    L.zoom.oy = Math.max(0, Math.min(h - h / L.zoom.s, L.zoom.oy));
  }
  /** @param {number} x @param {number} y @param {number} factor */
  function zoomAt(x, y, factor) {
    const [u, v] = toImage(x, y);
    L.zoom.s = Math.max(1, Math.min(32, L.zoom.s * factor));
    L.zoom.ox = u - x / L.zoom.s; L.zoom.oy = v - y / L.zoom.s;
    clampZoom();
    schedule();
  }
  ui.photo.addEventListener("wheel", (e) => {
    e.preventDefault();
    const [x, y] = canvasXY(ui.photo, e);
    zoomAt(x, y, Math.exp(-e.deltaY * 0.0015));
  }, { passive: false });

  /** @param {number} dx @param {number} dy */
  function nudge(dx, dy) {
    const p = L.pairs[L.selected];
    const pixel = p?.pixel;
    if (!pixel) return;
    commit(() => { p.pixel = [pixel[0] + dx, pixel[1] + dy]; });
  }

  // Shortcuts (label mode only, not while typing in a field).
  document.addEventListener("keydown", (e) => {
    if (!L.active || e.target instanceof Element && e.target.closest("input:not([type=checkbox]), select, textarea")) return;
    const mod = e.ctrlKey || e.metaKey;
    const k = e.key;
    let handled = true;
    if (mod && k.toLowerCase() === "z" && !e.shiftKey) undo();
    else if ((mod && k.toLowerCase() === "z" && e.shiftKey) || (mod && k.toLowerCase() === "y")) redo();
    else if (k === "Delete" || k === "Backspace") removePair(L.selected);
    else if (k === "Escape") {
      const i = L.pairs.findIndex((p) => !complete(p));
      if (i >= 0) removePair(i); else select(-1);
    } else if (k === "[" || k === "]") select(L.pairs.length ? (L.selected + (k === "]" ? 1 : -1) + L.pairs.length) % L.pairs.length : -1);
    else if (k.startsWith("Arrow") && L.selected >= 0) {
      const step = e.shiftKey ? 1 : 0.25; // working pixels
      nudge(k === "ArrowLeft" ? -step : k === "ArrowRight" ? step : 0, k === "ArrowUp" ? -step : k === "ArrowDown" ? step : 0);
    } else if (k === "f") { ui.focalKnown.checked = !ui.focalKnown.checked; changed(); }
    else if (k === "r") { resetModelView(); schedule(); }
    else if (k === "0") { resetZoom(); schedule(); }
    else if (k === "+" || k === "=") zoomAt(ui.photo.width / 2, ui.photo.height / 2, 1.5);
    else if (k === "-") zoomAt(ui.photo.width / 2, ui.photo.height / 2, 1 / 1.5);
    else if (k === "e" && L.fit) exportLabel();
    else handled = false;
    if (handled) e.preventDefault();
  });

  // ---- files ----

  /** The labelled file `text` offered for download as `name`. */
  const downloadJson = (/** @type {string} */ name, /** @type {string} */ text) => download(name, new Blob([text], { type: "application/json" }));

  function exportLabel() {
    if (!L.fit) return;
    const flat = new Float64Array(L.pairs.filter(complete).flatMap(flatPair));
    try {
      const { model, photo } = inputs();
      const exported = L.exported = fp.exportLabel(model, photo, app.photoName, L.fit, flat, !!knownFocal());
      downloadJson(`${app.photoName.replace(/\.[^.]*$/, "")}.json`, exported);
      L.message = `Exported the ground truth of ${app.photoName} with ${flat.length / 5} pairs.`;
    } catch (e) {
      L.message = `Could not export: ${errorText(e)}`;
    }
    showStatus(); publish();
  }

  /** @param {File} file */
  async function importLabel(file) {
    let r, got;
    try {
      got = inputs();
      r = fp.importLabel(got.model, got.photo, await file.text(), file.name);
    } catch (e) {
      L.message = `Could not import “${file.name}”: ${errorText(e)}`;
      showStatus(); publish();
      return;
    }
    // The file's pose is drawn dashed as a reference; its pairs (if any) become the current ones.
    const { model, photo, viewer } = got;
    L.reference = viewer.outline(model, r.pose, photo.width, photo.height);
    ui.focalKnown.checked = r.focalKnown || r.pairs.length === 0;
    ui.focal.value = (r.pose.f / photo.scale).toFixed(3);
    /** @type {Pair[]} */
    const pairs = [];
    for (let i = 0; i + 4 < r.pairs.length; i += 5) pairs.push({ model: Array.from(r.pairs.slice(i, i + 3)), pixel: Array.from(r.pairs.slice(i + 3, i + 5)) });
    commit(() => { L.pairs = pairs; L.selected = -1; });
    if (!pairs.length) L.message = `Imported the pose of ${file.name} (dashed); click pairs to label it again.`;
    showStatus(); publish();
  }

  ui.undo.addEventListener("click", undo);
  ui.redo.addEventListener("click", redo);
  ui.del.addEventListener("click", () => removePair(L.selected));
  ui.clear.addEventListener("click", () => { if (L.pairs.length) commit(() => { L.pairs = []; L.selected = -1; }); });
  ui.exportJson.addEventListener("click", exportLabel);
  ui.importFile.addEventListener("change", () => { const f = ui.importFile.files?.[0]; if (f) importLabel(f); ui.importFile.value = ""; });
  ui.focalKnown.addEventListener("change", changed);
  ui.focal.addEventListener("input", changed);

  /** @param {boolean} on */
  function setActive(on) {
    L.active = on;
    if (on) { if (L.forModel !== app.model || L.forPhoto !== app.photo) reset(); else { draw(); publish(); } }
  }

  // "Refine with the detector": the detection session starts from the fitted pose.
  ui.refine.addEventListener("click", () => { if (L.fit && onRefine) onRefine({ R: L.fit.R, t: L.fit.t, f: L.fit.f }); });

  return { reset, setActive, isActive: () => L.active };
}
