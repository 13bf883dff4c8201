// The README's pictures of the teaching panel (issue 29), on the bundled scene (LACK, focal length
// known), after a run in the page:
//   docs/teach-walk.png      the guided walk at the detectors' step: the hits over the photo, the text, the equation
//   docs/teach-live.png      the slider pose turned 6° from detection #1: its terms beside #1's
//   docs/teach-live-view.png its outline over the photo
//   docs/teach-ablation.png  the ablation at the paper's "D + L" row: the ranking
//   docs/teach-ablation-view.png  over the photo: detection #1 (magenta) and the new best (dashed orange)
//   docs/teach-fig7.png      Fig. 7 on this photo
// Usage: node scripts/screenshot-teach.mjs (after scripts/build-wasm.sh --release and scripts/build-site.sh).
import { ROOT, serve, browser } from "../tests/browser/harness.mjs";
import { readFileSync } from "node:fs";
import { join } from "node:path";

const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
const server = await serve();
const { context, close } = await browser();

/** The bounding box of the elements `ids`, for a clip. */
function union(page, ids) {
  return page.evaluate((ids) => {
    const r = ids.map((id) => document.getElementById(id).getBoundingClientRect());
    const x0 = Math.min(...r.map((b) => b.left)), y0 = Math.min(...r.map((b) => b.top)) + scrollY;
    const x1 = Math.max(...r.map((b) => b.right)), y1 = Math.max(...r.map((b) => b.bottom)) + scrollY;
    return { x: x0, y: y0, width: x1 - x0, height: y1 - y0 };
  }, ids);
}

try {
  const page = await context.newPage();
  await page.setViewportSize({ width: 1100, height: 1400 });
  await page.goto(`${server.page}index.html?focal=${pair.view.focal}&run=1`);
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 180000 });
  if (await page.evaluate(() => document.body.dataset.state) !== "done") throw new Error("the run failed");
  await page.waitForFunction(() => window.finepose.teach?.fig7);

  // The walk at the detectors' step.
  await page.click("#walk-start");
  const hits = await page.evaluate(() => window.finepose.teach.walkSteps.findIndex((s) => s.id === "hits"));
  for (let i = 0; i < hits; i++) await page.click("#walk-forward");
  await page.waitForFunction((k) => window.finepose.teach.walk?.step === k, hits);
  await page.evaluate(() => window.finepose.drawing);
  await page.screenshot({ path: join(ROOT, "docs/teach-walk.png"), clip: await union(page, ["view", "walk"]), fullPage: true });
  await page.click("#walk-close");

  // The slider pose 6° from detection #1.
  await page.click("#teach-to-detection");
  await page.waitForFunction(() => window.finepose.teach.live?.atDetection);
  await page.focus("#s-azimuth");
  for (let i = 0; i < 12; i++) await page.keyboard.press("ArrowRight");
  await page.waitForFunction(() => window.finepose.teach.live && !window.finepose.teach.live.atDetection);
  await page.waitForTimeout(1500);
  await page.screenshot({ path: join(ROOT, "docs/teach-live.png"), fullPage: true, clip: await union(page, ["teach-live"]) });
  await page.screenshot({ path: join(ROOT, "docs/teach-live-view.png"), fullPage: true, clip: await union(page, ["view"]) });

  // The ablation at D + L: the ranking, and over the photo detection #1 and the new best.
  await page.click('#teach-presets button[data-preset="dl"]');
  await page.screenshot({ path: join(ROOT, "docs/teach-ablation.png"), fullPage: true, clip: await union(page, ["teach-ablation"]) });
  await page.screenshot({ path: join(ROOT, "docs/teach-ablation-view.png"), fullPage: true, clip: await union(page, ["view"]) });
  await page.screenshot({ path: join(ROOT, "docs/teach-fig7.png"), fullPage: true, clip: await union(page, ["teach-fig7-box"]) });
  console.log("docs/teach-{walk,live,live-view,ablation,ablation-view,fig7}.png");
} finally {
  await close();
  server.stop();
}
