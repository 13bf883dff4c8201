// @ts-check
// Painting a stage view: the photo, and over it (or instead) the data a run's session answered for
// the view (session-views.js) — edge maps, HOG glyphs, the distance heat map and LBP codes as
// pixels; Hough lines and candidate outlines as segments; superpixel boundaries, normals and the
// novel view as RGBA layers; the detectors' hits with their panel (the interest points on the model,
// each point's template). It asks for nothing and keeps no run: detect.js says what to paint.
import { strokeSegments } from "./draw.js";

/**
 * The colour of the `i`-th model of a run (the loaded models' order): its outline in the result
 * view, its swatch in the legend and the model list. The first is the one-model result's magenta.
 */
export const MODEL_COLOURS = ["#ff2bd6", "#00e676", "#ff9100", "#2979ff", "#ffea00", "#d500f9", "#00e5ff", "#ff1744"];
/** @param {number} i */
export function modelColour(i) { return MODEL_COLOURS[i % MODEL_COLOURS.length]; }

/**
 * The colour of 3D interest point `p`: its hits on the photo, its dot on the model, its template's frame.
 * @param {number} p
 */
export function pointColour(p) {
  return `hsl(${(p * 47) % 360} 90% 55%)`;
}

// The novel view's background (no photo behind it, as in Fig. 9).
const NOVEL_BACKGROUND = "#1b1f24";

/**
 * RGBA bytes as ImageData, without a copy.
 * @param {Uint8Array} rgba
 * @param {number} width
 * @param {number} height
 */
export function imageData(rgba, width, height) {
  // The core's arrays are copies out of wasm memory, each in an ArrayBuffer of its own (never shared).
  const buffer = /** @type {ArrayBuffer} */ (rgba.buffer);
  return new ImageData(new Uint8ClampedArray(buffer, rgba.byteOffset, rgba.length), width, height);
}

/** @typedef {import("./session-views.js").ViewRequest} ViewRequest */
/** @typedef {import("./session-views.js").ViewData} ViewData */
/** @typedef {import("./hooks.js").Hits} Hits */

export class ViewPainter {
  /**
   * Paints on `ctx` (the picture); the hits panel is `hitsModel` (the model at an overview pose) and
   * `hitsTemplates` (the template pictures).
   * @param {CanvasRenderingContext2D} ctx
   * @param {{hitsModel: HTMLCanvasElement, hitsTemplates: HTMLElement}} panel
   */
  constructor(ctx, { hitsModel, hitsTemplates }) {
    this.ctx = ctx;
    this.hitsModel = hitsModel;
    this.hitsTemplates = hitsTemplates;
    // An off-screen canvas for the RGBA layers the core draws (normals, novel view), composited over the photo.
    this.layer = document.createElement("canvas");
    this.layerCtx = /** @type {CanvasRenderingContext2D} */ (this.layer.getContext("2d"));
    // What the hits panel shows, so that it is drawn once per run, model and stage (not every redraw).
    /** @type {{owner: unknown, model: number, overview: boolean, templatesKey: string}} */
    this.panel = { owner: null, model: -1, overview: false, templatesKey: "" };
  }

  /**
   * What a hits view request of `owner`'s (a run's) model `model` says of the panel: the key of the
   * template pictures it shows, and the overview's size when it is not drawn yet (else null).
   * @param {unknown} owner
   * @param {number} model
   */
  hitsRequest(owner, model) {
    const same = this.panel.owner === owner && this.panel.model === model;
    return {
      templatesKey: same ? this.panel.templatesKey : "",
      overview: same && this.panel.overview ? null : { width: this.hitsModel.width, height: this.hitsModel.height },
    };
  }

  /**
   * The photo `image`, and over it (or instead) view `req.view` from its `data`; the photo alone
   * without data. `owner` and `model` say whose hits panel a hits view is. Returns the hits view's
   * counts (undefined for the other views).
   * @param {ImageData} image
   * @param {ViewRequest} req
   * @param {ViewData} data  the view's answer (session-views.js), or null
   * @param {unknown} owner
   * @param {number} model
   * @returns {Hits | undefined}
   */
  paint(image, req, data, owner, model) {
    const { ctx } = this;
    const { view, width, height } = req;
    ctx.putImageData(image, 0, 0);
    if (view === "hits") return this.#hits(req, data, owner, model);
    if (!data) return undefined; // its stage is not reached yet, or no result yet: the photo alone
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
      this.#layer(data.rgba, width, height, view === "normals" ? 0.85 : 1);
    } else if (view === "novel") {
      // Fig. 9: the model turned by the slider, textured from the photo, on a plain background.
      ctx.fillStyle = NOVEL_BACKGROUND;
      ctx.fillRect(0, 0, width, height);
      this.#layer(data.rgba, width, height, 1);
    } else {
      // The edge map, HOG glyphs, distance heat map and LBP codes replace the photo.
      ctx.putImageData(imageData(data.rgba, width, height), 0, 0);
    }
    return undefined;
  }

  /**
   * The result view of several models: the photo `image` and each model's outline (`[k, x0, y0, x1,
   * y1 (k times)]`, or nothing) in its colour.
   * @param {ImageData} image
   * @param {{model: number, outlines: Float32Array | undefined}[]} outlines
   */
  paintModelOutlines(image, outlines) {
    this.ctx.putImageData(image, 0, 0);
    for (const { model, outlines: flat } of outlines) {
      strokeSegments(this.ctx, flat ?? new Float32Array(0), { colour: modelColour(model), width: 2.5 }, 1);
    }
  }

  /**
   * The detectors' hits: each point's best k (the slider) as squares in the point's colour over the
   * photo, and the panel below the picture: the interest points on the model at an overview pose,
   * and each point's template as a picture.
   * @param {ViewRequest} req
   * @param {ViewData} data
   * @param {unknown} owner
   * @param {number} model
   * @returns {Hits | undefined}
   */
  #hits(req, data, owner, model) {
    const { ctx, panel } = this;
    if (panel.owner !== owner || panel.model !== model) {
      this.panel = { owner, model, overview: false, templatesKey: "" };
      this.hitsTemplates.replaceChildren();
      const m = /** @type {CanvasRenderingContext2D} */ (this.hitsModel.getContext("2d"));
      m.fillStyle = "#222";
      m.fillRect(0, 0, this.hitsModel.width, this.hitsModel.height);
    }
    if (!data) return undefined;
    const c = data.hits;
    for (let i = 0; i + 3 < c.length; i += 4) {
      ctx.fillStyle = pointColour(c[i + 2]);
      ctx.fillRect(c[i] - 2, c[i + 1] - 2, 5, 5);
    }
    if (data.overview) {
      const { shade, uv, width: w, height: h } = data.overview;
      const m = /** @type {CanvasRenderingContext2D} */ (this.hitsModel.getContext("2d"));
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
      this.panel.overview = true;
    }
    if (data.templates) {
      this.panel.templatesKey = data.templatesKey;
      const cell = req.cell ?? 0;
      this.hitsTemplates.replaceChildren(...data.templates.map(
        /** @param {{point: number, info: import("finepose").TemplateInfo, picture: Uint8Array}} t */
        ({ point: p, info, picture }) => {
          const side = info.cells * cell;
          const canvas = document.createElement("canvas");
          canvas.width = side;
          canvas.height = picture.length / 4 / side;
          /** @type {CanvasRenderingContext2D} */ (canvas.getContext("2d")).putImageData(imageData(picture, canvas.width, canvas.height), 0, 0);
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
    return { k: req.k ?? 0, hits: c.length / 4, points: data.points, templates: this.hitsTemplates.children.length };
  }

  /**
   * The RGBA layer `rgba` (working size) drawn over what is on the canvas.
   * @param {Uint8Array} rgba
   * @param {number} width
   * @param {number} height
   * @param {number} alpha
   */
  #layer(rgba, width, height, alpha) {
    const { ctx, layer } = this;
    if (layer.width !== width || layer.height !== height) { layer.width = width; layer.height = height; }
    this.layerCtx.putImageData(imageData(rgba, width, height), 0, 0);
    ctx.save();
    ctx.globalAlpha = alpha;
    ctx.drawImage(layer, 0, 0);
    ctx.restore();
  }
}
