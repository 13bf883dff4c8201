// @ts-check
// Teaching fine pose on the page (issue 29), once a run has finished: the score of the slider pose
// term by term, live, beside the best detection's (the core scores it with the code that verified
// the detections, in the session's worker); a snap (the refinement from the slider pose); the
// ablation of the score's terms on this photo's verified candidates; the paper's Fig. 7 for this
// photo (how far down the search's own order the first candidate near the detection came); and a
// guided walk through the stages (texts in walk.js). Every number comes from the wasm core; this
// module asks and draws.
import { WALK } from "./walk.js";
import { strokeSegments } from "./draw.js";
import { termCell, setTermCell } from "./terms.js";
import { hooks } from "./hooks.js";
import { byId } from "./dom.js";
import { errorText } from "./errors.js";

// The verification score's terms (VERIFY_NAMES of src/session/weights.rs, by index) in the groups
// the ablation toggles; the bias (18) always counts.
const GROUPS = [
  { id: "corr", label: "correspondences: inliers and Eq. 1's SVM score (L + D)", terms: [11, 12] },
  { id: "hog", label: "HOG (Eq. 6)", terms: [3, 4] },
  { id: "region", label: "region (Eq. 7)", terms: [5] },
  { id: "chamfer", label: "chamfer (Eq. 8)", terms: [6, 7, 8, 9] },
  { id: "texture", label: "texture (LBP χ²)", terms: [10] },
  { id: "coverage", label: "oriented edge coverage (finepose)", terms: [0, 1, 2, 13] },
  { id: "size", label: "projected size", terms: [14] },
  { id: "colour", label: "colour across the outline", terms: [15, 16, 17] },
];
// The paper's Table 1 rows, as groups of this score.
const PRESETS = [
  { id: "dl", label: "D + L", groups: ["corr"] },
  { id: "hog", label: "+ HOG", groups: ["corr", "hog"] },
  { id: "region", label: "+ Region", groups: ["corr", "hog", "region"] },
  { id: "full", label: "full", groups: GROUPS.map((g) => g.id) },
];
// How many of the ranked candidates the ablation lists.
const RANKED_SHOWN = 8;
// Fig. 7's thresholds (Eq. 9).
const THRESHOLDS = [0.1, 0.05];
// The slider ids whose values fix the slider pose (main.js builds them).
const SLIDER_IDS = /** @type {const} */ (["azimuth", "elevation", "roll", "distance", "focal", "x", "y"]);

/**
 * @typedef {object} TeachHooks  What the teaching panel shows (window.finepose.teach), for tests and
 *   curious users: the slider pose's live terms, the ablation's ranking, Fig. 7's figures, the walk's
 *   step and its steps, and the finished run's candidates, counts and search errors.
 * @property {Record<string, unknown> | null} live
 * @property {{groups: string[], order: number[], bestRank: number} | null} ranking
 * @property {{candidates: number, first: Record<string, number>} | null} fig7
 * @property {{step: number, id: string, view: string, text: string | null} | null} walk
 * @property {{id: string, view: string}[]} walkSteps
 * @property {import("finepose").CandidateTerms} [candidates]
 * @property {import("finepose").WalkCounts} [counts]
 * @property {number[]} [errors]
 */

/** @typedef {import("finepose").CandidateTerms["candidates"][number]} Candidate */
/** @typedef {import("finepose").Pose} Pose */

/**
 * @typedef {object} Teaching  The finished run the panel describes, and what it asked of it.
 * @property {import("./run.js").Run} run
 * @property {number} focus  the best detection's model
 * @property {string[]} models
 * @property {string} json
 * @property {import("finepose").Detections} det
 * @property {string} modelName  the focus model's name
 * @property {number} rank
 * @property {Set<string>} groups  the ablation's ticked groups
 * @property {import("finepose").CandidateTerms | null} candidates  once read
 * @property {import("finepose").WalkCounts | null} counts  once read
 * @property {Float64Array} [errors]  Fig. 7's: each search candidate's Eq. 9 to detection #1
 * @property {Candidate | null} [best]  the candidate reported as detection #1
 */

/**
 * Builds the teaching panel. `detection` is setupDetection's handle (its `teaching()` gives the
 * finished run: {run, focus, models}); `currentPose()` the slider pose (working pixels);
 * `redraw()` draws it. Returns {resultChanged(), poseChanged()} for the page to call.
 * @param {{fp: typeof import("finepose"), app: import("./main.js").App, ctx: CanvasRenderingContext2D,
 *   detection: ReturnType<typeof import("./detect.js").setupDetection>, currentPose: () => Pose, redraw: () => void}} page
 */
export function setupTeaching({ fp, app, ctx, detection, currentPose, redraw }) {
  const el = (/** @type {string} */ id) => byId(id, HTMLElement);
  const button = (/** @type {string} */ id) => byId(id, HTMLButtonElement);
  const ui = {
    box: el("teach"), liveTable: byId("teach-live-table", HTMLTableElement), liveNote: el("teach-live-note"),
    toDetection: button("teach-to-detection"), snap: button("teach-snap"), runFrom: button("teach-run-from"),
    groups: el("teach-groups"), presets: el("teach-presets"), ranking: el("teach-ranking"), rankNote: el("teach-rank-note"),
    plot: byId("teach-fig7", HTMLCanvasElement), fig7Note: el("teach-fig7-note"),
    walkStart: button("walk-start"), walk: el("walk"), walkTitle: el("walk-title"), walkText: el("walk-text"),
    walkEquation: el("walk-equation"), walkNext: el("walk-next"), walkPaper: el("walk-paper"), walkStep: el("walk-step"),
    walkBack: button("walk-back"), walkForward: button("walk-forward"), walkClose: button("walk-close"), stageView: byId("stage-view", HTMLSelectElement),
  };
  /** @type {Teaching | null} */
  let t = null;
  // The slider pose's request: one in flight at a time, the latest pose asked for next.
  let inflight = false, dirty = false, liveSeq = 0;
  // The exact pose the sliders were set to (their values are rounded to their steps): used while
  // the sliders still read those values.
  /** @type {{key: string, pose: Pose, what: string} | null} */
  let exact = null;
  // What the panel shows, for tests and curious users (window.finepose.teach).
  /** @returns {TeachHooks} */
  const empty = () => ({ live: null, ranking: null, fig7: null, walk: null, walkSteps: WALK.map((s) => ({ id: s.id, view: s.view })) });
  let shown = hooks.teach = empty();

  const sliderKey = () => SLIDER_IDS.map((id) => byId(`s-${id}`, HTMLInputElement).value).join(",");

  /** The finished run's session, if the slider model is its best detection's model. */
  function usable() {
    return t && app.model && t.modelName === app.modelName;
  }

  /**
   * Asks the finished run's session (of its focus model) for a view (session-views.js).
   * @param {Omit<import("./session-views.js").ViewRequest, "width" | "height">} req
   */
  function ask(req) {
    if (!t || !app.photo) return Promise.reject(new Error("no finished run"));
    const { run, focus } = t;
    return run.view({ ...req, model: focus, width: app.photo.width, height: app.photo.height });
  }

  // ---- The run changed ----

  /** A run finished (or its result was dropped): the panel shows it, or hides. */
  async function resultChanged() {
    const info = detection.teaching();
    stopWalk();
    exact = null;
    if (!info) { t = null; ui.box.hidden = true; shown = hooks.teach = empty(); return; }
    /** @type {import("finepose").Detections} */
    const det = JSON.parse(info.json);
    const modelName = info.models[info.focus];
    const rank = Math.max(0, det.detections.findIndex((d) => d.model === modelName));
    /** @type {Teaching} */
    const mine = t = { ...info, det, modelName, rank, candidates: null, counts: null, groups: new Set(GROUPS.map((g) => g.id)) };
    ui.box.hidden = false;
    try {
      /** @type {[import("finepose").CandidateTerms, {errors: Float64Array}, import("finepose").WalkCounts]} */
      const [terms, errors, counts] = await Promise.all([ask({ view: "candidateTerms" }), ask({ view: "searchErrors", rank: 0 }), ask({ view: "walkCounts" })]);
      if (t !== mine) return;
      Object.assign(mine, { candidates: terms, counts, errors: errors.errors });
      Object.assign(shown, { candidates: terms, counts, errors: Array.from(errors.errors) });
      mine.best = terms.candidates.find((c) => c.reported === 0) ?? null;
      showGroups();
      showRanking();
      showFig7();
      showLive(null);
    } catch (e) {
      if (t === mine) ui.liveNote.textContent = `The teaching views could not be read: ${errorText(e)}`;
    }
  }

  // ---- 1. The slider pose's score, live ----

  /**
   * The slider pose moved: its terms are asked for in two answers, the terms one render gives
   * (quick: coverages, size, colour, inliers) and then all of them (G(P) and the SVM score too),
   * one request in flight at a time; a newer pose skips the older one's full answer.
   */
  function poseChanged() {
    if (!usable() || !t?.best) return;
    dirty = true;
    if (!inflight) pump();
  }

  async function pump() {
    inflight = true;
    const mine = t;
    try {
      while (dirty && t === mine) {
        dirty = false;
        const seq = ++liveSeq;
        const at = exact && exact.key === sliderKey() ? exact : null;
        const { R, t: tr, f } = at ? at.pose : currentPose();
        const pose = { R, t: tr, f };
        const what = at ? at.what : "";
        const quick = await ask({ view: "poseTermsQuick", pose });
        if (t !== mine) return;
        showLive(quick, what, seq);
        if (dirty) continue; // the pose moved on: its quick answer first
        const full = await ask({ view: "poseTerms", pose });
        if (t === mine && seq === liveSeq) showLive(full, what, seq);
      }
    } catch (e) {
      if (t === mine) ui.liveNote.textContent = `The slider pose could not be scored: ${errorText(e)}`;
    } finally {
      inflight = false;
    }
  }

  /**
   * Sets the sliders to `pose` (working pixels), remembering it exactly; `what` names it.
   * @param {Pose} pose
   * @param {string} what
   */
  function setSliders(pose, what) {
    if (!app.photo || !app.model) return;
    const s = app.photo.scale;
    const v = fp.viewFromPose(app.model, pose, app.photo.width, app.photo.height);
    const values = { azimuth: v.azimuth, elevation: v.elevation, roll: v.roll, distance: v.distance, focal: v.focal / s, x: v.x / s, y: v.y / s };
    for (const id of SLIDER_IDS) byId(`s-${id}`, HTMLInputElement).value = String(values[id]);
    ui.stageView.value = "pose";
    redraw();
    exact = { key: sliderKey(), pose, what };
    poseChanged();
  }

  /**
   * The live table: the slider pose's terms (when scored) beside the best detection's. Built once
   * per set of columns, then updated in place (a slider move changes numbers and bar widths only).
   */
  /**
   * @param {import("finepose").PoseTerms | null} terms
   * @param {string} [what]  what the slider pose is ("detection #1", "the snapped pose"), or ""
   * @param {number} [seq]  the request's number
   */
  function showLive(terms, what = "", seq = liveSeq) {
    const bestCandidate = t?.best;
    if (!t?.candidates || !bestCandidate) return;
    const { names, weights } = t.candidates;
    const best = bestCandidate.features.map((x, i) => x * weights[i]);
    /** @type {{label: string, terms: number[], score: number | null}[]} */
    const cols = [...(terms ? [{ label: "slider pose", terms: terms.terms, score: terms.score }] : []), { label: "#1", terms: best, score: bestCandidate.score }];
    const scale = Math.max(1e-9, ...names.slice(0, -1).map((_, i) => Math.max(...cols.map((c) => Math.abs(c.terms[i])))));
    if (ui.liveTable.dataset.cols !== String(cols.length)) {
      const head = document.createElement("tr");
      head.innerHTML = `<th scope="col">term</th>${cols.map((c) => `<th scope="col">${c.label}</th>`).join("")}`;
      const rows = names.map((name, i) => {
        const tr = document.createElement("tr");
        const th = document.createElement("th");
        th.scope = "row";
        th.textContent = name;
        th.title = `weight ${weights[i].toFixed(3)}`;
        tr.append(th, ...cols.map((_, k) => termCell(k === 0 && terms ? "live" : "best")));
        return tr;
      });
      const total = document.createElement("tr");
      total.className = "total";
      total.innerHTML = `<th scope="row">score</th>${cols.map(() => "<td><span></span></td>").join("")}`;
      ui.liveTable.replaceChildren(head, ...rows, total);
      ui.liveTable.dataset.cols = String(cols.length);
    }
    const trs = ui.liveTable.rows;
    const pending = new Set(terms?.pending ?? []);
    names.forEach((name, i) => cols.forEach((c, k) => {
      const wait = k === 0 && pending.has(i);
      const feature = weights[i] ? c.terms[i] / weights[i] : 0;
      setTermCell(trs[i + 1].cells[k + 1], c.terms[i], scale, wait ? `${name}: computing…` : `${name}: feature ${feature.toFixed(3)} → ${c.terms[i].toFixed(4)}`, wait);
    }));
    cols.forEach((c, k) => { /** @type {ChildNode} */ (trs[names.length + 1].cells[k + 1].firstChild).textContent = c.score === null ? "…" : c.score.toFixed(3); });
    if (terms && terms.score === null) {
      ui.liveNote.textContent = `${what ? `At ${what}. ` : ""}${terms.inliers} correspondences agree with the slider pose; its G(P) terms follow…`;
      shown.live = { ...(shown.live ?? {}), quick: { terms: terms.terms, pending: terms.pending, inliers: terms.inliers }, partialSeq: seq };
    } else if (terms && terms.score !== null) {
      const gap = terms.score - bestCandidate.score;
      ui.liveNote.textContent = `${what ? `At ${what}. ` : ""}The slider pose scores ${terms.score.toFixed(3)}, `
        + `${Math.abs(gap) < 5e-4 ? "the same as" : gap < 0 ? `${(-gap).toFixed(3)} below` : `${gap.toFixed(3)} above`} detection #1; `
        + `${terms.inliers} correspondences agree with it.`;
      shown.live = { terms: terms.terms, features: terms.features, score: terms.score, inliers: terms.inliers, atDetection: what, best, bestScore: bestCandidate.score, seq };
    } else ui.liveNote.textContent = "Move the pose sliders (or set them to detection #1) to score the slider pose by term.";
  }

  ui.toDetection.addEventListener("click", () => { if (usable() && t?.best) setSliders(t.best.pose, "detection #1"); });
  ui.snap.addEventListener("click", () => {
    if (!usable()) return;
    const { R, t: tr, f } = exact && exact.key === sliderKey() ? exact.pose : currentPose();
    const mine = t;
    ui.snap.disabled = true;
    ask({ view: "snap", pose: { R, t: tr, f } }).then((p) => { if (t === mine) setSliders(p, "the snapped pose"); },
      (e) => { ui.liveNote.textContent = `Snap failed: ${errorText(e)}`; }).finally(() => { ui.snap.disabled = false; });
  });
  ui.runFrom.addEventListener("click", () => {
    if (!app.model || !app.photo) return;
    const { R, t: tr, f } = exact && exact.key === sliderKey() ? exact.pose : currentPose();
    detection.start({ initial: { R, t: tr, f } });
  });

  // ---- 3. The ablation ----

  function showGroups() {
    const groups = t?.groups;
    if (!groups || !t) return;
    const mine = t;
    ui.groups.replaceChildren(...GROUPS.map((g) => {
      const label = document.createElement("label");
      label.className = "check";
      const box = document.createElement("input");
      box.type = "checkbox";
      box.checked = groups.has(g.id);
      box.dataset.group = g.id;
      box.addEventListener("change", () => {
        if (box.checked) mine.groups.add(g.id); else mine.groups.delete(g.id);
        showRanking(true);
      });
      label.append(box, ` ${g.label}`);
      return label;
    }));
    ui.presets.replaceChildren(...PRESETS.map((p) => {
      const b = document.createElement("button");
      b.type = "button";
      b.textContent = p.label;
      b.dataset.preset = p.id;
      b.addEventListener("click", () => {
        const ticked = mine.groups = new Set(p.groups);
        for (const box of ui.groups.querySelectorAll("input")) box.checked = ticked.has(box.dataset.group ?? "");
        showRanking(true);
      });
      return b;
    }));
  }

  /** The verified candidates ranked by the score with only the ticked groups' terms (and the bias). */
  function ranked() {
    if (!t?.candidates) return [];
    const { weights, candidates } = t.candidates;
    const on = new Set([weights.length - 1]);
    for (const g of GROUPS) if (t.groups.has(g.id)) for (const i of g.terms) on.add(i);
    return candidates
      .map((c, index) => ({ index, reported: c.reported, full: c.score, score: c.features.reduce((s, x, i) => s + (on.has(i) ? x * weights[i] : 0), 0) }))
      .sort((a, b) => b.score - a.score || a.index - b.index);
  }

  /** The ranking list under the ticked groups; `draw`: its best outlined over the photo too. */
  function showRanking(draw = false) {
    if (!t) return;
    const order = ranked();
    const bestAt = order.findIndex((c) => c.reported === 0);
    ui.ranking.replaceChildren(...order.slice(0, RANKED_SHOWN).map((c) => {
      const li = document.createElement("li");
      li.dataset.index = String(c.index);
      li.dataset.reported = String(c.reported);
      const who = c.reported === 0 ? "detection #1" : c.reported > 0 ? `detection #${c.reported + 1}` : "not reported (a near-duplicate or below the top)";
      li.textContent = `candidate ${c.index + 1}: ${c.score.toFixed(3)} — ${who}`;
      if (c.reported === 0) li.className = "best";
      return li;
    }));
    ui.rankNote.textContent = `With these terms, detection #1 (the full score's best) ranks ${bestAt + 1} of ${order.length} verified candidates.`;
    shown.ranking = { groups: [...t.groups], order: order.map((c) => c.index), bestRank: bestAt + 1 };
    if (draw) drawAblation(order);
  }

  /**
   * Over the photo: detection #1 (magenta) and the ablated score's best (orange, when another).
   * @param {ReturnType<typeof ranked>} order
   */
  function drawAblation(order) {
    if (!usable() || !app.image || !order.length) return;
    const { photo, viewer, model } = app;
    if (!t?.candidates || !photo || !viewer || !model) return;
    const { candidates } = t.candidates;
    const { width, height } = photo;
    /** @param {Pose} pose @param {string} colour @param {number[]} dash */
    const outline = (pose, colour, dash) => {
      const seg = viewer.outline(model, { R: pose.R, t: pose.t, f: pose.f }, width, height);
      strokeSegments(ctx, seg, { colour, width: 2.5, dash });
    };
    ctx.putImageData(app.image, 0, 0);
    if (t.best) outline(t.best.pose, "#ff2bd6", []);
    const top = candidates[order[0].index];
    if (top !== t.best) outline(top.pose, "#ff9100", [6, 4]);
  }

  // ---- 4. Fig. 7 on this photo ----

  function showFig7() {
    const e = t?.errors;
    const c = ui.plot.getContext("2d");
    if (!e || !c) return;
    const { width: W, height: H } = ui.plot;
    const pad = { l: 44, r: 10, t: 10, b: 30 };
    c.fillStyle = "#fff";
    c.fillRect(0, 0, W, H);
    const firsts = THRESHOLDS.map((th) => e.findIndex((x) => x < th));
    shown.fig7 = { candidates: e.length, first: Object.fromEntries(THRESHOLDS.map((th, k) => [th, firsts[k] + 1])) };
    if (!e.length) { ui.fig7Note.textContent = "The search made no candidates."; return; }
    // x: rank (log), y: the best Eq. 9 among the first k candidates (log, 0.001 to 1).
    const xs = (/** @type {number} */ k) => pad.l + (W - pad.l - pad.r) * Math.log10(k) / Math.log10(Math.max(10, e.length));
    const ys = (/** @type {number} */ v) => pad.t + (H - pad.t - pad.b) * (1 - (Math.log10(Math.min(1, Math.max(1e-3, v))) + 3) / 3);
    c.strokeStyle = "#ccd";
    c.fillStyle = "#556";
    c.font = "11px system-ui, sans-serif";
    for (const v of [1e-3, 1e-2, 0.1, 1]) { c.beginPath(); c.moveTo(pad.l, ys(v)); c.lineTo(W - pad.r, ys(v)); c.stroke(); c.fillText(String(v), 4, ys(v) + 4); }
    for (let k = 1; k <= e.length; k *= 10) c.fillText(String(k), xs(k) - 4, H - pad.b + 14);
    c.fillText("candidates of the search, in its order (log)", pad.l + 40, H - 4);
    for (const [k, th] of THRESHOLDS.entries()) {
      c.strokeStyle = k ? "#2f9e6b" : "#d0573f";
      c.setLineDash([4, 3]);
      c.beginPath(); c.moveTo(pad.l, ys(th)); c.lineTo(W - pad.r, ys(th)); c.stroke();
      c.setLineDash([]);
    }
    // Each candidate's own error, a dot; the line the best so far.
    c.fillStyle = "rgba(80, 90, 110, 0.35)";
    e.forEach((v, i) => c.fillRect(xs(i + 1) - 1, ys(v) - 1, 2.5, 2.5));
    c.strokeStyle = "#2563eb";
    c.lineWidth = 2;
    c.beginPath();
    let best = Infinity;
    e.forEach((v, i) => { best = Math.min(best, v); const x = xs(i + 1), y = ys(best); if (i) c.lineTo(x, y); else c.moveTo(x, y); });
    c.stroke();
    c.lineWidth = 1;
    const say = (/** @type {number} */ th, /** @type {number} */ k) => (k < 0 ? `none within ${th}` : `the first within ${th} is candidate ${k + 1}`);
    ui.fig7Note.textContent = `Of the search's ${e.length} candidates (by inliers, then D), ${THRESHOLDS.map((th, k) => say(th, firsts[k])).join(", ")} `
      + `of detection #1 (Eq. 9; the detection stands in for the truth). The dots are each candidate's error, the line the best among the first k, as the paper's Fig. 7 counts recall.`;
  }

  // ---- 2. The guided walk ----

  let walkAt = -1;

  /** `text` with the run's counts filled in for `{points}`, `{hits}`, ... @param {string} text */
  function fill(text) {
    const counts = /** @type {Record<string, number> | null | undefined} */ (t?.counts);
    return text.replace(/\{(\w+)\}/g, (m, k) => (counts && k in counts ? Number(counts[k]).toLocaleString("en") : m));
  }

  /** @param {number} i */
  function showWalk(i) {
    walkAt = Math.max(0, Math.min(WALK.length - 1, i));
    const s = WALK[walkAt];
    ui.walk.hidden = false;
    ui.walkTitle.textContent = s.title;
    ui.walkText.textContent = fill(s.text);
    ui.walkEquation.textContent = s.equation;
    ui.walkNext.textContent = fill(s.next);
    ui.walkPaper.textContent = `The paper: ${s.paper}`;
    ui.walkStep.textContent = `${walkAt + 1} of ${WALK.length}`;
    ui.walkBack.disabled = walkAt === 0;
    ui.walkForward.disabled = walkAt === WALK.length - 1;
    ui.stageView.value = s.view;
    ui.stageView.dispatchEvent(new Event("change"));
    shown.walk = { step: walkAt, id: s.id, view: s.view, text: ui.walkText.textContent };
  }

  function stopWalk() {
    walkAt = -1;
    ui.walk.hidden = true;
    shown.walk = null;
  }

  ui.walkStart.addEventListener("click", () => {
    if (!t) return;
    showWalk(0);
    ui.walk.scrollIntoView({ block: "nearest" });
  });
  ui.walkBack.addEventListener("click", () => showWalk(walkAt - 1));
  ui.walkForward.addEventListener("click", () => showWalk(walkAt + 1));
  ui.walkClose.addEventListener("click", stopWalk);

  return { resultChanged, poseChanged };
}
