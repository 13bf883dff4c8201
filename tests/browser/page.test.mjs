// The Foundation page in headless Chromium: it opens with a model and photo from its URL, and the
// outline it draws sits exactly where the native renderer puts it.
import { execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import test from "node:test";
import { ROOT, serve, browser, checker, watchRequests, withExif35mm, withOrientation, pageErrors } from "./harness.mjs";

test("the page: the URL API, the outline against the native renderer, photos and their Exif", async (t) => {
  const check = checker(t);
  const server = await serve();
  const { context, close } = await browser();
  const requests = watchRequests(context);
  try {
    const page = await context.newPage();
    const consoleErrors = pageErrors(page);

    const view = { azimuth: 35, elevation: 22, roll: 2, distance: 3.2, focal: 720, x: 300, y: 260 };
    const query = new URLSearchParams({ model: "assets/models/kallax.glb", image: "assets/default.png", ...view });
    await page.goto(`${server.page}?${query}`);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state), null, { timeout: 30000 });
    const state = await page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error }));
    await check(state.state === "idle", "page reaches idle with the model and photo from its URL", JSON.stringify(state));

    const drawn = await page.evaluate(() => window.finepose.outline);
    const native = JSON.parse(execFileSync(join(ROOT, "target/release/finepose"), [
      "outline", "--model", join(ROOT, "www/assets/models/kallax.glb"), "--width", String(drawn.width),
      "--height", String(drawn.height), ...Object.entries(view).flatMap(([k, v]) => [`--${k}`, String(v)]),
    ], { encoding: "utf8" }));
    await check(drawn.segments.length === native.segments.length && drawn.segments.length > 40,
      "the page draws as many outline segments as the native renderer", `${drawn.segments.length / 4} vs ${native.segments.length / 4}`);
    const maxDiff = drawn.segments.reduce((m, v, i) => Math.max(m, Math.abs(v - native.segments[i])), 0);
    await check(maxDiff < 1e-3, "outline end points in wasm equal the native ones", `max difference ${maxDiff}`);

    // Pixels: at the midpoints of the longest segments the canvas shows the outline colour; the canvas
    // centre of a far-away empty region does not.
    const segs = [];
    for (let i = 0; i < native.segments.length; i += 4) segs.push(native.segments.slice(i, i + 4));
    segs.sort((a, b) => Math.hypot(b[2] - b[0], b[3] - b[1]) - Math.hypot(a[2] - a[0], a[3] - a[1]));
    const probes = segs.slice(0, 20).map(([x0, y0, x1, y1]) => [(x0 + x1) / 2, (y0 + y1) / 2]);
    const colours = await page.evaluate((pts) => {
      const c = document.getElementById("view").getContext("2d");
      return pts.map(([x, y]) => Array.from(c.getImageData(Math.floor(x), Math.floor(y), 1, 1).data));
    }, probes);
    const isOutline = ([r, g, b]) => r < 90 && g > 180 && b > 200;
    const hits = colours.filter(isOutline).length;
    await check(hits >= 18, "outline colour at the midpoints of the 20 longest native segments", `${hits}/20: ${JSON.stringify(colours.slice(0, 4))}`);

    // Moving a slider moves the outline.
    await page.locator("#s-azimuth").fill("80");
    const moved = await page.evaluate(() => window.finepose.outline.segments);
    await check(moved.length !== drawn.segments.length || moved.some((v, i) => Math.abs(v - drawn.segments[i]) > 1), "a slider moves the outline");

    // A broken model shows a message and keeps the previous one.
    await page.setInputFiles("#model-file", { name: "broken.glb", mimeType: "model/gltf-binary", buffer: Buffer.from("glTF\x02\x00\x00\x00garbage") });
    await page.waitForFunction(() => document.body.dataset.state === "error");
    const err = await page.evaluate(() => ({ msg: document.body.dataset.error, segs: window.finepose.outline.segments.length }));
    await check(/broken\.glb/.test(err.msg) && err.msg.length > 30, "a broken model gives a message naming the file", err.msg);
    await page.locator("#s-azimuth").fill("35");
    const kept = await page.evaluate(() => window.finepose.outline.segments.length);
    await check(kept === drawn.segments.length, "the previous model is kept after an error");

    // The bundled pair opens at its true pose: the outline lies on the object.
    await page.goto(server.page);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state));
    const def = await page.evaluate(() => ({ state: document.body.dataset.state, n: window.finepose.outline?.segments.length ?? 0 }));
    await check(def.state === "idle" && def.n > 40, "the page opens with the bundled model and photo", JSON.stringify(def));
    if (process.env.UPDATE_SCREENSHOT) {
      await page.waitForFunction(() => document.body.dataset.state === "idle");
      await page.screenshot({ path: join(ROOT, "docs/screenshot.png") });
    }

    // A photo whose Exif states a 35 mm equivalent focal length fills the focal slider (original
    // pixels) and ticks "focal length known".
    const jpeg = withExif35mm(readFileSync(join(ROOT, "tests/data/fetched/photos/val/home.jpg")), 28);
    await page.route("**/exif-photo.jpg", (route) => route.fulfill({ body: jpeg, contentType: "image/jpeg" }));
    await page.goto(`${server.page}?${new URLSearchParams({ model: "assets/models/kallax.glb", image: "exif-photo.jpg" })}`);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state));
    const exif = await page.evaluate(() => ({
      state: document.body.dataset.state, focal: Number(document.getElementById("s-focal").value),
      known: document.getElementById("use-focal").checked, info: document.getElementById("photo-info").textContent,
      w: window.finepose.outline?.width, h: window.finepose.outline?.height,
    }));
    const [ow, oh] = await page.evaluate(() => { const s = (id) => Number(document.getElementById(id).max); return [s("s-x"), s("s-y")]; });
    const expected = Math.round((28 * Math.hypot(ow, oh)) / Math.hypot(36, 24));
    await check(exif.state === "idle" && exif.known && Math.abs(exif.focal - expected) <= 1 && /Exif/.test(exif.info),
      "a focal length in the photo's Exif becomes the known focal length", `${JSON.stringify(exif)} vs ${expected}`);
    // A phone photo taken turned (Exif Orientation 6 over the stored pixels) opens upright: width and
    // height swapped, the outline's canvas that size too.
    const turned = withOrientation(readFileSync(join(ROOT, "tests/data/fetched/photos/val/home.jpg")), 6);
    await page.route("**/turned-photo.jpg", (route) => route.fulfill({ body: turned, contentType: "image/jpeg" }));
    await page.goto(`${server.page}?${new URLSearchParams({ model: "assets/models/kallax.glb", image: "turned-photo.jpg" })}`);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state));
    const upright = await page.evaluate(() => ({
      state: document.body.dataset.state, info: document.getElementById("photo-info").textContent,
      w: window.finepose.outline?.width, h: window.finepose.outline?.height,
    }));
    const [storedW, storedH] = [exif.w, exif.h]; // the same photo without the tag, above
    await check(upright.state === "idle" && upright.info.includes(`${storedH} × ${storedW}`) && upright.w === storedH && upright.h === storedW,
      "a photo with Exif Orientation 6 opens upright (width and height swapped)", JSON.stringify(upright));

    // A photo in a format the wasm decoder lacks: the bundled PNG re-encoded as lossless WebP by
    // Chromium itself. The browser decodes it, its pixels go in through Photo.fromRgba, and a run on
    // it gives the detections of a run on the PNG (same pixels, so the same numbers).
    await page.goto(server.page);
    await page.waitForFunction(() => document.body.dataset.state === "idle");
    const webp = await page.evaluate(async () => {
      const img = await createImageBitmap(await (await fetch("assets/default.png")).blob());
      const c = new OffscreenCanvas(img.width, img.height);
      c.getContext("2d").drawImage(img, 0, 0);
      const blob = await c.convertToBlob({ type: "image/webp", quality: 1 });
      return { type: blob.type, bytes: Array.from(new Uint8Array(await blob.arrayBuffer())) };
    });
    const runOnce = async () => {
      await page.click("#run");
      await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
      return page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error ?? "", result: JSON.stringify(window.finepose.result?.detections ?? null) }));
    };
    // Both through the URL API with the bundled pair's focal length, so that only the file differs.
    const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
    const open = async (image) => {
      await page.goto(`${server.page}?${new URLSearchParams({ model: pair.model, image, focal: String(pair.view.focal) })}`);
      await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state));
    };
    await page.route("**/default.webp", (route) => route.fulfill({ body: Buffer.from(webp.bytes), contentType: "image/webp" }));
    await open(pair.image);
    const fromPng = await runOnce();
    await open("default.webp");
    const loaded = await page.evaluate(() => ({ info: document.getElementById("photo-info").textContent, state: document.body.dataset.state }));
    await check(webp.type === "image/webp" && loaded.state === "idle" && /default\.webp/.test(loaded.info) && /640 × 480/.test(loaded.info),
      "a WebP photo is decoded by the browser and shown at its size", JSON.stringify(loaded));
    const fromWebp = await runOnce();
    await check(fromPng.state === "done" && fromWebp.state === "done" && fromWebp.result !== "null" && fromWebp.result === fromPng.result,
      "a run on the lossless WebP gives the PNG's detections", `${fromPng.state}/${fromWebp.state} ${fromWebp.error} ${fromWebp.result.slice(0, 160)} vs ${fromPng.result.slice(0, 160)}`);
    await check(consoleErrors.length === 0, "no console errors", consoleErrors.join(" | "));
    // Served from a sub-path (the site, by default), the page fetched its modules, the wasm and the
    // assets from its own folder and nothing from outside it (a root-absolute or "../" URL would).
    const wasmUrl = new URL("finepose_bg.wasm", new URL(server.pkg, server.page)).href;
    await check(requests.urls.includes(wasmUrl) && requests.urls.includes(`${server.page}assets/default.json`),
      `the page loads the wasm and its assets from ${server.page}`, JSON.stringify(requests.urls.slice(0, 12)));
    await check(requests.outside(server.scope).length === 0, `no request leaves ${server.scope}`, JSON.stringify(requests.outside(server.scope)));
  } finally {
    await close();
    server.stop();
  }
});
