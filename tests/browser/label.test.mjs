// The labelling tool in headless Chromium, on a scene made at test time by `finepose scenes`: the test
// clicks model points in the model view, then the same points in the photo where the ground truth
// projects them, and checks that the pose fitted from the clicks has an Eq. 9 error below 0.01 (by
// `finepose eval`, the native evaluator) with a known and with an unknown focal length; that
// dragging a point moves the outline, undo puts it back, and an exported file imports again; and
// that "Refine with the detector" runs a detection (in the page's worker) from the fitted pose.
import { execFileSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync, copyFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, relative } from "node:path";
import test from "node:test";
import { ROOT, serve, browser, checker, pageErrors } from "./harness.mjs";

const FINEPOSE = join(ROOT, "target/release/finepose");
const PAIRS = 8;
const ZOOM = 16; // the photo zoom of the unknown-f run's clicks

// A clean scene of KALLAX (many corners) over the bundled photo, in the served tree (the server's
// scratch folder).
test("the labelling tool", async (t) => {
  const check = checker(t);
  const server = await serve();
  const sceneDir = join(server.scratch, "label");
  const work = mkdtempSync(join(tmpdir(), "finepose-label-"));
  mkdirSync(join(work, "bg"));
  copyFileSync(join(ROOT, "www/assets/default.png"), join(work, "bg/default.png"));
  execFileSync(FINEPOSE, ["scenes", "--out", sceneDir, "--seed", process.env.LABEL_SEED ?? "31", "--count", "1", "--models", join(ROOT, "www/assets/models/kallax.glb"),
    "--backgrounds", join(work, "bg"), "--occluded", "0", "--clean"], { stdio: "ignore" });
  const gtText = readFileSync(join(sceneDir, "gt/0000.json"), "utf8");
  const gt = JSON.parse(gtText).objects[0];

  // Pinhole projection of the pose contract: u = f·Xc/Zc + W/2, v = f·Yc/Zc + H/2.
  function project(pose, width, height, X) {
    const c = pose.R.map((row, i) => row[0] * X[0] + row[1] * X[1] + row[2] * X[2] + pose.t[i]);
    return c[2] > 0 ? [(pose.f * c[0]) / c[2] + width / 2, (pose.f * c[1]) / c[2] + height / 2] : null;
  }

  /** Eq. 9 of a pose against the scene's ground truth, by the native evaluator. */
  function eq9(pose) {
    const det = join(work, "det");
    rmSync(det, { recursive: true, force: true });
    mkdirSync(det);
    writeFileSync(join(det, "0000.json"), JSON.stringify({ detections: [{ model: "kallax.glb", score: 1, R: pose.R, t: pose.t, f: pose.f, bbox: [0, 0, 1, 1] }] }));
    execFileSync(FINEPOSE, ["eval", "--gt", sceneDir, "--det", det, "--json", join(work, "eval.json")], { stdio: "ignore" });
    return JSON.parse(readFileSync(join(work, "eval.json"), "utf8")).mean.median_err;
  }

  /** Eq. 9 per pair count, where a pose was fitted. */
  const fmt = (errs) => Object.entries(errs).filter(([, e]) => typeof e === "number").map(([n, e]) => `${n}: ${e.toExponential(1)}`).join(", ");

  const { context, close } = await browser();
  try {
    const page = await context.newPage();
    const errors = pageErrors(page);
    const rel = relative(server.pageDir, sceneDir);
    const q = new URLSearchParams({ model: `${rel}/models/kallax.glb`, image: `${rel}/images/0000.png`, mode: "label" });
    await page.goto(`${server.page}?${q}`);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state) && window.finepose.label, null, { timeout: 30000 });
    const start = await page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, mode: document.body.dataset.mode }));
    await check(start.state === "idle" && start.mode === "label", "?mode=label opens the labelling tool on the scene", JSON.stringify(start));

    const state = () => page.evaluate(() => window.finepose.label);
    async function clientOf(canvasId, [x, y]) {
      return page.evaluate(([id, x, y]) => {
        const c = document.getElementById(id);
        c.scrollIntoView({ block: "nearest" }); // a click on a button lower down may have scrolled the page
        const r = c.getBoundingClientRect();
        return [r.left + (x * r.width) / c.width, r.top + (y * r.height) / c.height];
      }, [canvasId, x, y]);
    }
    // Clicks land on whole CSS pixels, as a mouse gives them (Chromium would pass fractions through):
    // at this layout a CSS pixel is about 1.4 photo pixels, so each click is off by up to ~0.7 px.
    const mouseClick = async ([x, y]) => page.mouse.click(Math.round(x), Math.round(y));
    async function clickPhoto(u, v, zoom) {
      const at = async () => {
        const { photoView: z } = await state();
        return clientOf("label-photo", [(u - z.ox) * z.s, (v - z.oy) * z.s]);
      };
      if (zoom) {
        // Zoom in about the target with the wheel, click, and zoom out again ("0").
        const [x, y] = await at();
        await page.mouse.move(Math.round(x), Math.round(y));
        await page.mouse.wheel(0, -Math.log(zoom) / 0.0015);
        await page.waitForFunction((z) => window.finepose.label.photoView.s > 0.97 * z, zoom);
      }
      await mouseClick(await at());
      if (zoom) {
        await page.keyboard.press("0");
        await page.waitForFunction(() => window.finepose.label.photoView.s === 1);
      }
    }

    /** Clicks pairs at the visible interest points until `n` are complete; returns Eq. 9 after each count. */
    async function label(n, photoSize, zoom = 0) {
      const errs = {};
      const s0 = await state();
      const { pose, width, height } = s0.modelView;
      for (let k = 0; k + 2 < s0.interest.length && (await state()).pairs.length < n; k += 3) {
        const X = s0.interest.slice(k, k + 3);
        const uv = project(pose, width, height, X);
        if (!uv || uv[0] < 2 || uv[1] < 2 || uv[0] > width - 2 || uv[1] > height - 2) continue;
        const before = (await state()).pairs.length;
        await mouseClick(await clientOf("label-model", uv));
        const after = await state();
        if (after.pairs.length === before) continue; // snapped onto a point already paired
        const picked = after.pairs.at(-1).model;
        const target = project({ R: gt.R, t: gt.t, f: gt.f }, photoSize.width, photoSize.height, picked);
        if (!target || target[0] < 0 || target[1] < 0 || target[0] > photoSize.width || target[1] > photoSize.height) {
          await page.keyboard.press("Escape"); // not in the photo: drop the unfinished pair
          continue;
        }
        await clickPhoto(...target, zoom);
        const s = await state();
        const done = s.pairs.filter((p) => p.model && p.pixel).length;
        if (s.fit) errs[done] = eq9(s.fit);
        else errs[done] = s.message;
      }
      return errs;
    }

    const photoSize = await page.evaluate(() => ({ width: window.finepose.label.photoView.width, height: window.finepose.label.photoView.height }));
    await page.fill("#label-focal", String(gt.f));
    await page.check("#label-focal-known");

    // Known focal length.
    const known = await label(PAIRS, photoSize);
    const sk = await state();
    console.log(`  info known f, clicks unzoomed: Eq. 9 by number of pairs ${fmt(known)}`);
    const clicked = sk.pairs.map((p) => p.pixel);
    const maxClickErr = Math.max(...sk.pairs.map((p) => {
      const want = project(gt, photoSize.width, photoSize.height, p.model);
      return Math.hypot(want[0] - p.pixel[0], want[1] - p.pixel[1]);
    }));
    console.log(`  info clicked photo points lie within ${maxClickErr.toFixed(3)} px of the true projections`);
    await check(sk.pairs.length === PAIRS && clicked.every(Boolean), `${PAIRS} pairs placed`, JSON.stringify(sk.pairs.length));
    await check(typeof known[3] === "string" && /1 more/.test(known[3]), "3 pairs: no pose yet, the page asks for one more", String(known[3]));
    await check(typeof known[4] === "number", "4 pairs with a known focal length give a pose", String(known[4]));
    await check(sk.residuals.every((r) => r !== null && r < 2), "every pair shows a residual under 2 px", JSON.stringify(sk.residuals));
    await page.click("#label-export");
    const exported = (await state()).exported;
    const file = JSON.parse(exported ?? "null");
    await check(file?.objects?.length === 1 && file.objects[0].model === "kallax.glb" && file.width === 640 && file.label?.pairs?.length === PAIRS,
      "the export is docs/METHOD.md's ground truth with the pairs beside it", (exported ?? "").slice(0, 200));
    const errKnown = eq9(file.objects[0]);
    await check(errKnown < 0.01, "exported pose, known f: Eq. 9 < 0.01 against the ground truth", String(errKnown));
    console.log(`  info known f: Eq. 9 = ${errKnown.toExponential(2)} with ${PAIRS} pairs`);

    // Dragging a photo point moves the outline (live refit); undo puts it back.
    const before = await state();
    const p0 = before.pairs[0].pixel;
    const from = await clientOf("label-photo", p0);
    await page.mouse.move(...from);
    await page.mouse.down();
    for (let i = 1; i <= 5; i++) await page.mouse.move(from[0] + 4 * i, from[1] + 3 * i);
    await page.mouse.up();
    const dragged = await state();
    const moved = dragged.outline.length !== before.outline.length || dragged.outline.some((v, i) => Math.abs(v - before.outline[i]) > 0.5);
    await check(moved && dragged.fit.rms > before.fit.rms + 0.5, "dragging a point refits: the outline moves and the RMS grows",
      `rms ${before.fit.rms.toFixed(3)} → ${dragged.fit.rms.toFixed(3)}`);
    await check(Math.hypot(dragged.pairs[0].pixel[0] - p0[0], dragged.pairs[0].pixel[1] - p0[1]) > 10, "the dragged point followed the pointer");
    await page.keyboard.press("Control+z");
    const undone = await state();
    await check(undone.pairs[0].pixel[0] === p0[0] && undone.outline.every((v, i) => Math.abs(v - before.outline[i]) < 1e-3), "Ctrl+Z undoes the drag");
    await page.keyboard.press("Control+Shift+z");
    await check((await state()).pairs[0].pixel[0] === dragged.pairs[0].pixel[0], "Ctrl+Shift+Z redoes it");
    await page.keyboard.press("Control+z");

    // Deleting the selected pair refits on the others.
    await page.keyboard.press("]");
    const sel = (await state()).selected;
    await page.keyboard.press("Delete");
    const deleted = await state();
    await check(deleted.pairs.length === PAIRS - 1 && deleted.fit && deleted.residuals.length === PAIRS - 1, "Delete removes the selected pair and refits", `selected ${sel}`);
    await page.keyboard.press("Control+z");

    // Import the export again: the same pairs, the same pose.
    await page.setInputFiles("#label-import", { name: "0000.json", mimeType: "application/json", buffer: Buffer.from(exported) });
    await page.waitForFunction((n) => window.finepose.label.pairs.length === n && window.finepose.label.fit, PAIRS);
    const imported = await state();
    const same = imported.fit.R.flat().every((v, i) => Math.abs(v - file.objects[0].R.flat()[i]) < 1e-6) &&
      imported.pairs.every((p, i) => Math.abs(p.pixel[0] - clicked[i][0]) < 1e-9);
    await check(same, "an exported file imports again: the same pairs and pose");

    // Unknown focal length: clear, label again. Without a known f, depth and focal length trade off, and
    // on this scene (KALLAX 5 m away, a 48° field of view) whole-CSS-pixel clicks (~0.5 px RMS) give
    // Eq. 9 between 0.002 and 0.04: fine for the paper's 0.1, not for 0.01. So the asserted run zooms
    // the photo in for each click, as the tool is meant to be used for precision.
    await page.click("#label-clear");
    await page.uncheck("#label-focal-known");
    const plain = await label(PAIRS, photoSize);
    console.log(`  info unknown f, clicks unzoomed (~0.5 px RMS): Eq. 9 by number of pairs ${fmt(plain)}`);
    await page.click("#label-clear");
    const unknown = await label(PAIRS, photoSize, ZOOM);
    console.log(`  info unknown f, clicks at ×${ZOOM} zoom: Eq. 9 by number of pairs ${fmt(unknown)}`);
    await check(typeof unknown[4] === "string" && /1 more/.test(unknown[4]) && typeof unknown[5] === "number",
      "unknown focal length: 4 pairs ask for one more, 5 give a pose", JSON.stringify([unknown[4], unknown[5]]));
    await page.keyboard.press("e");
    const fileU = JSON.parse((await state()).exported);
    const errUnknown = eq9(fileU.objects[0]);
    await check(errUnknown < 0.01 && fileU.label.focal_known === false, "exported pose, unknown f: Eq. 9 < 0.01 against the ground truth", String(errUnknown));
    await check(Math.abs(fileU.objects[0].f - gt.f) / gt.f < 0.01, "the estimated focal length is within 1 %", `${fileU.objects[0].f} vs ${gt.f}`);
    console.log(`  info unknown f: Eq. 9 = ${errUnknown.toExponential(2)}, f ${fileU.objects[0].f.toFixed(1)} vs ${gt.f.toFixed(1)} px`);
    const zoomedErr = Math.max(...(await state()).pairs.map((p) => {
      const want = project(gt, photoSize.width, photoSize.height, p.model);
      return Math.hypot(want[0] - p.pixel[0], want[1] - p.pixel[1]);
    }));
    {
      const st = await state();
      const gtRms = Math.sqrt(st.pairs.reduce((a, p) => { const w = project(gt, photoSize.width, photoSize.height, p.model); return a + (w[0] - p.pixel[0]) ** 2 + (w[1] - p.pixel[1]) ** 2; }, 0) / st.pairs.length);
      console.log(`  info unknown f: fitted RMS ${st.fit.rms.toFixed(3)} px, RMS at the true pose ${gtRms.toFixed(3)} px`);
    }
    await check(zoomedErr < 0.3, "clicks on the zoomed photo are within 0.3 px", zoomedErr.toFixed(3));

    const ms = (await state()).refitMs.slice().sort((a, b) => a - b);
    const upd = (await state()).updateMs.slice().sort((a, b) => a - b);
    const med = (a) => a[Math.floor(a.length / 2)];
    console.log(`  info refit (fit + outline) per change: median ${med(ms).toFixed(2)} ms, max ${ms.at(-1).toFixed(2)} ms over ${ms.length}; ` +
      `whole update (refit + both views): median ${med(upd).toFixed(2)} ms, max ${upd.at(-1).toFixed(2)} ms`);
    if (process.env.UPDATE_SCREENSHOT) {
      await page.click("#label-clear");
      await page.check("#label-focal-known");
      await label(6, photoSize);
      await page.keyboard.press("]");
      await page.evaluate(() => window.scrollTo(0, 0));
      await page.screenshot({ path: join(ROOT, "docs/label.png") });
    }
    // "Refine with the detector": the fitted pose seeds a detection session (in the page's worker),
    // which runs to the end in the pose view.
    const refineStart = Date.now();
    await page.click("#label-refine");
    const refined = await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state) && document.body.dataset.mode !== "label", null, { timeout: 120000 })
      .then(() => page.evaluate(() => ({ state: document.body.dataset.state, error: document.body.dataset.error, mode: document.body.dataset.mode,
        n: window.finepose.result?.detections.length ?? 0, session: window.finepose.steps?.mode })));
    console.log(`  info refine with the detector: ${((Date.now() - refineStart) / 1000).toFixed(1)} s, ${refined.n} detections`);
    await check(refined.state === "done" && refined.mode === "pose" && refined.n > 0 && refined.session === "worker",
      "Refine with the detector runs a detection from the fitted pose (in the worker)", JSON.stringify(refined));
    await check(errors.length === 0, "no console errors", errors.join(" | "));
  } finally {
    await close();
    server.stop();
    rmSync(sceneDir, { recursive: true, force: true });
    rmSync(work, { recursive: true, force: true });
  }
});
