// @ts-check
// The page: loads inputs, schedules work and draws. It holds no vision logic: every number that
// matters (poses, projections, outlines) comes from the wasm core.
import init, * as fp from "../pkg/finepose.js";
import { setupDetection, modelColour } from "./detect.js";
import { setupLabel } from "./label.js";
import { setupTeaching } from "./teach.js";
import { strokeSegments } from "./draw.js";
import { hooks } from "./hooks.js";
import { $, byId } from "./dom.js";
import { errorText } from "./errors.js";

// One table for the pose sliders: id, label, min, max, step, default. x/y are in photo pixels.
/** @type {[string, string, number, number, number, number][]} */
const SLIDERS = [
  ["azimuth", "Azimuth °", -180, 180, 0.5, 30],
  ["elevation", "Elevation °", -10, 89, 0.5, 20],
  ["roll", "Roll °", -30, 30, 0.1, 0],
  ["distance", "Distance m", 0.3, 20, 0.01, 3],
  ["focal", "Focal px", 100, 4000, 1, 700],
  ["x", "Image x px", 0, 640, 1, 320],
  ["y", "Image y px", 0, 480, 1, 240],
];
// The bundled pair and the slider settings that lay the outline over it (made by
// `finepose outline --view-of` from the scene's ground truth).
const DEFAULT_PAIR = "assets/default.json";

/** A pose slider's input (`s-ID`). @param {string} id */
const sliderInput = (id) => byId(`s-${id}`, HTMLInputElement);
const canvas = byId("view", HTMLCanvasElement);
const ctx = /** @type {CanvasRenderingContext2D} */ (canvas.getContext("2d"));
// models are the loaded models in run order, [{model, name, bytes}] (Run finds each, one after the
// other); model, modelName and modelBytes are the active one's (the sliders' and the labelling tool's
// model: the last loaded, or the one picked in the list). The bytes are for the detection session's
// worker (which makes its own models and photo from them).
// focalGiven is a focal length given exactly (the URL, the bundled pair, the photo's Exif): the
// detection uses it as it is, not rounded to the slider's whole pixels, until the slider is moved.
/**
 * @typedef {object} App  The page's inputs, shared by its modules.
 * @property {{model: fp.Model, name: string, bytes: Uint8Array}[]} models
 * @property {fp.Model | null} model
 * @property {string} modelName
 * @property {Uint8Array | null} modelBytes
 * @property {fp.Photo | null} photo
 * @property {string} photoName
 * @property {Uint8Array | null} photoBytes  the photo's file, when the wasm decoder reads it
 * @property {{rgba: Uint8Array, width: number, height: number} | null} photoPixels  else the browser's pixels
 * @property {ImageData | null} image  the photo at its working size
 * @property {fp.Viewer | null} viewer
 * @property {number | null} focalGiven
 * @property {unknown} [standIn]  the last run's stand-in meshes (detect.js)
 */
/** @type {App} */
const app = { models: [], model: null, modelName: "", modelBytes: null, photo: null, photoName: "", photoBytes: null, photoPixels: null, image: null, viewer: null, focalGiven: null };

/**
 * The problem an error of the core states about the `what` “name” (its message without the name, which the page's sentence says).
 * @param {unknown} e @param {string} what @param {string} name
 */
function problem(e, what, name) {
  const m = errorText(e);
  const prefix = `the ${what} “${name}”: `;
  return m.startsWith(prefix) ? m.slice(prefix.length) : m;
}

const errorBox = byId("error", HTMLElement);

/** @param {string} message */
function showError(message) {
  document.body.dataset.error = message;
  errorBox.textContent = message;
  errorBox.hidden = false;
}

/**
 * The page's state (`document.body.dataset.state`): idle, running, done or error (`message` shown).
 * @param {string} state
 * @param {string} [message]
 */
function setState(state, message = "") {
  document.body.dataset.state = state;
  if (state === "error") {
    showError(message);
  } else {
    delete document.body.dataset.error;
    errorBox.hidden = true;
  }
}

/** @param {string} text */
function status(text) { byId("status", HTMLElement).textContent = text; }

/** @param {URLSearchParams} params */
function buildSliders(params) {
  const box = byId("pose", HTMLElement);
  for (const [id, label, min, max, step, value] of SLIDERS) {
    const row = document.createElement("label");
    row.className = "slider-row";
    row.innerHTML = `<span>${label}</span><input type="range" id="s-${id}" min="${min}" max="${max}" step="${step}"><output id="o-${id}"></output>`;
    box.append(row);
    const input = /** @type {HTMLInputElement} */ (row.querySelector("input"));
    input.value = String(params.has(id) ? params.get(id) : value);
    input.addEventListener("input", redraw);
    if (id === "focal") input.addEventListener("input", () => { app.focalGiven = null; });
  }
}

/** @param {string} id */
function slider(id) { return Number(sliderInput(id).value); }

/** @param {fp.Photo} photo @param {URLSearchParams} params */
function fitSlidersToPhoto(photo, params) {
  const [w, h] = [photo.originalWidth, photo.originalHeight];
  for (const [id, size] of /** @type {[string, number][]} */ ([["x", w], ["y", h]])) {
    const s = sliderInput(id);
    s.max = String(size);
    if (!params.has(id)) s.value = String(size / 2);
  }
  if (!params.has("focal")) sliderInput("focal").value = String(Math.round(Math.max(w, h) * 1.1));
}

/** The model and photo the page shows; throws before both are loaded (callers wait for them). */
function shown() {
  const { model, photo, image, viewer } = app;
  if (!model || !photo || !image || !viewer) throw new Error("no model and photo yet");
  return { model, photo, image, viewer };
}

/** The pose the sliders describe, computed by the core; in the photo's working pixels. */
function currentPose() {
  const { model, photo } = shown();
  const s = photo.scale;
  return fp.poseFromOrbit(model, {
    azimuth: slider("azimuth"), elevation: slider("elevation"), roll: slider("roll"),
    distance: slider("distance"), focal: slider("focal") * s,
    width: photo.width, height: photo.height, x: slider("x") * s, y: slider("y") * s,
  });
}

function redraw() {
  for (const [id] of SLIDERS) byId(`o-${id}`, HTMLOutputElement).value = sliderInput(id).value;
  if (!app.model || !app.photo) return;
  const { model, photo, image, viewer } = shown();
  const { width, height } = photo;
  if (canvas.width !== width || canvas.height !== height) { canvas.width = width; canvas.height = height; }
  ctx.putImageData(image, 0, 0);
  const pose = currentPose();
  const segments = viewer.outline(model, pose, width, height);
  strokeSegments(ctx, segments, { colour: "#00e5ff", width: Math.max(1.5, width / 400), cap: "round" });
  hooks.outline = { pose, segments: Array.from(segments), width, height };
}

/**
 * Fills the list `dl` with `rows` ([term, its value] each).
 * @param {HTMLElement} dl
 * @param {[string, string | number | undefined][]} rows
 */
function showInfo(dl, rows) {
  dl.replaceChildren(...rows.flatMap(([k, v]) => {
    const dt = document.createElement("dt"); dt.textContent = k;
    const dd = document.createElement("dd"); dd.textContent = v === undefined ? "" : String(v);
    return [dt, dd];
  }));
}

/**
 * Shows an error. A running detection goes on (its inputs are unchanged) and stays "running".
 * @param {string} message
 */
function fail(message) {
  if (detection?.isRunning()) { showError(message); return; }
  setState("error", message);
  status("");
}

/**
 * Loads a model and adds it to the list (one of the same name is replaced: the detections name a
 * model by its file name); it becomes the active model. Returns null, or on failure the message
 * (and the models stay as they were).
 */
function loadModel(/** @type {Uint8Array<ArrayBuffer>} */ bytes, /** @type {string} */ name) {
  let model;
  try {
    model = fp.Model.fromBytes(bytes, name);
  } catch (e) {
    return `Could not load the model “${name}”: ${problem(e, "model", name)}`;
  }
  const entry = { model, name, bytes };
  const k = app.models.findIndex((m) => m.name === name);
  if (k >= 0) {
    detection?.reset(); // a run or result on the main thread may still use the old handle
    app.models[k].model.free();
    app.models[k] = entry;
  } else app.models.push(entry);
  setActive(entry);
  return null;
}

/** @typedef {App["models"][number]} ModelEntry */

/**
 * Makes `entry` (of app.models) the active model: the sliders' outline, the labelling tool, the info panel.
 * @param {ModelEntry} entry
 */
function setActive(entry) {
  app.model = entry.model;
  app.modelName = entry.name;
  app.modelBytes = entry.bytes;
  const info = entry.model.info();
  const size = info.size.map((v) => v.toFixed(3)).join(" × ");
  showInfo(byId("model-info", HTMLElement), [
    ["file", entry.name], ["triangles", info.triangles.toLocaleString()], ["vertices", info.vertices.toLocaleString()],
    ["parts", info.parts], ["size", `${size} m`], ...info.notes.map((n) => /** @type {[string, string]} */ (["note", n])),
  ]);
  showModelList();
}

/** The list of loaded models: each with its colour, a button making it active and one removing it (not the last). */
function showModelList() {
  byId("model-list", HTMLElement).replaceChildren(...app.models.map((m, i) => {
    const li = document.createElement("li");
    li.dataset.model = m.name;
    const swatch = document.createElement("i");
    swatch.className = "swatch";
    swatch.style.background = modelColour(i);
    const name = document.createElement("button");
    name.type = "button";
    name.className = "name";
    name.textContent = m.name;
    name.title = "Show this model's outline at the slider pose (and label it)";
    name.setAttribute("aria-pressed", String(m.model === app.model));
    name.addEventListener("click", () => { if (m.model !== app.model) { setActive(m); ready(); } });
    const remove = document.createElement("button");
    remove.type = "button";
    remove.className = "remove";
    remove.textContent = "×";
    remove.title = `Remove ${m.name}`;
    remove.setAttribute("aria-label", remove.title);
    remove.disabled = app.models.length < 2;
    remove.addEventListener("click", () => removeModel(m));
    li.append(swatch, name, remove);
    return li;
  }));
}

/**
 * Removes a model from the list (never the last one); a run or result with it is dropped first.
 * @param {ModelEntry} entry
 */
function removeModel(entry) {
  const k = app.models.indexOf(entry);
  if (k < 0 || app.models.length < 2) return;
  detection?.reset(); // the run and the result may still use the model
  app.models.splice(k, 1);
  if (entry.model === app.model) setActive(app.models[Math.min(k, app.models.length - 1)]); else showModelList();
  entry.model.free();
  ready();
}

const modelNames = () => app.models.map((m) => m.name).join(", ");

/**
 * Whether the bytes are a format the browser decodes and the wasm decoder does not, by signature:
 * WebP (RIFF…WEBP), AVIF/HEIF/HEIC (an ISO-BMFF `ftyp` box), GIF, BMP. Anything else, PNG and JPEG
 * included, goes to the wasm decoder, whose messages say what is wrong with a broken file.
 */
function browserFormat(/** @type {Uint8Array} */ b) {
  const ascii = (/** @type {number} */ from, /** @type {number} */ to) => String.fromCharCode(...b.subarray(from, to));
  if (b.length >= 12 && ascii(0, 4) === "RIFF" && ascii(8, 12) === "WEBP") return "WebP";
  if (b.length >= 12 && ascii(4, 8) === "ftyp") return ascii(8, 12).trim().toUpperCase();
  if (b.length >= 6 && ascii(0, 4) === "GIF8") return "GIF";
  if (b.length >= 14 && ascii(0, 2) === "BM") return "BMP";
  return null;
}

/**
 * Decodes a photo of `format` ([`browserFormat`]) with the browser's own decoder: its RGBA pixels, upright (`imageOrientation: "from-image"`).
 * The pixel limit is checked before a canvas is made (the wasm side checks it again, and scales the
 * photo to its working size).
 */
async function decodeInBrowser(/** @type {Uint8Array<ArrayBuffer>} */ bytes, /** @type {string} */ format) {
  if (typeof createImageBitmap !== "function") throw new Error(`a ${format} file, and this browser has no createImageBitmap to decode it`);
  let bitmap;
  try {
    bitmap = await createImageBitmap(new Blob([bytes]), { imageOrientation: "from-image" });
  } catch {
    throw new Error(`a ${format} file this browser cannot decode (broken, or a format it does not support)`);
  }
  try {
    const { width, height } = bitmap;
    if (width * height > 40_000_000) throw new Error(`${width} × ${height} pixels is over the 40-megapixel limit`);
    const c = document.createElement("canvas");
    c.width = width; c.height = height;
    const g = /** @type {CanvasRenderingContext2D} */ (c.getContext("2d", { willReadFrequently: true }));
    g.drawImage(bitmap, 0, 0);
    return { rgba: new Uint8Array(g.getImageData(0, 0, width, height).data.buffer), width, height };
  } finally {
    bitmap.close();
  }
}

/**
 * Loads a photo; resolves to null, or on failure to the message (and the previous photo stays).
 * PNG and JPEG go to the wasm decoder (Exif orientation and focal length read there); any other
 * format the browser decodes goes in as pixels (`Photo.fromRgba`; no Exif focal length then).
 */
async function loadPhoto(/** @type {Uint8Array<ArrayBuffer>} */ bytes, /** @type {string} */ name, params = new URLSearchParams()) {
  let photo;
  /** @type {App["photoPixels"]} */
  let pixels = null;
  try {
    const format = browserFormat(bytes);
    if (!format) {
      photo = fp.Photo.decode(bytes, name);
    } else {
      pixels = await decodeInBrowser(bytes, format);
      photo = fp.Photo.fromRgba(pixels.rgba, pixels.width, pixels.height);
    }
  } catch (e) {
    return `Could not read the photo “${name}”: ${problem(e, "photo", name)}`;
  }
  app.photo?.free();
  app.photo = photo;
  app.photoName = name;
  // What a run's worker decodes again: the file as given, or the browser's pixels.
  app.photoBytes = pixels ? null : bytes;
  app.photoPixels = pixels;
  app.image = new ImageData(new Uint8ClampedArray(photo.rgba()), photo.width, photo.height);
  fitSlidersToPhoto(photo, params);
  // A focal length in the photo's Exif is worth more than any estimate: it becomes the known one.
  const exif = photo.exifFocal;
  if (!params.has("focal")) {
    if (exif) sliderInput("focal").value = String(Math.round(exif));
    app.focalGiven = exif ?? null;
    byId("use-focal", HTMLInputElement).checked = Boolean(exif);
  } else {
    app.focalGiven = Number(params.get("focal")) > 0 ? Number(params.get("focal")) : null;
  }
  showInfo(byId("photo-info", HTMLElement), [
    ["file", name], ["size", `${photo.originalWidth} × ${photo.originalHeight}`],
    ["working size", photo.scale < 1 ? `${photo.width} × ${photo.height} (×${photo.scale.toFixed(3)})` : "same"],
    ["focal length", exif ? photo.exifFocalNote : "not in the file (estimated unless given)"],
  ]);
  return null;
}

async function fetchBytes(/** @type {string} */ url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

const baseName = (/** @type {string} */ url) => decodeURIComponent(url.split(/[?#]/)[0].split("/").pop() || url);

/**
 * Loads every file given (dropped or picked): the good ones replace their input, each bad one leaves
 * its input as it was and adds its message. Nothing given (a cancelled dialog, a drop of text)
 * changes nothing.
 */
async function loadFiles(/** @type {FileList | null} */ files) {
  const list = Array.from(files ?? []);
  if (list.length === 0) return;
  let loaded = 0;
  const failures = [];
  for (const file of list) {
    let bytes;
    try {
      bytes = new Uint8Array(await file.arrayBuffer());
    } catch (e) {
      failures.push(`Could not read the file “${file.name}”: ${errorText(e)}`);
      continue;
    }
    const isModel = /\.(glb|gltf)$/i.test(file.name) || file.type.startsWith("model/");
    const error = isModel ? loadModel(bytes, file.name) : await loadPhoto(bytes, file.name);
    if (error) failures.push(error); else loaded++;
  }
  // A new input ends a running detection (it no longer matches what is shown) and is drawn.
  if (loaded) ready();
  if (failures.length) fail(failures.join(" "));
}

/** @type {ReturnType<typeof setupDetection> | null} */
let detection = null;
/** @type {ReturnType<typeof setupLabel> | null} */
let label = null;
/** @type {ReturnType<typeof setupTeaching> | null} */
let teach = null;

function ready() {
  detection?.reset();
  // A worker warms up on the new inputs for the next run (unless one is warm already).
  detection?.warm();
  setState("idle");
  status(label?.isActive()
    ? `${app.modelName} over ${app.photoName}: click a point on the model, then the same point in the photo.`
    : `${modelNames()} over ${app.photoName}: move the sliders to lay the outline over the object.`);
  redraw();
  if (label?.isActive()) label.reset();
}

/**
 * Switches between the pose/detection views and the labelling tool.
 * @param {"pose" | "label"} mode
 */
function setMode(mode) {
  document.body.dataset.mode = mode;
  byId("tab-pose", HTMLElement).setAttribute("aria-selected", String(mode !== "label"));
  byId("tab-label", HTMLElement).setAttribute("aria-selected", String(mode === "label"));
  if (mode === "label") detection?.cancel();
  label?.setActive(mode === "label");
  if (app.model && app.photo) {
    status(mode === "label"
      ? "Click a point on the model, then the same point in the photo: from 4 pairs (5 with an unknown focal length) the pose is fitted."
      : `${modelNames()} over ${app.photoName}: move the sliders to lay the outline over the object.`);
  }
}

function wireInputs() {
  const modelFile = byId("model-file", HTMLInputElement), imageFile = byId("image-file", HTMLInputElement), catalog = byId("catalog", HTMLSelectElement);
  modelFile.addEventListener("change", () => loadFiles(modelFile.files));
  imageFile.addEventListener("change", () => loadFiles(imageFile.files));
  catalog.addEventListener("change", async () => {
    const url = `assets/models/${catalog.value}.glb`;
    let error;
    try {
      error = loadModel(await fetchBytes(url), baseName(url));
    } catch (err) {
      error = `Could not fetch the bundled model “${baseName(url)}”: ${errorText(err)}`;
    }
    if (error) fail(error); else ready();
  });
  const target = byId("drop-target", HTMLElement);
  for (const ev of ["dragenter", "dragover"]) {
    document.addEventListener(ev, (e) => { e.preventDefault(); target.classList.add("dragging"); });
  }
  for (const ev of ["dragleave", "drop"]) {
    document.addEventListener(ev, (e) => { e.preventDefault(); target.classList.remove("dragging"); });
  }
  document.addEventListener("drop", (e) => loadFiles(e.dataTransfer?.files ?? null));
  byId("tab-pose", HTMLElement).addEventListener("click", () => setMode("pose"));
  byId("tab-label", HTMLElement).addEventListener("click", () => setMode("label"));
  wireDrag();
}

/**
 * A drag on the picture moves the slider pose: across the photo (the x and y sliders), or with
 * Shift turns it (azimuth and elevation, a quarter of a degree per pixel). The picture shows the
 * slider pose while dragging; each move is one slider `input` (the outline redrawn, and after a
 * run the pose scored live).
 */
function wireDrag() {
  /** @type {{x: number, y: number, turn: boolean, values: Record<string, number>} | null} */
  let from = null;
  const to = (/** @type {string} */ id, /** @type {number} */ v) => {
    const s = sliderInput(id);
    s.value = String(Math.min(Number(s.max), Math.max(Number(s.min), v)));
  };
  canvas.addEventListener("pointerdown", (e) => {
    if (!app.model || !app.photo || e.button !== 0) return;
    from = { x: e.clientX, y: e.clientY, turn: e.shiftKey, values: Object.fromEntries(SLIDERS.map(([id]) => [id, slider(id)])) };
    canvas.setPointerCapture(e.pointerId);
    byId("stage-view", HTMLSelectElement).value = "pose";
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!from || !app.photo) return;
    // Canvas pixels (working size) per CSS pixel, then photo pixels (the sliders' unit).
    const k = canvas.width / canvas.getBoundingClientRect().width / app.photo.scale;
    const dx = (e.clientX - from.x) * k, dy = (e.clientY - from.y) * k;
    if (from.turn) { to("azimuth", from.values.azimuth + dx / 4); to("elevation", from.values.elevation + dy / 4); }
    else { to("x", from.values.x + dx); to("y", from.values.y + dy); }
    sliderInput("x").dispatchEvent(new Event("input", { bubbles: true }));
  });
  const end = () => { from = null; };
  canvas.addEventListener("pointerup", end);
  canvas.addEventListener("pointercancel", end);
}

/** @param {string} selected the file name of the model shown first */
async function fillCatalog(selected) {
  const list = await (await fetch("assets/models/catalog.json")).json();
  const select = byId("catalog", HTMLSelectElement);
  for (const m of list.models) {
    const o = document.createElement("option");
    o.value = m.name;
    o.textContent = m.title;
    o.selected = `${m.name}.glb` === selected;
    select.append(o);
  }
}

async function main() {
  const params = new URLSearchParams(location.search);
  buildSliders(params);
  try {
    await init();
    app.viewer = new fp.Viewer();
    const pair = await (await fetch(DEFAULT_PAIR)).json();
    // ?model=A&model=B (repeatable) loads several models, in that order.
    const modelUrls = params.getAll("model").length ? params.getAll("model") : [pair.model];
    const imageUrl = params.get("image") ?? pair.image;
    if (!params.has("model") && !params.has("image")) {
      // The bundled pair opens at its true pose; URL values still win.
      for (const [id, value] of Object.entries(pair.view)) if (!params.has(id) && $(`s-${id}`)) params.set(id, String(value));
      for (const [id] of SLIDERS) if (params.has(id)) sliderInput(id).value = String(params.get(id));
    }
    await fillCatalog(baseName(modelUrls[0]));
    wireInputs();
    // ?worker=0 runs the session on the main thread (the fallback for browsers without module workers).
    const detecting = detection = setupDetection({
      fp, app, canvas, ctx, setState, status, redraw, useWorker: params.get("worker") !== "0", onResult: () => teach?.resultChanged(),
    });
    const teaching = teach = setupTeaching({ fp, app, ctx, detection: detecting, currentPose, redraw });
    // The slider pose, once a run has finished, is scored live (teach.js).
    byId("pose", HTMLElement).addEventListener("input", () => teaching.poseChanged());
    label = setupLabel({ fp, app, onRefine: (initial) => { setMode("pose"); detection?.start({ initial }); } });
    const [imageBytes, ...modelBytes] = await Promise.all([fetchBytes(imageUrl), ...modelUrls.map(fetchBytes)]);
    let error = null;
    modelUrls.forEach((url, i) => { error ??= loadModel(modelBytes[i], baseName(url)); });
    error ??= await loadPhoto(imageBytes, baseName(imageUrl), params);
    if (error) { fail(error); return; }
    ready();
    if (params.get("focal")) byId("use-focal", HTMLInputElement).checked = true;
    if (params.get("mode") === "label") setMode("label");
    if (params.get("run") === "1") detecting.start();
  } catch (e) {
    fail(`The page could not start: ${errorText(e)}`);
  }
}

main();
