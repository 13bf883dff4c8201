// Teaching in the page (issue 29): after a run on the bundled scene (LACK, focal length known),
// - the live score: "Sliders to detection #1" puts the slider pose at the detection and its terms
//   equal the detection's (the score by term's first column, every term); moving the azimuth slider
//   away changes them and lowers the score; moving it back returns them exactly; Snap from a pose
//   turned away brings the score back up; a drag on the picture moves the pose; no main-thread task over 50 ms while the sliders move
//   (Long Tasks API);
// - the guided walk: every step opens with its stage's picture (the stage view it names, drawn) and
//   its text, with the run's own counts filled in; Back and Next step through;
// - the ablation: the full preset ranks the verified candidates by their reported score (detection
//   #1 first); every ranking equals one recomputed here from the candidates' features and weights
//   with the unticked terms' weights zero; the paper's "D + L" row (correspondences only) reorders
//   them on this scene;
// - Fig. 7: the rank of the first search candidate within Eq. 9 0.1 and 0.05 of detection #1, the
//   0.05 one no earlier than the 0.1 one, and the curve's data agree with the core's errors.
import test from "node:test";
import { serve, browser, checker } from "./harness.mjs";

test("teaching in the page", async (t) => {
  const check = checker(t);
  const srv = await serve();
  const { context, close } = await browser();
  try {
    const page = await context.newPage();
    const errors = [];
    page.on("pageerror", (e) => errors.push(String(e)));
    await page.addInitScript(() => {
      window.__longTasks = [];
      new PerformanceObserver((list) => { for (const e of list.getEntries()) window.__longTasks.push(e.duration); })
        .observe({ type: "longtask", buffered: true });
    });
    await page.goto(`${srv.page}index.html?focal=1130.703008630829&run=1`);
    await page.waitForFunction(() => ["done", "error"].includes(document.body.dataset.state), null, { timeout: 180000 });
    await check(await page.evaluate(() => document.body.dataset.state) === "done", "the run on the bundled scene finishes");
    await page.waitForFunction(() => window.finepose.teach?.ranking && window.finepose.teach?.fig7, null, { timeout: 30000 });
    await check(await page.isVisible("#teach"), "the teaching panel shows after the run");

    // ---- The live score ----
    const scoreTable = await page.evaluate(() => [...document.querySelectorAll('#score-table td.term[data-rank="0"]')].map((td) => Number(td.dataset.term)));
    await page.click("#teach-to-detection");
    await page.waitForFunction(() => window.finepose.teach.live?.atDetection === "detection #1", null, { timeout: 30000 });
    const at = await page.evaluate(() => window.finepose.teach.live);
    const pose = at.terms.filter((_, i) => i !== 11 && i !== 12);
    const tablePose = scoreTable.filter((_, i) => i !== 11 && i !== 12);
    await check(scoreTable.length === 19 && pose.every((v, i) => Math.abs(v - tablePose[i]) < 1e-9),
      "at detection #1 every term but the inliers' equals the score table's", JSON.stringify({ pose, tablePose }));
    await check(at.inliers >= 5, "the correspondences that agree with the detection's pose are counted", String(at.inliers));
    const seq0 = at.seq;
    const azimuth = await page.$("#s-azimuth");
    const before = await azimuth.evaluate((e) => e.value);
    await page.evaluate(() => { window.__longTasks.length = 0; });
    // Move the azimuth 10° away, one step of 0.5° at a time (keyboard: one input event each).
    await azimuth.focus();
    for (let i = 0; i < 20; i++) await page.keyboard.press("ArrowRight");
    await page.waitForFunction((s) => window.finepose.teach.live.seq > s && !window.finepose.teach.live.atDetection, seq0, { timeout: 30000 });
    await page.waitForTimeout(1500); // the last pose's answer
    const away = await page.evaluate(() => window.finepose.teach.live);
    await check(away.features[0] < at.features[0] - 0.05 && away.score < at.score - 0.5,
      "turned 10° away the edge coverage and the score fall", `coverage ${at.features[0]} -> ${away.features[0]}, score ${at.score} -> ${away.score}`);
    for (let i = 0; i < 20; i++) await page.keyboard.press("ArrowLeft");
    await check(await azimuth.evaluate((e) => e.value) === before, "the azimuth slider is back where it was");
    await page.waitForFunction(() => window.finepose.teach.live.atDetection === "detection #1", null, { timeout: 30000 });
    const back = await page.evaluate(() => window.finepose.teach.live);
    await check(back.terms.every((v, i) => v === at.terms[i]) && back.score === at.score, "moved back, the terms return exactly");
    // Main-thread tasks over 50 ms (Long Tasks API) during that sweep and, if it had any, during a
    // second sweep away and back: the page's own work per move is a few ms (the outline's render, the
    // table's numbers), so a slow handler fails both; a stall from the machine's other load (a shared
    // 2-core machine) would have to strike twice.
    const sweeps = [await page.evaluate(() => window.__longTasks.slice())];
    if (sweeps[0].length) {
      await page.evaluate(() => { window.__longTasks.length = 0; });
      for (const key of ["ArrowRight", "ArrowLeft"]) for (let i = 0; i < 20; i++) await page.keyboard.press(key);
      await page.waitForFunction(() => window.finepose.teach.live.atDetection === "detection #1", null, { timeout: 30000 });
      await page.waitForTimeout(500);
      sweeps.push(await page.evaluate(() => window.__longTasks.slice()));
    }
    console.log(`  figures: main-thread tasks over 50 ms per sweep of 40 slider moves: ${sweeps.map((s) => JSON.stringify(s.map(Math.round))).join(", ")}`);
    await check(sweeps.some((s) => s.length === 0), "no main-thread task over 50 ms while the sliders move", JSON.stringify(sweeps));
    // Snap from 4° away.
    for (let i = 0; i < 8; i++) await page.keyboard.press("ArrowRight");
    await page.waitForTimeout(1500);
    const turned = await page.evaluate(() => window.finepose.teach.live);
    await page.click("#teach-snap");
    await page.waitForFunction(() => window.finepose.teach.live.atDetection === "the snapped pose", null, { timeout: 30000 });
    const snapped = await page.evaluate(() => window.finepose.teach.live);
    console.log(`  figures: score at #1 ${at.score.toFixed(3)}, 10° away ${away.score.toFixed(3)}, 4° away ${turned.score.toFixed(3)}, snapped ${snapped.score.toFixed(3)}`);
    await check(snapped.score > turned.score + 0.5, "Snap from a pose turned 4° raises its score", `${turned.score} -> ${snapped.score}`);

    // A drag on the picture moves the slider pose across the photo, and it is scored.
    const seq1 = await page.evaluate(() => window.finepose.teach.live.seq);
    const x0 = Number(await page.$eval("#s-x", (e) => e.value));
    const box = await page.$eval("#view", (e) => { e.scrollIntoView({ block: "start" }); return e.getBoundingClientRect().toJSON(); });
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    for (let i = 1; i <= 10; i++) await page.mouse.move(box.x + box.width / 2 + 4 * i, box.y + box.height / 2);
    await page.mouse.up();
    await page.waitForFunction((s) => window.finepose.teach.live.seq > s, seq1, { timeout: 30000 });
    const x1 = Number(await page.$eval("#s-x", (e) => e.value));
    await check(x1 > x0 + 20, "a drag on the picture moves the slider pose across the photo, and it is scored", `x ${x0} -> ${x1}`);

    // ---- The guided walk ----
    await page.click("#walk-start");
    const steps = await page.evaluate(() => window.finepose.teach.walkSteps);
    let walked = 0;
    for (let i = 0; i < steps.length; i++) {
      await page.waitForFunction((k) => window.finepose.teach.walk?.step === k, i);
      await page.evaluate(() => window.finepose.drawing);
      const w = await page.evaluate(() => {
        const view = document.getElementById("stage-view").value;
        return { view, text: document.getElementById("walk-text").textContent, title: document.getElementById("walk-title").textContent,
          equation: document.getElementById("walk-equation").textContent, drawn: window.finepose.viewTimes[view] !== undefined };
      });
      if (w.view === steps[i].view && w.text.length > 80 && !/\{\w+\}/.test(w.text) && w.title && w.equation && w.drawn) walked++;
      else console.log(`  step ${i}: ${JSON.stringify(w)}`);
      if (i < steps.length - 1) await page.click("#walk-forward");
    }
    await check(walked === steps.length && steps.length >= 8, `every step of the walk (${steps.length}) opens with its picture, its text and its equation`, `${walked} of ${steps.length}`);
    await page.click("#walk-back");
    await check(await page.evaluate(() => window.finepose.teach.walk.step) === steps.length - 2, "Back steps back");
    const hitsText = await page.evaluate(() => { const h = window.finepose.teach.walkSteps.findIndex((s) => s.id === "hits"); return h; });
    for (let i = steps.length - 2; i > hitsText; i--) await page.click("#walk-back");
    const said = await page.evaluate(() => ({ text: document.getElementById("walk-text").textContent, counts: window.finepose.teach.counts }));
    await check(said.text.includes(said.counts.hits.toLocaleString("en")) && said.text.includes(`${said.counts.points} 3D interest points`),
      "the detectors' step names the run's own counts", said.text);
    await page.click("#walk-close");

    // ---- The ablation ----
    const { candidates, ranking: full } = await page.evaluate(() => window.finepose.teach);
    /** The ranking recomputed here: the ticked groups' terms and the bias, best first, ties by index. */
    const GROUP_TERMS = { corr: [11, 12], hog: [3, 4], region: [5], chamfer: [6, 7, 8, 9], texture: [10], coverage: [0, 1, 2, 13], size: [14], colour: [15, 16, 17] };
    const rank = (groups) => {
      const on = new Set([18, ...groups.flatMap((g) => GROUP_TERMS[g])]);
      return candidates.candidates.map((c, index) => ({ index, s: c.features.reduce((a, x, i) => a + (on.has(i) ? x * candidates.weights[i] : 0), 0) }))
        .sort((a, b) => b.s - a.s || a.index - b.index).map((c) => c.index);
    };
    await check(full.order.length >= 2, "several verified candidates are ranked", String(full.order.length));
    const byScore = candidates.candidates.map((c, index) => ({ index, s: c.score })).sort((a, b) => b.s - a.s || a.index - b.index).map((c) => c.index);
    await check(full.bestRank === 1 && full.order.join() === byScore.join(), "with every term the ranking is the reported score's, detection #1 first", `${full.order} vs ${byScore}`);
    await page.click('#teach-presets button[data-preset="dl"]');
    const dl = await page.evaluate(() => window.finepose.teach.ranking);
    await check(dl.groups.join() === "corr" && dl.order.join() === rank(["corr"]).join(), "the D + L preset ranks by the correspondence terms only", `${dl.groups} ${dl.order}`);
    console.log(`  figures: full ${full.order} (#1 at ${full.bestRank}), D + L ${dl.order} (#1 at ${dl.bestRank})`);
    await check(dl.order.join() !== full.order.join(), "with D + L only the ranking changes on this scene", `${full.order} vs ${dl.order}`);
    await page.click('#teach-groups input[data-group="hog"]');
    const hog = await page.evaluate(() => window.finepose.teach.ranking);
    await check(hog.order.join() === rank(["corr", "hog"]).join(), "ticking HOG ranks by both groups");
    await page.click('#teach-presets button[data-preset="full"]');
    await check(await page.evaluate(() => window.finepose.teach.ranking.bestRank) === 1, "the full preset restores detection #1 first");

    // ---- Fig. 7 ----
    const fig7 = await page.evaluate(() => ({ ...window.finepose.teach.fig7, errors: window.finepose.teach.errors, note: document.getElementById("teach-fig7-note").textContent }));
    const first = (th) => fig7.errors.findIndex((e) => e < th) + 1;
    await check(fig7.candidates === fig7.errors.length && fig7.candidates >= 10, "Fig. 7 covers every candidate of the search", String(fig7.candidates));
    await check(fig7.first["0.1"] >= 1 && fig7.first["0.1"] === first(0.1) && fig7.first["0.05"] === first(0.05) && fig7.first["0.05"] >= fig7.first["0.1"],
      "the first candidate within 0.1 and within 0.05 of detection #1, in the search's order", JSON.stringify(fig7.first));
    console.log(`  figures: Fig. 7 first within 0.1 ${fig7.first["0.1"]}, within 0.05 ${fig7.first["0.05"]} of ${fig7.candidates}`);
    await check(fig7.note.includes(`candidate ${fig7.first["0.1"]}`), "the figure's note names the rank", fig7.note);

    await check(errors.length === 0, "no uncaught error on the page", errors.join(" | "));
  } finally {
    await close();
    srv.stop();
  }
});
