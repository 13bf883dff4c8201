// @ts-check
// What a stage view draws, read from a detection session: the page asks for one view at a time (a
// request naming the view and its settings) and draws the answer. The session's worker
// (session-worker.js) answers from its Detector and transfers the arrays; the main-thread fallback
// (detect.js) calls the same function on its own Detector. Every array here is a fresh copy out of
// wasm memory, so its buffer can be transferred as it is.

// The distance (pixels) at which the distance heat map is palest.
const DISTANCE_CAP_PX = 40;
// The colour of the superpixel boundaries (RGBA), drawn over the photo.
/** @type {[number, number, number, number]} */
const BOUNDARY_RGBA = [255, 230, 0, 255];

/**
 * @typedef {any} ViewData  A view's answer, `data` below: its shape is the view's (`{rgba}`,
 *   `{segments}`, `{outlines}`, the hits' object, or a Detector's teaching answer), so the page reads
 *   it by the view it asked for. (Typed as any on purpose: a union keyed by the view name would need a
 *   request type per view; the painters know the shapes they asked for.)
 */

/**
 * @typedef {object} ViewRequest  What the page asks a session for: view `view` at the working size,
 * and per view:
 * @property {string} view
 * @property {number} width
 * @property {number} height
 * @property {number} [model]  which model's session (its index; default the current one)
 * @property {number} [k]  hits: each point's best k
 * @property {{width: number, height: number} | null} [overview]  hits: the size of the panel's model
 *   view, or null when the page has it drawn
 * @property {string} [templatesKey]  hits: the key of the template pictures the page shows
 * @property {number} [cell]  hits: pixels per HOG cell in the template pictures
 * @property {number} [angle]  novel: degrees
 * @property {number} [candidates]  candidates: how many outlines
 * @property {number} [rank]  result, normals, novel, searchErrors: which reported detection (default
 *   0, the best; a result view asked for a rank draws that detection's outline or nothing)
 * @property {import("finepose").Pose} [pose]  the teaching requests of a finished run (teach.js):
 *   `poseTerms`, `poseTermsQuick` (the terms one render gives) and `snap`, working pixels; also
 *   `candidateTerms`, `searchErrors` and `walkCounts`
 */

/**
 * The data of view `req.view` of detector `d` (its model `model`), with the buffers to transfer:
 * `{data, transfer}`. `data` is null when the view has nothing yet (its stage not reached); its
 * shape is the view's (a plain object of typed arrays, or the Detector's teaching answers).
 * @param {import("finepose").Detector} d
 * @param {import("finepose").Model} model
 * @param {ViewRequest} req
 * @returns {{data: ViewData, transfer: Transferable[]}}
 */
export function viewData(d, model, req) {
  const { view, width, height } = req;
  /** @param {Uint8Array | undefined | null} x */
  const rgba = (x) => (x ? { data: { rgba: x }, transfer: [x.buffer] } : { data: null, transfer: [] });
  switch (view) {
    case "edges":
    case "inhibited-edges": {
      const e = view === "edges" ? d.plainEdgeMap() : d.inhibitedEdgeMap();
      if (!e) return rgba(null);
      const out = new Uint8Array(4 * width * height);
      for (let i = 0; i < e.length; i++) {
        const v = e[i] ? 255 : 0;
        out[4 * i] = v; out[4 * i + 1] = v; out[4 * i + 2] = v; out[4 * i + 3] = 255;
      }
      return rgba(out);
    }
    case "hog": return rgba(d.hogGlyphs());
    case "distance": return rgba(d.distanceMap(DISTANCE_CAP_PX));
    case "lbp": return rgba(d.lbpMap());
    case "superpixels": return rgba(d.superpixelBoundaries(...BOUNDARY_RGBA));
    case "normals": return rgba(d.normalMap(req.rank ?? 0));
    case "novel": return rgba(d.novelView(req.rank ?? 0, need(req.angle, "angle")));
    case "hough": {
      const segments = d.houghSegments();
      return segments ? { data: { segments }, transfer: [segments.buffer] } : rgba(null);
    }
    case "hits": return hitsData(d, req);
    // Teaching (teach.js), once finished: plain objects, nothing to transfer but Fig. 7's errors.
    case "poseTerms": return { data: d.scorePose(need(req.pose, "pose")), transfer: [] };
    case "poseTermsQuick": return { data: d.quickPoseTerms(need(req.pose, "pose")), transfer: [] };
    case "snap": return { data: d.snapPose(need(req.pose, "pose")), transfer: [] };
    case "candidateTerms": return { data: d.candidateTerms(), transfer: [] };
    case "walkCounts": return { data: d.walkCounts(), transfer: [] };
    case "searchErrors": {
      const errors = d.searchErrors(req.rank ?? 0);
      return { data: { errors }, transfer: [errors.buffer] };
    }
    case "candidates":
    case "result": {
      // Outlines as [k, x0, y0, x1, y1 (k times), k, ...], best first: the reported best detection
      // once finished (result), the best-scored candidates so far while running.
      // While running, the best verified detection so far (once there is one) comes first.
      const best = view === "result" ? d.detectionOutline(model, req.rank ?? 0) : null;
      let flat;
      if (view === "result" && req.rank !== undefined && !best) flat = new Float32Array(0);
      else if (best) {
        flat = new Float32Array(best.length + 1);
        flat[0] = best.length / 4;
        flat.set(best, 1);
      } else {
        const rest = d.candidateOutlines(model, view === "result" ? 1 : need(req.candidates, "candidates"));
        const verified = view === "result" ? new Float32Array(0) : d.bestSoFarOutline(model);
        if (verified.length) {
          flat = new Float32Array(1 + verified.length + rest.length);
          flat[0] = verified.length / 4;
          flat.set(verified, 1);
          flat.set(rest, 1 + verified.length);
        } else flat = rest;
      }
      return { data: { outlines: flat }, transfer: [flat.buffer] };
    }
    default: return rgba(null);
  }
}

/**
 * A request's field that its view needs; throws (the request is refused) without it.
 * @template T
 * @param {T | undefined} x
 * @param {string} field
 * @returns {T}
 */
function need(x, field) {
  if (x === undefined) throw new Error(`the view request has no ${field}`);
  return x;
}

/**
 * @typedef {object} HitsData  The hits view's answer.
 * @property {Float32Array} hits  each point's best k hits, `[x, y, point, score, ...]`
 * @property {number} points  the model's interest points
 * @property {{shade: Uint8Array, uv: Float64Array, width: number, height: number} | null} overview
 *   the model at the overview pose and its points projected (`[u, v, visible, ...]`)
 * @property {{point: number, info: import("finepose").TemplateInfo, picture: Uint8Array}[] | null} templates
 * @property {string | undefined} templatesKey  the key of the template pictures (new ones, or the page's)
 */

/**
 * The hits view: each point's best `k` hits `[x, y, point, score, ...]`, the number of points, and
 * for the panel, when the page asks or they changed: the model at the overview pose with its points
 * projected (`overview`), and each point's template as a picture (`templates`, under `templatesKey`).
 * @param {import("finepose").Detector} d
 * @param {ViewRequest} req
 * @returns {{data: HitsData, transfer: Transferable[]}}
 */
function hitsData(d, req) {
  const hits = d.hitsPerPoint(need(req.k, "k"));
  const points = d.pointCount();
  /** @type {Transferable[]} */
  const transfer = [hits.buffer];
  /** @type {HitsData} */
  const data = { hits, points, overview: null, templates: null, templatesKey: req.templatesKey };
  if (req.overview && points > 0) {
    const { width: w, height: h } = req.overview;
    const shade = d.overviewShade(w, h);
    const uv = d.overviewPoints(w, h);
    data.overview = { shade, uv, width: w, height: h };
    transfer.push(shade.buffer, uv.buffer);
  }
  // Each point's template: there once the detectors are trained, its cluster final once the
  // correspondences are (the number of hits says which).
  const key = `${points}:${d.correspondences().length}:${d.templateInfo(0) ? 1 : 0}`;
  if (points > 0 && key !== req.templatesKey) {
    data.templatesKey = key;
    /** @type {NonNullable<HitsData["templates"]>} */
    const templates = [];
    data.templates = templates;
    for (let p = 0; p < points; p++) {
      const info = d.templateInfo(p);
      const picture = info && d.templatePicture(p, need(req.cell, "cell"));
      if (!info || !picture) continue;
      templates.push({ point: p, info, picture });
      transfer.push(picture.buffer);
    }
  }
  return { data, transfer };
}
