// The README's pictures of the result views (the paper's Fig. 9) and the score by term, taken from the
// page in headless Chromium (playwright-core) after a run on a generated validation scene (MICKE over a
// validation photo, `finepose scenes --seed 2026 --first 0 --count 1 --occluded 0 --clean`, written to
// target/shots/; its best detection is right, Eq. 9 error 0.05, where the bundled scene's is not):
//   docs/fig9-normals.png  the photo and the surface normals at the best detection's pose, side by side
//   docs/fig9-novel.png    the novel view turned by −45°, 30° and 70° (the photo's pixels as texture)
//   docs/score-bars.png    the score of the top three detections by term
//   docs/stage-edges.png   the photo's Canny edges and the edge map the pipeline reads (after surround
//                          inhibition: the texture suppressed)
//   docs/stage-features.png the photo's features as the stage views show them: HOG glyphs of the
//                          edge map, the distance transform, Hough lines, superpixel boundaries, LBP codes
//   docs/stage-hits.png    the detectors' hits: each 3D point's best hit (k = 1) and best ten (k = 10)
//   docs/hits-panel.png    the hits view's panel: the top-k slider, the interest points on the model,
//                          each point's template
// Usage: node scripts/screenshots.mjs (after scripts/build-wasm.sh --release and cargo build --release;
// the validation photos come from scripts/fetch_photos.sh).
import { ROOT, serve, browser } from "../tests/browser/harness.mjs";
import { readFileSync, writeFileSync } from "node:fs";
import { execFileSync } from "node:child_process";
import { join } from "node:path";

const SHOTS = join(ROOT, "target/shots");
execFileSync(join(ROOT, "scripts/fetch_photos.sh"), { stdio: "inherit" });
execFileSync(join(ROOT, "target/release/finepose"), ["scenes", "--out", SHOTS, "--seed", "2026", "--first", "0", "--count", "1",
  "--backgrounds", join(ROOT, "tests/data/fetched/photos/val"), "--occluded", "0", "--clean"], { stdio: ["ignore", "ignore", "inherit"] });
const gt = JSON.parse(readFileSync(join(SHOTS, "gt/0000.json"), "utf8"));
const object = gt.objects[0];
const server = await serve({ layout: "www" }); // the repository root: its scenes are in target/
const { context, close } = await browser();
try {
  const page = await context.newPage();
  const q = new URLSearchParams({ model: `../target/shots/models/${object.model}`, image: "../target/shots/images/0000.png", focal: String(object.f), run: "1" });
  await page.goto(`${server.url}/www/?${q}`);
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 120000 });
  if (await page.evaluate(() => document.body.dataset.state) !== "done") throw new Error("the run failed");

  // Crops of the canvas at its own resolution around the best detection's box, composed side by side.
  // `width` is the strip's width in pixels (the crops are scaled down to fit it: PNGs under 200 KB).
  const strip = (views, width) => page.evaluate(async ([views, width]) => {
    const canvas = document.getElementById("view");
    const select = document.getElementById("stage-view");
    const slider = document.getElementById("novel-angle");
    const hitsK = document.getElementById("hits-k");
    const scale = canvas.width / Number(document.getElementById("s-x").max);
    const [x0, y0, x1, y1] = window.finepose.result.detections[0].bbox.map((b) => b * scale);
    const m = 0.3 * Math.max(x1 - x0, y1 - y0);
    const cx = Math.max(0, Math.floor(x0 - m)), cy = Math.max(0, Math.floor(y0 - m));
    const cw = Math.min(canvas.width, Math.ceil(x1 + m)) - cx, ch = Math.min(canvas.height, Math.ceil(y1 + m)) - cy;
    const k0 = Math.min(1, (width - 4 * (views.length - 1)) / (views.length * cw));
    const [pw, ph] = [Math.round(cw * k0), Math.round(ch * k0)];
    const out = document.createElement("canvas");
    out.width = views.length * pw + (views.length - 1) * 4;
    out.height = ph;
    const o = out.getContext("2d");
    o.fillStyle = "#fff";
    o.fillRect(0, 0, out.width, out.height);
    for (const [k, [view, angle, caption, topK]] of views.entries()) {
      // Each view is drawn once the session's worker answers (window.finepose.drawing).
      select.value = view;
      select.dispatchEvent(new Event("change"));
      if (angle !== undefined) { slider.value = String(angle); slider.dispatchEvent(new Event("input")); }
      if (topK !== undefined) { hitsK.value = String(topK); hitsK.dispatchEvent(new Event("input")); }
      await window.finepose.drawing;
      o.imageSmoothingQuality = "high";
      o.drawImage(canvas, cx, cy, cw, ch, k * (pw + 4), 0, pw, ph);
      o.font = "600 13px system-ui, sans-serif";
      o.fillStyle = "rgba(0, 0, 0, 0.6)";
      o.fillRect(k * (pw + 4), ph - 20, o.measureText(caption).width + 12, 20);
      o.fillStyle = "#fff";
      o.fillText(caption, k * (pw + 4) + 6, ph - 6);
    }
    return out.toDataURL("image/png");
  }, [views, width]);
  const save = (name, dataUrl) => {
    const bytes = Buffer.from(dataUrl.split(",")[1], "base64");
    writeFileSync(join(ROOT, "docs", name), bytes);
    console.log(`docs/${name}: ${bytes.length} bytes`);
  };
  save("fig9-normals.png", await strip([["result", undefined, "best detection"], ["normals", undefined, "surface normals"]], 680));
  save("fig9-novel.png", await strip([["novel", -45, "turned −45°"], ["novel", 30, "turned 30°"], ["novel", 70, "turned 70°"]], 960));
  save("stage-edges.png", await strip([["edges", undefined, "Canny edges"], ["inhibited-edges", undefined, "after surround inhibition"]], 680));
  save("stage-features.png", await strip([["hog", undefined, "HOG glyphs"], ["distance", undefined, "distance transform"],
    ["hough", undefined, "Hough lines"], ["superpixels", undefined, "superpixels"], ["lbp", undefined, "LBP codes"]], 1200));
  save("stage-hits.png", await strip([["hits", undefined, "best hit per point (k = 1)", 1], ["hits", undefined, "best 10 per point", 10]], 680));
  // The panel as the page shows it with the hits view (k = 10).
  await page.evaluate(() => {
    const select = document.getElementById("stage-view");
    select.value = "hits";
    select.dispatchEvent(new Event("change"));
    return window.finepose.drawing;
  });
  const panel = page.locator("#hits-panel");
  await panel.scrollIntoViewIfNeeded();
  await panel.screenshot({ path: join(ROOT, "docs/hits-panel.png") });
  console.log(`docs/hits-panel.png: ${readFileSync(join(ROOT, "docs/hits-panel.png")).length} bytes`);
  const table = page.locator("#score-breakdown");
  await table.scrollIntoViewIfNeeded();
  await table.screenshot({ path: join(ROOT, "docs/score-bars.png") });
  console.log(`docs/score-bars.png: ${readFileSync(join(ROOT, "docs/score-bars.png")).length} bytes`);
} finally {
  await close();
  server.stop();
}
