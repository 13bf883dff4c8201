// @ts-check
// A run of several models on one photo, one after the other: a Detector per model, stepped by the
// caller (the session's worker, session-worker.js, or the page's main-thread fallback, detect.js),
// each kept once finished so that its views can still be drawn. When the last has finished (or a
// Stop ends the run), the models' detections are merged by the core's rule (wasm mergeDetections,
// the one `finepose detect` applies with several --model: one object region is explained by one
// model, the better-scored wins). With one model the run is exactly that model's Detector.
//
// The wasm module `fp` is the caller's (each side has its own instance), and so are the models and
// the photo: every Detector is made at the start (each keeps its own copy of the photo, so the
// caller may free or replace its photo at once); a Detector does no work before its first step.

/** What `scoreTerms` is asked per model when several are merged (every reported detection). */
const ALL_REPORTED = 100;

/** @typedef {import("finepose").StandIn} StandIn */
/** @typedef {import("finepose").Detection} Detection */

/**
 * @typedef {import("finepose").Progress & {model: number, models: number, modelFinished: boolean}} RunProgress
 *   a Detector's progress, with `model` (the current model's index), `models` (how many),
 *   `modelFinished` (that model's end) and `finished` once every model has finished
 */

/**
 * @typedef {object} Outcome  A run's outcome (`outcome()`).
 * @property {string} result  the detections JSON
 * @property {{names: string[], weights: number[], detections: import("./terms.js").ScoreColumn[]}} scores
 *   the score terms of the top detections (ranks in that JSON; several models: each naming its model)
 * @property {StandIn | null | (StandIn | null)[]} standIn  one model: its own, else one per model
 * @property {number[]} shown  for each model, the rank in its own result of its best detection that
 *   the merge kept (-1: none kept)
 */

/** @typedef {{result: string, scores: import("finepose").ScoreTerms, standIn: StandIn | null}} Part */

export class ModelRun {
  /**
   * `models`: [{model: fp.Model, name}] in run order; `options`: the Detectors'; `scoreColumns`:
   * how many detections the score table shows. Throws what a Detector's constructor throws.
   * @param {typeof import("finepose")} fp
   * @param {{model: import("finepose").Model, name: string}[]} models
   * @param {import("finepose").Photo} photo
   * @param {import("finepose").DetectorOptions} options
   * @param {number} scoreColumns
   */
  constructor(fp, models, photo, options, scoreColumns) {
    this.fp = fp;
    this.models = models;
    this.scoreColumns = scoreColumns;
    /** @type {import("finepose").Detector[]} */
    this.detectors = [];
    try {
      for (const m of models) this.detectors.push(new fp.Detector(m.model, photo, options));
    } catch (e) {
      this.free();
      throw e;
    }
    /** @type {Part[]} each finished (or stopped) model's */
    this.parts = [];
    this.current = 0;
    this.ended = false;
  }

  get count() { return this.models.length; }

  /** The Detector of model `i` (default: the current one). */
  detector(i = this.current) { return this.detectors[i]; }

  /** Model `i`'s handle (default: the current one). */
  model(i = this.current) { return this.models[i].model; }

  /**
   * Works about `budgetMs` on the current model: its progress, with `model` (its index), `models`
   * (how many), `modelFinished` (that model's end) and `finished` once every model has finished. A model that finishes is recorded and
   * the next call steps the next one.
   * @param {number} budgetMs
   * @returns {RunProgress}
   */
  step(budgetMs) {
    const i = this.current;
    const p = this.detector(i).step(budgetMs);
    const out = { ...p, model: i, models: this.count, modelFinished: p.finished, finished: false };
    if (p.finished) {
      this.parts[i] = this.part(i, /** @type {string} a finished Detector has its result */ (this.detector(i).result()));
      if (i + 1 < this.count) this.current = i + 1; else { this.ended = true; out.finished = true; }
    }
    return out;
  }

  /**
   * Model `i`'s finished (or stopped) result JSON, its score terms and stand-in.
   * @param {number} i
   * @param {string} result
   * @returns {Part}
   */
  part(i, result) {
    const d = this.detector(i);
    const n = this.count === 1 ? this.scoreColumns : ALL_REPORTED;
    return { result, scores: d.scoreTerms(n), standIn: d.standIn() };
  }

  /** How many candidates the current model's session has. */
  candidates() { return this.detector().candidateCount(); }

  /** The current model's kernel work so far per stage (wasm `Detector.work()`). */
  kernels() { return this.detector().work(); }

  /** Whether the current model's session has verified a detection yet (its best so far exists). */
  verified() { return this.detector().hasVerified(); }

  /**
   * Stop: ends the current model keeping what it has verified and skips the rest. Returns the
   * outcome (stopped), or null while nothing is verified and no earlier model has finished (the run
   * goes on). After an earlier model, a Stop before the current one verified anything ends the run
   * with the earlier models' detections.
   * @returns {Outcome | null}
   */
  stop() {
    if (this.ended) return this.outcome();
    const i = this.current;
    const result = this.detector(i).stop();
    if (result !== undefined) this.parts[i] = this.part(i, result);
    else if (i === 0) return null;
    this.ended = true;
    return this.outcome();
  }

  /**
   * The run's outcome: `{result, scores, standIn, shown}`: the detections JSON (one model: its own;
   * several: merged by the core's rule, `stopped` when a model was stopped or skipped), the score
   * terms of the top detections (ranks in that JSON), each model's stand-in (one model: its own,
   * else an array), and `shown`: for each model, the rank in its own result of its best detection
   * that the merge kept (-1: none kept), which the result view outlines.
   * @returns {Outcome}
   */
  outcome() {
    const names = this.models.map((m) => m.name);
    if (this.count === 1) {
      const [p] = this.parts;
      return { result: p.result, scores: p.scores, standIn: p.standIn, shown: [0] };
    }
    const done = this.parts.filter(Boolean);
    // Every model's name: fewer results than names means the rest were skipped (the merge is stopped).
    const result = this.fp.mergeDetections(done.map((p) => p.result), names);
    /** @type {Detection[]} */
    const merged = JSON.parse(result).detections;
    /** @type {Detection[][]} */
    const own = done.map((p) => JSON.parse(p.result).detections);
    // The merged detections are the models' own, unchanged: found again by model, score and pose.
    /** @param {Detection} d @returns {[number, number]} [its model, its rank in that model's result] */
    const ownRank = (d) => {
      const m = names.indexOf(d.model);
      const r = (own[m] ?? []).findIndex((x) => x.score === d.score && JSON.stringify(x.R) === JSON.stringify(d.R) && JSON.stringify(x.t) === JSON.stringify(d.t));
      return [m, r];
    };
    const shown = names.map((name) => {
      const d = merged.find((x) => x.model === name);
      return d ? ownRank(d)[1] : -1;
    });
    const s0 = done[0].scores;
    const detections = merged.slice(0, this.scoreColumns).flatMap((d, rank) => {
      const [m, r] = ownRank(d);
      const c = done[m]?.scores.detections.find((x) => x.rank === r);
      return c ? [{ ...c, rank, model: d.model }] : [];
    });
    // (The names and weights of the terms are the session's, the same for every model.)
    const scores = { names: s0.names, weights: s0.weights, detections };
    return { result, scores, standIn: this.models.map((_, i) => this.parts[i]?.standIn ?? null), shown };
  }

  /** Frees every Detector (after a panic a handle may refuse: it is dropped with the reference). */
  free() {
    for (const d of this.detectors) { try { d.free(); } catch { /* already unusable */ } }
    this.detectors = [];
  }
}
