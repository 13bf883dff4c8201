// @ts-check
// A detection run on the page, and nothing of drawing: the session in a module Web Worker
// (session-worker.js: it steps the session continuously and posts its progress; the main thread only
// draws), or, without module workers (or with ?worker=0), on the main thread, a slice of work per
// animation frame (the fallback). A Run starts when it is made; reports its progress once per
// animation frame (`onProgress`, whose time counts as a main-thread draw step); ends in `result`
// (the outcome, also after a Stop that kept the best verified detections) or in an error; is
// cancelled by the AbortSignal it was given, which terminates its worker (as squoosh's worker bridge
// cancels a job); and once done answers the views of its session (`view(req)`, session-views.js)
// until it is disposed, when its worker becomes the spare for the next run (below: a worker made
// ahead and warmed up, so that a run finds the wasm's hot code compiled). detect.js paints what it
// reports.
import { viewData } from "./session-views.js";
import { ModelRun } from "./model-run.js";
import { errorText } from "./errors.js";

/** @typedef {typeof import("finepose")} Wasm */
/** @typedef {import("./model-run.js").Outcome} Outcome */
/** @typedef {import("./model-run.js").RunProgress} RunProgress */
/** @typedef {import("./session-views.js").ViewRequest} ViewRequest */
/** @typedef {import("./session-views.js").ViewData} ViewData */

// The worker's script, beside this module.
const WORKER_URL = new URL("./session-worker.js", import.meta.url);
// Work per animation frame when the session runs on the main thread (the fallback): 12 ms leaves ~4 ms
// of a 60 Hz frame for drawing (at 8 ms the page spent 2.1-2.4x its compute time waiting for frames:
// scripts/bench/page.mjs).
const FRAME_BUDGET_MS = 12;

/** What a view request is refused with once its run is disposed (not an error: nothing to draw). */
export const DISPOSED = Symbol("disposed");

// A module worker could not start once: every later run goes to the main thread.
let workersFailed = false;

/**
 * @typedef {object} RunInputs  What a run is given: the page's inputs as they are when it starts.
 * @property {{model: import("finepose").Model, name: string, bytes: Uint8Array}[]} models  in run order
 * @property {import("finepose").Photo} photo  the page's photo (the fallback's Detectors copy it)
 * @property {Uint8Array | null} photoBytes  the photo's file as given (the worker decodes it again), or
 * @property {{rgba: Uint8Array, width: number, height: number} | null} photoPixels  the browser's pixels
 *   of a format the wasm decoder lacks
 * @property {import("finepose").DetectorOptions} options  the Detectors'
 * @property {number} scoreColumns  how many detections the score table shows
 */

/**
 * @typedef {object} WorkerWork  Where the worker's time went since the start message, ms (session-worker.js).
 * @property {number} setupMs
 * @property {number} sliceMs
 * @property {number} viewMs
 * @property {number} views
 * @property {number} wallMs
 * @property {number | undefined} firstVerifiedMs  from the start message to the end of the slice in
 *   which the first detection was verified (the first model's), ms
 */

/**
 * @typedef {object} Latest  A run's latest progress.
 * @property {RunProgress} progress
 * @property {Record<string, number>} stageTimes  wall time per stage of the current model, ms
 * @property {number} candidates  how many candidates the current model's session has
 * @property {Record<string, Record<string, number>>} kernels  the current model's kernel work per stage
 *   (wasm `Detector.work()`: renders, pixels rasterised, …)
 * @property {WorkerWork} [work]  in the worker only
 */

/**
 * @typedef {object} RunFigures  A run's figures, for tests and the bench (window.finepose.steps).
 * @property {"worker" | "main"} mode  where the session runs
 * @property {number | undefined} sliceBudgetMs  the work per slice, ms
 * @property {number} slices  slices of work so far
 * @property {number} sliceLongestMs  the longest slice, ms
 * @property {string} sliceLongestStage  the stage it started in
 * @property {number} draws  the main thread's draw steps: each animation frame's progress drawing and
 *   each view drawn from the worker's answer; on the main thread, each frame's slice and drawing together
 * @property {number} drawLongestMs
 * @property {number} drawTotalMs
 * @property {number | undefined} memoryBytes  the worker's wasm memory
 * @property {number | undefined} workerStartMs  how long the worker took to start, ms
 * @property {WorkerWork | undefined} worker  where the worker's time went
 * @property {{ms: number, complete: boolean} | undefined} warmUp  the worker's warm-up before this
 *   run (the spare's, below): its stepping time and whether it ran to the end
 * @property {boolean} warming  the run cut the worker's warm-up short
 * @property {number} earlierRuns  runs the worker did before this one
 */

/** @param {"worker" | "main"} mode @returns {RunFigures} */
function newFigures(mode) {
  return {
    mode, sliceBudgetMs: mode === "main" ? FRAME_BUDGET_MS : undefined, slices: 0, sliceLongestMs: 0,
    sliceLongestStage: "", draws: 0, drawLongestMs: 0, drawTotalMs: 0, memoryBytes: undefined, workerStartMs: undefined, worker: undefined,
    warmUp: undefined, warming: false, earlierRuns: 0,
  };
}

/**
 * @typedef {object} Session  A run's session, in the worker or on the main thread.
 * @property {"worker" | "main"} mode
 * @property {(req: ViewRequest) => Promise<ViewData>} view  a view's data (session-views.js; its shape is the view's)
 * @property {() => void} stop  ends it and releases its memory; pending views are refused with DISPOSED
 */

/**
 * @typedef {object} WorkerEvents  What the session's worker reports.
 * @property {(m: Latest & {sliceMs: number, sliceStage: string, memoryBytes: number}) => void} progress
 * @property {(m: Outcome) => void} done
 * @property {() => void} unverified  a Stop before anything was verified (the run goes on)
 * @property {(m: {during: "start" | "step", message: string}) => void} error
 * @property {(message: string) => void} failure  an uncaught error in the worker
 */

/**
 * The session in a module worker: `ready` resolves true once its wasm is up (false if it cannot
 * load: the caller falls back to the main thread), and `sliceMs` is then its slice of work (ms);
 * `listen(on)` gives it its run's events; `start(inputs)` begins the run; `keep()` asks it to stop
 * keeping the best (it answers "done" or "unverified"); `warm(inputs)` runs a warm-up session that
 * reports nothing but its end (`warmUp`); `release()` frees a finished run and keeps the worker (the
 * spare, below); `stop()` terminates it. Throws if the browser cannot make a module worker.
 */
function workerSession() {
  const worker = new Worker(WORKER_URL, { type: "module" });
  /** @type {WorkerEvents | null} */
  let on = null;
  /** @type {Map<number, {resolve: (data: ViewData) => void, reject: (e: unknown) => void}>} */
  const pending = new Map();
  let nextId = 0, released = false, isReady = false;
  /** @type {(ok: boolean) => void} */
  let settle = () => {};
  /** @type {Promise<boolean>} */
  const ready = new Promise((resolve) => { settle = resolve; });
  const refusePending = () => {
    for (const p of pending.values()) p.reject(DISPOSED);
    pending.clear();
  };
  worker.onmessage = ({ data: m }) => {
    if (m.type === "ready") {
      isReady = true;
      session.sliceMs = m.sliceMs;
      settle(true);
    } else if (m.type === "fatal") settle(false);
    else if (m.type === "warmed") {
      session.warmUp = { ms: m.ms, complete: m.complete };
      if (m.error) session.broken = true;
      warmed(session);
    } else if (m.type === "reply") {
      const p = pending.get(m.id);
      pending.delete(m.id);
      if (m.trapped) session.broken = true;
      if (m.error !== undefined) p?.reject(new Error(m.error)); else p?.resolve(m.data);
    } else if (!on) return; // a spare's: nothing of a run
    else if (m.type === "progress") on.progress(m);
    else if (m.type === "done") on.done(m);
    else if (m.type === "unverified") on.unverified();
    else if (m.type === "error") on.error(m);
  };
  worker.onerror = (e) => {
    e.preventDefault();
    session.broken = true;
    if (!isReady) settle(false);
    else if (on) on.failure(e.message || "the worker stopped");
    else warmed(session);
  };
  worker.onmessageerror = () => on?.failure("a message from the worker could not be read");
  const session = {
    /** @type {"worker"} */
    mode: "worker", ready, /** @type {number | undefined} */ sliceMs: undefined,
    /** The constructor it was made with (a page may replace `Worker`, as the hostile test does). */
    made: Worker,
    /** Its warm-up, once ended: stepping time (ms) and whether it ran to the end. */
    /** @type {{ms: number, complete: boolean} | undefined} */
    warmUp: undefined,
    warming: false,
    /** Runs started in it. */
    runs: 0,
    /** Its warm-up failed or it stopped on its own: not to be used again. */
    broken: false,
    /** @param {WorkerEvents} events */
    listen(events) { on = events; released = false; },
    /** @param {object} inputs the start message's fields (session-worker.js) */
    start(inputs) { session.runs++; worker.postMessage({ type: "start", ...inputs }); },
    /** @param {object} inputs the warm-up's (session-worker.js's start fields) */
    warm(inputs) { session.warming = true; worker.postMessage({ type: "warm", ...inputs }); },
    keep() { worker.postMessage({ type: "stop" }); },
    /** @param {ViewRequest} req @returns {Promise<ViewData>} */
    view(req) {
      if (released) return Promise.reject(DISPOSED);
      const id = ++nextId;
      worker.postMessage({ type: "view", id, req });
      return new Promise((resolve, reject) => pending.set(id, { resolve, reject }));
    },
    release() {
      released = true;
      on = null;
      worker.postMessage({ type: "release" });
      refusePending();
    },
    stop() {
      released = true;
      on = null;
      worker.terminate();
      refusePending();
    },
  };
  return session;
}

/** @typedef {ReturnType<typeof workerSession>} WorkerSession */

// ---- the spare worker ----
//
// A run does not wait for a worker to start and V8 to tier up its wasm: one worker is made ahead
// (`warmUp`, when the page has its inputs) and warms up on a small copy of the photo while the user
// looks at the page; a run takes it (`takeWorker`), and when a finished run is disposed its worker,
// warm from that run, becomes the spare again (keeping its wasm memory at that run's peak: linear
// memory never shrinks). A cancelled or failed run's worker is terminated (that releases its memory
// at once) and a new spare is made and warmed; a worker whose wasm trapped (in a warm-up or a view)
// is not kept. A warm-up that fails is not tried again on the same inputs.

/**
 * @typedef {object} WarmInputs  A warm-up session's inputs (session-worker.js's start fields).
 * @property {{bytes: Uint8Array, name: string}[]} models
 * @property {{rgba: Uint8Array, width: number, height: number}} photoPixels  the small photo
 * @property {import("finepose").DetectorOptions} options
 * @property {number} scoreColumns
 */

/** @type {WorkerSession | null} */
let spare = null;
/** @type {(() => WarmInputs | null) | null} */
let warmInputs = null;
// A warm-up failed on these inputs: later spares (after a Cancel) are made but not warmed on them.
let warmFailed = false;

/**
 * The spare worker's state, for tests and the bench (window.finepose.spare): "none", "starting"
 * (its wasm loading), "warming", "warm" (warmed up or kept from a run), "idle" (up, nothing to warm
 * up on); `warmUp` its warm-up once ended.
 * @type {{state: "none" | "starting" | "warming" | "warm" | "idle", warmUp: {ms: number, complete: boolean} | undefined}}
 */
export const spareFigures = { state: "none", warmUp: undefined };

/** A spare's state (spareFigures.state). @param {WorkerSession | null} s */
function stateOf(s) {
  return !s ? "none" : s.warmUp || s.runs ? "warm" : s.warming ? "warming" : s.sliceMs === undefined ? "starting" : "idle";
}

function spareChanged() {
  spareFigures.warmUp = spare?.warmUp;
  spareFigures.state = stateOf(spare);
}

/** A spare's warm-up ended: a broken spare is dropped (and not replaced: it would likely break again). */
function warmed(/** @type {WorkerSession} */ s) {
  s.warming = false;
  if (s.broken) warmFailed = true;
  if (s === spare && s.broken) { s.stop(); spare = null; }
  spareChanged();
}

/**
 * Gives the spare worker its warm-up inputs (`inputs()`: the page's model and a small copy of its
 * photo, made when a spare is to warm up; null: nothing to warm up on), making the spare if there
 * is none; a spare already warm stays as it is.
 * @param {() => WarmInputs | null} inputs
 */
export function warmUp(inputs) {
  warmInputs = inputs;
  warmFailed = false;
  if (!spare) makeSpare(); else if (stateOf(spare) === "idle") warmSpare(spare);
  spareChanged();
}

function warmSpare(/** @type {WorkerSession} */ s) {
  if (warmFailed) return;
  const inputs = warmInputs?.();
  if (inputs) s.warm(inputs);
}

function makeSpare() {
  if (workersFailed || typeof Worker !== "function") return;
  let s;
  try {
    s = workerSession();
  } catch {
    return;
  }
  spare = s;
  s.ready.then((ok) => {
    if (s !== spare) return;
    // No wasm in a worker here: every later run goes to the main thread, as a run's own worker would decide.
    if (!ok) { s.stop(); spare = null; workersFailed = true; } else warmSpare(s);
    spareChanged();
  });
  spareChanged();
}

/** A worker for a run: the spare if it is usable, else a new one. Throws if no module worker can be made. */
function takeWorker() {
  const s = spare;
  spare = null;
  spareChanged();
  if (s && !s.broken && s.made === Worker) return s;
  s?.stop();
  return workerSession();
}

/** A disposed run's worker: kept as the spare (its run freed) if it is sound, else terminated and replaced. */
function giveBack(/** @type {WorkerSession} */ s, /** @type {boolean} */ sound) {
  if (!sound || s.broken) {
    s.stop();
    if (!spare) makeSpare();
  } else {
    s.release();
    spare?.stop();
    spare = s;
  }
  spareChanged();
}

/**
 * The session on the main thread (the fallback): a Detector per model of the page's own wasm
 * instance (model-run.js), stepped by the caller; `view(req)` computes a view's data at once (of
 * model `req.model`, default the current one). Throws what a Detector's constructor throws.
 * @param {Wasm} fp
 * @param {RunInputs} inputs
 */
function mainSession(fp, { models, photo, options, scoreColumns }) {
  const run = new ModelRun(fp, models.map(({ model, name }) => ({ model, name })), photo, options, scoreColumns);
  let stopped = false;
  return {
    /** @type {"main"} */
    mode: "main",
    /** @param {number} budgetMs */
    step: (budgetMs) => run.step(budgetMs),
    candidates: () => run.candidates(),
    kernels: () => run.kernels(),
    result: () => run.outcome(),
    /** Stop keeping the best: the outcome (stopped), or null while nothing is verified. */
    keep: () => run.stop(),
    /** @param {ViewRequest} req @returns {Promise<ViewData>} */
    view(req) {
      if (stopped) return Promise.reject(DISPOSED);
      try {
        const i = req.model ?? run.current;
        return Promise.resolve(viewData(run.detector(i), run.model(i), req).data);
      } catch (e) {
        return Promise.reject(e);
      }
    },
    // After a panic inside wasm a handle may stay borrowed and refuse: it is dropped with the page's reference.
    stop() { stopped = true; run.free(); },
  };
}

/**
 * @typedef {object} RunEvents
 * @property {AbortSignal} signal  cancels the run: its session ends at once (the worker terminated)
 *   and `result` rejects with the signal's reason
 * @property {boolean} useWorker  false: on the main thread (?worker=0)
 * @property {(run: Run) => void} onProgress  new progress (`run.latest`), once per animation frame
 * @property {(run: Run) => void} onUnverified  a Stop found nothing verified yet: the run goes on
 */

export class Run {
  /** @type {"running" | "done" | "failed" | "disposed"} */
  #state = "running";
  /** @type {WorkerSession | ReturnType<typeof mainSession> | null} */
  #session = null;
  #frame = 0;
  /** @type {(outcome: Outcome) => void} */
  #resolve = () => {};
  /** @type {(e: unknown) => void} */
  #reject = () => {};
  // Wall time per stage on the main thread: each frame's time to the stage it ended in.
  /** @type {Record<string, number>} */
  #marks = {};
  #last = 0;
  #lastStage = "image";

  /**
   * Starts a run of `inputs`. `fp` is the page's wasm module (the fallback's Detectors).
   * @param {Wasm} fp
   * @param {RunInputs} inputs
   * @param {RunEvents} events
   */
  constructor(fp, inputs, { signal, useWorker, onProgress, onUnverified }) {
    this.fp = fp;
    this.inputs = inputs;
    /** The models' names, in run order. */
    this.models = inputs.models.map((m) => m.name);
    /** When the run started (performance.now(), ms). */
    this.started = performance.now();
    /** @type {Latest | null} the latest progress */
    this.latest = null;
    /** The run's figures; a fallback to the main thread resets them in place. */
    this.figures = newFigures("worker");
    this.onProgress = onProgress;
    this.onUnverified = onUnverified;
    /**
     * Settles when the run ends: with its outcome (finished, or stopped keeping the best), or an
     * Error whose message is the page's sentence ("Cannot start: …", "Detection failed: …"), or the
     * signal's reason when cancelled.
     * @type {Promise<Outcome>}
     */
    this.result = new Promise((resolve, reject) => { this.#resolve = resolve; this.#reject = reject; });
    if (signal.aborted) { this.dispose(signal.reason); return; }
    signal.addEventListener("abort", () => this.dispose(signal.reason), { once: true });
    if (useWorker && !workersFailed && typeof Worker === "function") this.#startInWorker(); else this.#startOnMain();
  }

  /** Where the session runs. */
  get mode() { return this.figures.mode; }

  /** Whether the run is still going (not done, failed, cancelled or disposed). */
  get running() { return this.#state === "running"; }

  /**
   * Stop: ends the run keeping the best detections verified so far (`result` resolves, `stopped`
   * in its JSON); before any, `onUnverified` says so and the run goes on.
   */
  keep() {
    const s = this.#session;
    if (this.#state !== "running" || !s) return;
    if (s.mode === "worker") { s.keep(); return; }
    let kept;
    try {
      kept = s.keep();
    } catch (e) {
      this.#fail(`Detection failed: ${errorText(e)}`);
      return;
    }
    if (kept) this.#done(kept); else this.onUnverified(this);
  }

  /**
   * The data of a view of the run's session (session-views.js): while it runs, and once done until
   * disposed. Refused with DISPOSED after.
   * @param {ViewRequest} req
   * @returns {Promise<ViewData>} the view's data, whose shape is the view's (null: nothing yet)
   */
  view(req) {
    const s = this.#session;
    if (!s || this.#state === "disposed" || this.#state === "failed") return Promise.reject(DISPOSED);
    return s.view(req);
  }

  /** Counts a main-thread draw step of a view drawn from the worker's answer while the run goes on. */
  drew(/** @type {number} */ ms) {
    if (this.#state === "running" && this.mode === "worker") this.#draw(ms);
  }

  /**
   * Ends the run if it is going (`result` rejects with `reason`) and releases its session (the
   * worker terminated, or the Detectors freed); its views are refused from then on.
   * @param {unknown} [reason]
   */
  dispose(reason = new DOMException("the run was disposed", "AbortError")) {
    const was = this.#state;
    this.#state = "disposed";
    cancelAnimationFrame(this.#frame);
    this.#endSession(was === "done");
    if (was === "running") this.#reject(reason);
  }

  /**
   * Ends the session: a worker goes back to the spare (kept if its run finished, else terminated and
   * replaced), the main thread's Detectors are freed.
   * @param {boolean} finished
   */
  #endSession(finished) {
    const s = this.#session;
    this.#session = null;
    if (s?.mode === "worker") giveBack(s, finished); else s?.stop();
  }

  // ---- figures ----

  /** @param {number} ms @param {string} stage */
  #slice(ms, stage) {
    const s = this.figures;
    s.slices++;
    if (ms > s.sliceLongestMs) { s.sliceLongestMs = ms; s.sliceLongestStage = stage; }
  }

  /** @param {number} ms */
  #draw(ms) {
    const s = this.figures;
    s.draws++; s.drawTotalMs += ms; s.drawLongestMs = Math.max(s.drawLongestMs, ms);
  }

  // ---- the end ----

  /** @param {Outcome} outcome */
  #done(outcome) {
    if (this.#state !== "running") return;
    this.#state = "done";
    cancelAnimationFrame(this.#frame);
    this.#resolve(outcome);
  }

  /** @param {string} sentence */
  #fail(sentence) {
    if (this.#state !== "running") return;
    this.#state = "failed";
    cancelAnimationFrame(this.#frame);
    this.#endSession(false);
    this.#reject(new Error(sentence));
  }

  // ---- in the worker ----

  #startInWorker() {
    const mine = /** @template T @param {(m: T) => void} f */ (f) => /** @param {T} m */ (m) => { if (this.#state === "running") f(m); };
    let session;
    try {
      session = takeWorker();
    } catch {
      workersFailed = true; // no module workers here
      this.#startOnMain();
      return;
    }
    // How warm its worker is: a spare's warm-up, and the runs it did before.
    Object.assign(this.figures, { warmUp: session.warmUp, warming: session.warming, earlierRuns: session.runs });
    session.listen({
      progress: mine((m) => {
        this.latest = m;
        this.#slice(m.sliceMs, m.sliceStage);
        Object.assign(this.figures, { memoryBytes: m.memoryBytes, worker: m.work, warmUp: session.warmUp });
        // The drawing waits for the next animation frame; progress that arrives before it is drawn
        // replaces the older.
        if (!this.#frame) this.#frame = requestAnimationFrame(() => {
          this.#frame = 0;
          if (this.#state !== "running") return;
          const t0 = performance.now();
          this.onProgress(this);
          this.#draw(performance.now() - t0);
        });
      }),
      done: mine((m) => this.#done(m)),
      unverified: () => { if (this.#state === "running") this.onUnverified(this); },
      error: mine((m) => this.#fail(`${m.during === "start" ? "Cannot start" : "Detection failed"}: ${m.message}`)),
      failure: mine((text) => this.#fail(`Detection failed: ${text}`)),
    });
    this.#session = session;
    session.ready.then((ok) => {
      if (this.#state !== "running") return; // ended before the worker was up (it was stopped)
      if (!ok) {
        session.stop();
        workersFailed = true;
        this.#startOnMain();
        return;
      }
      Object.assign(this.figures, { workerStartMs: performance.now() - this.started, sliceBudgetMs: session.sliceMs });
      const { models, photoBytes, photoPixels, options, scoreColumns } = this.inputs;
      session.start({ models: models.map(({ bytes, name }) => ({ bytes, name })), photo: photoBytes, photoPixels, options, scoreColumns });
    });
  }

  // ---- on the main thread ----

  #startOnMain() {
    Object.assign(this.figures, newFigures("main"));
    this.#session = null;
    try {
      this.#session = mainSession(this.fp, this.inputs);
    } catch (e) {
      this.#fail(`Cannot start: ${errorText(e)}`);
      return;
    }
    this.#last = performance.now();
    this.#frame = requestAnimationFrame(() => this.#mainFrame());
  }

  /** @param {RunProgress} p @returns {Record<string, number>} */
  #stageTimes(p) {
    const now = performance.now();
    this.#marks[this.#lastStage] = (this.#marks[this.#lastStage] ?? 0) + (now - this.#last);
    this.#last = now; this.#lastStage = p.stage;
    return this.#marks;
  }

  /** A slice of work and the drawing, once per animation frame. */
  #mainFrame() {
    const s = this.#session;
    if (this.#state !== "running" || s?.mode !== "main") return;
    const t0 = performance.now();
    try {
      const stage = this.latest?.progress.stage ?? "image";
      const p = s.step(FRAME_BUDGET_MS);
      this.#slice(performance.now() - t0, stage);
      this.latest = { progress: p, stageTimes: this.#stageTimes(p), candidates: s.candidates(), kernels: s.kernels() };
      this.onProgress(this);
      this.#draw(performance.now() - t0);
      if (p.modelFinished && !p.finished) { this.#marks = {}; this.#lastStage = "image"; } // the next model's bars start afresh
      if (p.finished) { this.#done(s.result()); return; }
      this.#frame = requestAnimationFrame(() => this.#mainFrame());
    } catch (e) {
      this.#fail(`Detection failed: ${errorText(e)}`);
    }
  }
}
