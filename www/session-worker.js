// @ts-check
// The detection session in a dedicated module worker, so that the page's main thread only draws.
// It loads its own wasm instance, makes the models, the photo and a Detector per model from the bytes
// the page sends (model-run.js: the models one after the other), and steps the session continuously
// in slices of about SLICE_MS, yielding to its message loop between slices so that the page's view
// requests are answered within a slice. After each slice it posts the progress; when the last model
// finishes, the result (several models: merged by the core's rule). The page ends a run (Cancel, new
// inputs, a new run) by terminating the worker, which releases all of its memory.
//
// Page → worker: {type: "start", models: [{bytes, name}], photo, options, scoreColumns} (the files'
//   bytes; options the Detectors'), {type: "view", id, req} (session-views.js; `req.model` the
//   model's index, default the current one), {type: "stop"} (end now, keeping the best verified
//   detections: the current model's, skipping the rest).
// Worker → page: {type: "ready", sliceMs}, {type: "fatal", message} (no wasm: the page falls back to the main
//   thread), {type: "progress", progress, stageTimes, candidates, sliceMs, sliceStage, memoryBytes}
//   (progress.model, progress.models: which model of how many; stageTimes the current model's),
//   {type: "done", result, scores, standIn, shown} (ModelRun.outcome()), {type: "unverified"} (a Stop before anything was verified),
//   {type: "error", during: "start" | "step", message},
//   {type: "reply", id, data} or {type: "reply", id, error}.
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
 * @property {Record<string, number>} stageTimes  wall ms per stage, the current model's
 * @property {number} last  when the last slice ended (performance.now(), ms)
 * @property {string} lastStage  the stage it ended in
 * @property {import("./run.js").WorkerWork & {t0: number}} work  where the worker's time went since the
 *   start message, ms
 * @property {boolean} [ended]  the run is done (finished or stopped)
 */
/** @type {WorkerSession | null} */
let session = null;
/** @type {WebAssembly.Memory | null} */
let memory = null;

const ready = init().then((wasm) => { memory = wasm.memory; });
ready.then(() => postMessage({ type: "ready", sliceMs: SLICE_MS }), (e) => postMessage({ type: "fatal", message: errorText(e) }));

// The next slice is queued behind any message that arrived during this one (a MessageChannel task,
// not setTimeout: nested timeouts are clamped to 4 ms).
const tick = new MessageChannel();
tick.port1.onmessage = slice;

function slice() {
  if (!session || session.ended) return;
  const { run } = session;
  const t0 = performance.now();
  const sliceStage = session.lastStage;
  let p, candidates;
  try {
    // A slice ends with its model: the next model's times and bars start afresh.
    do p = run.step(STEP_MS); while (!p.modelFinished && performance.now() - t0 < SLICE_MS);
    candidates = run.candidates();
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
    type: "progress", progress: p, stageTimes: session.stageTimes, candidates,
    sliceMs: now - t0, sliceStage, memoryBytes: memory?.buffer.byteLength, work,
  });
  if (p.modelFinished && !p.finished) { session.stageTimes = {}; session.lastStage = "image"; }
  if (p.finished) {
    session.ended = true;
    postMessage({ type: "done", ...run.outcome() });
  }
  else tick.port2.postMessage(0);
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
    postMessage({ type: "reply", id, error: errorText(e) });
  }
  session.work.viewMs += performance.now() - t0;
  session.work.views++;
}

self.onmessage = async ({ data: m }) => {
  await ready.catch(() => {});
  if (!memory) return; // "fatal" was posted; the page does not use this worker
  if (m.type === "start") start(m);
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

/** @param {StartMessage} m */
function start(m) {
  const t0 = performance.now();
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
    const run = new ModelRun(fp, models, photo, m.options, m.scoreColumns);
    const now = performance.now();
    /** @type {import("./run.js").WorkerWork & {t0: number}} */
    const work = { t0, setupMs: now - t0, sliceMs: 0, viewMs: 0, views: 0, wallMs: 0, firstVerifiedMs: undefined };
    session = { run, stageTimes: {}, last: now, lastStage: "image", work };
  } catch (e) {
    for (const { model } of models) model.free();
    postMessage({ type: "error", during: "start", message: errorText(e) });
    return;
  } finally {
    photo?.free(); // each Detector keeps its own copy
  }
  tick.port2.postMessage(0);
}
