// @ts-check
// The page's test hooks: what it shows, as data, for tests, scripts and curious users, under one
// object, `window.finepose`. The modules write their part here and read nothing back: the page
// works the same without anyone looking. README's URL API also promises `window.fineposeResult`
// (the detections when done), kept as an alias of `window.finepose.result`.

/**
 * @typedef {object} Outline  The pose view's outline (main.js), as last drawn.
 * @property {import("finepose").SizedPose} pose  the slider pose, working pixels
 * @property {number[]} segments  `[x0, y0, x1, y1, ...]`, working pixels
 * @property {number} width  the canvas's (working) size
 * @property {number} height
 */

/**
 * @typedef {object} Hits  The hits view as last drawn (detect.js).
 * @property {number} k  each point's best k shown
 * @property {number} hits  hits drawn
 * @property {number} points  the model's interest points
 * @property {number} templates  template pictures in the panel
 */

/**
 * @typedef {object} Hooks
 * @property {import("finepose").Detections | undefined} result  the last run's detections (the CLI's
 *   JSON, parsed) once done; undefined while running or after new inputs
 * @property {Outline | undefined} outline  the pose view's outline
 * @property {import("./run.js").RunFigures | undefined} steps  the last run's figures (run.js)
 * @property {Record<string, Record<string, number>> | undefined} work  the running (or last) run's
 *   kernel work per stage, as its bars show it (wasm `Detector.work()`)
 * @property {typeof import("./run.js").spareFigures | undefined} spare  the worker made ahead for the
 *   next run and its warm-up (run.js)
 * @property {Promise<void>} drawing  settles when the view last asked for is drawn
 * @property {Record<string, number>} viewTimes  each view's last time from its request to its pixels, ms
 * @property {Hits | undefined} hits  the hits view as last drawn
 * @property {number | undefined} foundConfidence  the confidence at or above which a detection is "found"
 * @property {object | undefined} label  the labelling tool's state (label.js)
 * @property {import("./teach.js").TeachHooks | undefined} teach  what the teaching panel shows (teach.js)
 */

/** @type {Hooks} */
export const hooks = {
  result: undefined,
  outline: undefined,
  steps: undefined,
  spare: undefined,
  work: undefined,
  drawing: Promise.resolve(),
  viewTimes: {},
  hits: undefined,
  foundConfidence: undefined,
  label: undefined,
  teach: undefined,
};

Object.defineProperty(window, "finepose", { value: hooks, enumerable: true });
Object.defineProperty(window, "fineposeResult", { get: () => hooks.result, enumerable: true });
