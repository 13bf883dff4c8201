// @ts-check
// The detection session in a dedicated module worker, so that the page's main thread only draws.
// It loads its own wasm instance, makes the models, the photo and a Detector per model from the bytes
// the page sends (model-run.js: the models one after the other), and steps the session continuously
// in slices of about SLICE_MS, yielding to its message loop between slices so that the page's view
// requests are answered within a slice. After each slice it posts the progress; when the last model
// finishes, the result (several models: merged by the core's rule). The page cancels a run by
// terminating the worker, which releases all of its memory; a worker whose run finished is kept
// for the next run (run.js's spare: "release" frees the run, its wasm stays compiled and tiered up).
//
// A worker made ahead of a run warms up while the page waits for the user: a whole session on a
// small photo ("warm"), stepped in the same slices and thrown away, so that V8 has compiled the hot
// functions with its optimising tier and the linear memory has grown before the real run (in Node a
// 1.1-1.3 s warm-up made the real run about 0.8x: scripts/bench/warm.mjs). A "start" ends the
// warm-up at the next slice.
//
// Page → worker: {type: "start", models: [{bytes, name}], photo, options, scoreColumns} (the files'
//   bytes; options the Detectors'), {type: "warm", …the same fields} (a warm-up session, nothing
//   posted but "warmed"), {type: "release"} (frees the finished run), {type: "view", id, req}
//   (session-views.js; `req.model` the model's index, default the current one), {type: "stop"} (end
//   now, keeping the best verified detections: the current model's, skipping the rest).
// Worker → page: {type: "ready", sliceMs}, {type: "fatal", message} (no wasm: the page falls back to the main
//   thread), {type: "progress", progress, stageTimes, candidates, kernels, sliceMs, sliceStage, memoryBytes}
//   (progress.model, progress.models: which model of how many; stageTimes and kernels, its work per
//   stage, the current model's),
//   {type: "done", result, scores, standIn, shown} (ModelRun.outcome()), {type: "unverified"} (a Stop before anything was verified),
//   {type: "warmed", ms, complete, error} (the warm-up ended: its stepping time; complete: it ran to
//   the end, not cut short by a start; error: it failed, and the page does not use this worker),
//   {type: "error", during: "start" | "step", message},
//   {type: "reply", id, data} or {type: "reply", id, error, trapped} (trapped: a wasm trap, the instance unusable).
import init, * as fp from "../pkg/finepose.js";
import { viewData } from "./session-views.js";
import { ModelRun } from "./model-run.js";
import { errorText } from "./errors.js";

// Work per slice, ms, made of Detector.step calls of STEP_MS each: the Detector counts each call's
// time to the stage it started in, so short calls keep timings_ms per stage as sharp as the page's
// frame slices were, and the slice stays long enough that yielding costs nothing measurable.
const SLICE_MS = 50;
const STEP_MS = 10;

/**
 * @typedef {object} WorkerSession  The run this worker steps.
 * @property {ModelRun} run
 * @property {fp.Model[]} models  the run's models (freed with it)
 * @property {Record<string, number>} stageTimes  wall ms per stage, the current model's
 * @property {number} last  when the last slice ended (performance.now(), ms)
 * @property {string} lastStage  the stage it ended in
 * @property {import("./run.js").WorkerWork & {t0: number}} work  where the worker's time went since the
 *   start message, ms
 * @property {boolean} [ended]  the run is done (finished or stopped)
 */
/** @type {WorkerSession | null} */
let session = null;
/**
 * The warm-up: a session on a small photo, stepped until it ends or a start comes.
 * @type {{run: ModelRun, models: fp.Model[], ms: number} | null}
 */
let warming = null;
/** @type {WebAssembly.Memory | null} */
let memory = null;

const ready = init().then((wasm) => { memory = wasm.memory; });
ready.then(() => postMessage({ type: "ready", sliceMs: SLICE_MS }), (e) => postMessage({ type: "fatal", message: errorText(e) }));

// The next slice is queued behind any message that arrived during this one (a MessageChannel task,
// not setTimeout: nested timeouts are clamped to 4 ms), one at a time: a start that ends the warm-up
// does not add a second chain of slices.
const tick = new MessageChannel();
let queued = false;
tick.port1.onmessage = () => { queued = false; if (warming) warmSlice(); else slice(); };
function schedule() {
  if (!queued) { queued = true; tick.port2.postMessage(0); }
}

function slice() {
  if (!session || session.ended) return;
  const { run } = session;
  const t0 = performance.now();
  const sliceStage = session.lastStage;
  let p, candidates, kernels;
  try {
    // A slice ends with its model: the next model's times and bars start afresh.
    do p = run.step(STEP_MS); while (!p.modelFinished && performance.now() - t0 < SLICE_MS);
    candidates = run.candidates();
    kernels = run.kernels();
    if (session.work.firstVerifiedMs === undefined && run.verified()) session.work.firstVerifiedMs = performance.now() - session.work.t0;
  } catch (e) {
    session = null;
    postMessage({ type: "error", during: "step", message: errorText(e) });
    return;
  }
  // Wall time per stage for the progress bars: each slice's time to the stage it ended in.
  const now = performance.now();
  session.stageTimes[session.lastStage] = (session.stageTimes[session.lastStage] ?? 0) + (now - session.last);
  session.last = now;
  session.lastStage = p.stage;
  const { work } = session;
  work.sliceMs += now - t0;
  work.wallMs = now - work.t0;
  postMessage({
    type: "progress", progress: p, stageTimes: session.stageTimes, candidates, kernels,
    sliceMs: now - t0, sliceStage, memoryBytes: memory?.buffer.byteLength, work,
  });
  if (p.modelFinished && !p.finished) { session.stageTimes = {}; session.lastStage = "image"; }
  if (p.finished) {
    session.ended = true;
    postMessage({ type: "done", ...run.outcome() });
  }
  else schedule();
}

/** A slice of the warm-up; it posts nothing until it ends. */
function warmSlice() {
  const w = /** @type {NonNullable<typeof warming>} */ (warming);
  const t0 = performance.now();
  let p;
  try {
    do p = w.run.step(STEP_MS); while (!p.finished && performance.now() - t0 < SLICE_MS);
  } catch (e) {
    w.ms += performance.now() - t0;
    endWarmUp(false, errorText(e));
    return;
  }
  w.ms += performance.now() - t0;
  if (p.finished) endWarmUp(true); else schedule();
}

/** Ends the warm-up (finished, or cut short by a start) and frees it. */
function endWarmUp(/** @type {boolean} */ complete, /** @type {string} */ error = "") {
  const w = warming;
  if (!w) return;
  warming = null;
  freeRun(w.run, w.models);
  postMessage({ type: "warmed", ms: w.ms, complete, ...(error ? { error } : {}) });
}

/** Frees a run and its models (after a panic a handle may refuse: it is dropped with the reference). */
function freeRun(/** @type {ModelRun} */ run, /** @type {fp.Model[]} */ models) {
  run.free();
  for (const model of models) { try { model.free(); } catch { /* already unusable */ } }
}

/**
 * Answers a view request (session-views.js), transferring the arrays.
 * @param {{id: number, req: import("./session-views.js").ViewRequest}} m
 */
function answer({ id, req }) {
  if (!session) { postMessage({ type: "reply", id, data: null }); return; }
  const t0 = performance.now();
  try {
    const i = req.model ?? session.run.current;
    const { data, transfer } = viewData(session.run.detector(i), session.run.model(i), req);
    postMessage({ type: "reply", id, data }, { transfer });
  } catch (e) {
    // A trap inside wasm leaves the instance unusable: the page does not keep this worker.
    postMessage({ type: "reply", id, error: errorText(e), trapped: e instanceof WebAssembly.RuntimeError });
  }
  session.work.viewMs += performance.now() - t0;
  session.work.views++;
}

self.onmessage = async ({ data: m }) => {
  await ready.catch(() => {});
  if (!memory) return; // "fatal" was posted; the page does not use this worker
  if (m.type === "start") start(m);
  else if (m.type === "warm") warmUp(m);
  else if (m.type === "release") release();
  else if (m.type === "view") answer(m);
  else if (m.type === "stop") stopKeeping();
};

/** Stop: ends the run keeping the best verified detections ("done", `stopped` in the result), or
 * says there are none yet ("unverified"; the run goes on). */
function stopKeeping() {
  if (session?.ended) return;
  // A Stop while the worker starts up (before the page's "start"): nothing is verified yet either.
  if (!session) { postMessage({ type: "unverified" }); return; }
  let outcome;
  try {
    outcome = session.run.stop();
  } catch (e) {
    session = null;
    postMessage({ type: "error", during: "step", message: errorText(e) });
    return;
  }
  if (!outcome) { postMessage({ type: "unverified" }); return; }
  session.ended = true;
  postMessage({ type: "done", ...outcome });
}

/**
 * @typedef {object} StartMessage  The page's "start" (run.js).
 * @property {{bytes: Uint8Array, name: string}[]} models
 * @property {Uint8Array | null} photo  the photo's file, or
 * @property {{rgba: Uint8Array, width: number, height: number} | null} photoPixels  the browser's pixels
 * @property {import("finepose").DetectorOptions} options
 * @property {number} scoreColumns
 */

/**
 * The models, the photo and the run of a start (or warm-up) message. Throws what they throw, having
 * freed what it made.
 * @param {StartMessage} m
 * @returns {{run: ModelRun, models: fp.Model[]}}
 */
function makeRun(m) {
  /** @type {{model: fp.Model, name: string}[]} */
  const models = [];
  let photo = null;
  try {
    for (const { bytes, name } of m.models) models.push({ model: fp.Model.fromBytes(bytes, name), name });
    // The page sends the file as given, or (formats the wasm decoder lacks) the browser's pixels.
    const pixels = m.photoPixels;
    if (m.photo) photo = fp.Photo.decode(m.photo);
    else if (pixels) photo = fp.Photo.fromRgba(pixels.rgba, pixels.width, pixels.height);
    else throw new Error("the page sent no photo");
    return { run: new ModelRun(fp, models, photo, m.options, m.scoreColumns), models: models.map((x) => x.model) };
  } catch (e) {
    for (const { model } of models) model.free();
    throw e;
  } finally {
    photo?.free(); // each Detector keeps its own copy
  }
}

/** Frees the finished run (the page disposed of it and keeps this worker for the next). */
function release() {
  if (session) freeRun(session.run, session.models);
  session = null;
}

/** @param {StartMessage} m */
function warmUp(m) {
  // A run came first (the worker is warm enough), or a warm-up is going: nothing more to do.
  if (session || warming) { if (!warming) postMessage({ type: "warmed", ms: 0, complete: false }); return; }
  try {
    warming = { ...makeRun(m), ms: 0 };
  } catch (e) {
    postMessage({ type: "warmed", ms: 0, complete: false, error: errorText(e) });
    return;
  }
  schedule();
}

/** @param {StartMessage} m */
function start(m) {
  endWarmUp(false);
  release();
  const t0 = performance.now();
  try {
    const { run, models } = makeRun(m);
    const now = performance.now();
    /** @type {import("./run.js").WorkerWork & {t0: number}} */
    const work = { t0, setupMs: now - t0, sliceMs: 0, viewMs: 0, views: 0, wallMs: 0, firstVerifiedMs: undefined };
    session = { run, models, stageTimes: {}, last: now, lastStage: "image", work };
  } catch (e) {
    postMessage({ type: "error", during: "start", message: errorText(e) });
    return;
  }
  schedule();
}
