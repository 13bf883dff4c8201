// The README's picture of several models in the page: the two-object scene of
// tests/browser/models.test.mjs (KALLAX and LACK apart over a validation photo, `finepose scenes
// --seed 9101 --first 15 --count 1 --objects 2 --clean`, written to target/shots-models/), both models
// loaded by the URL API and run to the end: the page's picture with each model's outline in its colour, and the legend.
//   docs/models-two.png
// Usage: node scripts/screenshot-models.mjs (after scripts/build-wasm.sh --release and cargo build
// --release; the validation photos come from scripts/fetch_photos.sh).
import { ROOT, serve, browser } from "../tests/browser/harness.mjs";
import { readFileSync } from "node:fs";
import { execFileSync } from "node:child_process";
import { join } from "node:path";

const SHOTS = join(ROOT, "target/shots-models");
const MODELS = ["kallax.glb", "lack.glb"];
execFileSync(join(ROOT, "scripts/fetch_photos.sh"), { stdio: "inherit" });
execFileSync(join(ROOT, "target/release/finepose"), ["scenes", "--out", SHOTS, "--seed", "9101", "--first", "15", "--count", "1",
  "--objects", "2", "--models", MODELS.map((m) => join(ROOT, "www/assets/models", m)).join(","),
  "--backgrounds", join(ROOT, "tests/data/fetched/photos/val"), "--clean"], { stdio: ["ignore", "ignore", "inherit"] });
const gt = JSON.parse(readFileSync(join(SHOTS, "gt/0015.json"), "utf8"));
const server = await serve({ layout: "www" }); // the repository root: the scene is in target/
const { context, close } = await browser();
try {
  const page = await context.newPage();
  await page.setViewportSize({ width: 960, height: 1100 }); // the picture and its legend on one screen
  const q = new URLSearchParams([...MODELS.map((m) => ["model", `../target/shots-models/models/${m}`]),
    ["image", "../target/shots-models/images/0015.png"], ["focal", String(gt.objects[0].f)], ["run", "1"]]);
  await page.goto(`${server.url}/www/?${q}`);
  await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 180000 });
  if (await page.evaluate(() => document.body.dataset.state) !== "done") throw new Error("the run failed");
  // The picture and the legend of the models' colours under it.
  const box = await page.evaluate(() => {
    const r = [document.getElementById("view"), document.getElementById("model-legend")]
      .filter(Boolean).map((e) => e.getBoundingClientRect());
    const x0 = Math.min(...r.map((b) => b.left)), y0 = Math.min(...r.map((b) => b.top));
    const x1 = Math.max(...r.map((b) => b.right)), y1 = Math.max(...r.map((b) => b.bottom));
    return { x: x0, y: y0, width: x1 - x0, height: y1 - y0 };
  });
  await page.screenshot({ path: join(ROOT, "docs/models-two.png"), clip: box, fullPage: true });
  console.log("docs/models-two.png", JSON.stringify(box));
} finally {
  await close();
  server.stop();
}
