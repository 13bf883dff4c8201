// The Node entry point (www/cli.mjs, the wasm session headless) prints the same detections as the
// native CLI for the same inputs and seed.
import { execFileSync } from "node:child_process";
import { readFileSync, writeFileSync, mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import test from "node:test";
import { ROOT, checker, withExif35mm } from "./harness.mjs";

test("node www/cli.mjs against the native CLI", async (t) => {
  const check = checker(t);
  const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
  const model = join(ROOT, "www", pair.model);
  const image = join(ROOT, "www", pair.image);
  const focal = String(pair.view.focal);
  const tmp = mkdtempSync(join(tmpdir(), "finepose-cli-"));
  const [wasmWork, nativeWork] = [join(tmp, "wasm-work.json"), join(tmp, "native-work.json")];
  const wasm = JSON.parse(execFileSync("node", [join(ROOT, "www/cli.mjs"), "--model", model, "--image", image, "--focal", focal, "--work", wasmWork], { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] }));
  const native = JSON.parse(execFileSync(join(ROOT, "target/release/finepose"), ["detect", "--model", model, "--image", image, "--focal", focal, "--work", nativeWork], { encoding: "utf8" }));
  await check(wasm.detections.length > 0, "the Node entry point reports detections");
  await check(JSON.stringify(wasm.detections) === JSON.stringify(native.detections), "they equal the native CLI's, number for number");
  // --work: each stage's kernel work, the same counts in wasm as natively (the times aside).
  const counts = (file) => Object.fromEntries(Object.entries(JSON.parse(readFileSync(file, "utf8"))).map(([stage, { ms, ...c }]) => [stage, c]));
  const [cw, cn] = [counts(wasmWork), counts(nativeWork)];
  await check(JSON.stringify(cw) === JSON.stringify(cn) && cn.scoring?.renders > 0,
    "--work: the kernels' work per stage, the same in wasm as natively", `${JSON.stringify(cw.scoring)} vs ${JSON.stringify(cn.scoring)}`);
  let failed = false;
  try {
    execFileSync("node", [join(ROOT, "www/cli.mjs"), "--model", image, "--image", image], { stdio: "pipe" });
  } catch (e) {
    failed = e.status === 1 && /finepose: .{20,}/.test(String(e.stderr));
  }
  await check(failed, "a bad model is an error with a message and exit code 1");

  // --help, a misspelt option, a malformed number; --time-limit keeps the best verified so far.
  const cli = (...argv) => {
    try {
      return { status: 0, stdout: execFileSync("node", [join(ROOT, "www/cli.mjs"), ...argv], { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] }) };
    } catch (e) {
      return { status: e.status, stdout: String(e.stdout), stderr: String(e.stderr) };
    }
  };
  const help = cli("--help");
  await check(help.status === 0 && /Usage: node www\/cli\.mjs/.test(help.stdout) && /--time-limit/.test(help.stdout), "--help prints the usage and every option", help.stdout.slice(0, 80));
  const typo = cli("--model", model, "--image", image, "--focl", focal);
  await check(typo.status === 1 && /--focl/.test(typo.stderr), "a misspelt option is an error naming it", typo.stderr);
  const badSeed = cli("--model", model, "--image", image, "--seed", "one");
  await check(badSeed.status === 1 && /--seed must be an integer/.test(badSeed.stderr), "a malformed number is an error saying what is wanted", badSeed.stderr);
  const early = cli("--model", model, "--image", image, "--focal", focal, "--time-limit", "0.001");
  const earlyJson = early.status === 0 ? JSON.parse(early.stdout) : null;
  await check(earlyJson?.stopped === true && earlyJson.detections.length > 0 && earlyJson.detections.length <= wasm.detections.length,
    "--time-limit stops at the first verified detections, marked stopped", JSON.stringify({ status: early.status, stopped: earlyJson?.stopped, n: earlyJson?.detections?.length }));
  await check(wasm.stopped === undefined, "a run to its end is not marked stopped");
  const nativeEarly = JSON.parse(execFileSync(join(ROOT, "target/release/finepose"), ["detect", "--model", model, "--image", image, "--focal", focal, "--time-limit", "0"], { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] }));
  await check(nativeEarly.stopped === true && nativeEarly.detections.length > 0, "finepose detect --time-limit does the same natively", JSON.stringify({ stopped: nativeEarly.stopped, n: nativeEarly.detections.length }));

  // A photo whose Exif states a 35 mm equivalent focal length: both entry points use it, in original
  // pixels (f = 35 mm · diagonal / 43.27 mm), and say so.
  const photoPath = join(ROOT, "tests/data/fetched/photos/val/home.jpg");
  const exifJpeg = join(mkdtempSync(join(tmpdir(), "finepose-exif-")), "home-exif.jpg");
  writeFileSync(exifJpeg, withExif35mm(readFileSync(photoPath), 35));
  const size = (b) => { // the JPEG frame header's size
    for (let i = 2; i < b.length; ) { const m = b[i + 1], n = b.readUInt16BE(i + 2); if (m >= 0xc0 && m <= 0xc2) return [b.readUInt16BE(i + 7), b.readUInt16BE(i + 5)]; i += 2 + n; }
    throw new Error("no frame header");
  };
  const [w, h] = size(readFileSync(exifJpeg));
  const expected = (35 * Math.hypot(w, h)) / Math.hypot(36, 24);
  for (const [who, run] of [
    ["native", () => execFileSync(join(ROOT, "target/release/finepose"), ["detect", "--model", model, "--image", exifJpeg, "--top", "1"], { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] })],
    ["Node", () => execFileSync("node", [join(ROOT, "www/cli.mjs"), "--model", model, "--image", exifJpeg], { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] })],
  ]) {
    const out = JSON.parse(run());
    const f = out.detections[0]?.f;
    await check(out.focal_source === "exif" && Math.abs(f - expected) < 1e-6 * expected, `${who}: the focal length comes from Exif`, `${out.focal_source}, f ${f} vs ${expected.toFixed(3)} (${w} × ${h})`);
  }
});
