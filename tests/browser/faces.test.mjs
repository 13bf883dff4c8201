// Every face, the same corpus (issue 30 item 3): each file of the hostile corpus (tests/hostile-corpus.mjs)
// is written to a temporary folder and given to each face of finepose, with a good partner (the
// bundled model or photo of www/assets/default.json):
//   the native CLI        target/release/finepose detect --model M --image I
//   the Node CLI          node www/cli.mjs --model M --image I
//   the npm API           Model.fromBytes(bytes, name) / Photo.decode(bytes, name) of pkg/finepose.js, in a
//                         worker thread (so that a hang can be timed out and a panic cannot poison the
//                         next call)
//   the page              the file picked in its model or photo input (the site, as every browser test)
// Each must refuse it without a crash, a panic or a hang (a time limit per call): exit code 1 with a
// message on standard error, an Error thrown, or a message shown on the page (which keeps the model
// and photo it had); and the message must name the file and the problem (the entry's `expect`,
// matched outside the file name). The npm API is given bytes: its messages name the problem, and the
// file only where they can (see FACES).
//
//   node tests/browser/faces.test.mjs            the checks, each message printed
//   node tests/browser/faces.test.mjs --table    also writes the table into docs/RELIABILITY.md
import { spawnSync } from "node:child_process";
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { Worker } from "node:worker_threads";
import test from "node:test";
import { ROOT, serve, browser, checker, pageErrors } from "./harness.mjs";
import { CORPUS } from "../hostile-corpus.mjs";

const WRITE_TABLE = process.argv.includes("--table");
const CALL_LIMIT_MS = 30_000; // per call of a CLI or the API
const PAGE_LIMIT_MS = 10_000; // per file given to the page
const pair = JSON.parse(readFileSync(join(ROOT, "www/assets/default.json"), "utf8"));
const GOOD = { model: join(ROOT, "www", pair.model), photo: join(ROOT, "www", pair.image) };
const NATIVE = join(ROOT, "target/release/finepose");
if (!existsSync(NATIVE)) throw new Error("target/release/finepose is not built: run cargo build --release");

/** The faces, in the table's order; namesFile: whether its messages can name the file. */
const FACES = [
  { id: "native", title: "`finepose detect`", namesFile: true },
  { id: "node", title: "`node www/cli.mjs`", namesFile: true },
  // Model.fromBytes(bytes, name) and Photo.decode(bytes, name) put the name in their errors.
  { id: "api", title: "npm API", namesFile: true },
  { id: "page", title: "the page", namesFile: true },
];

const started = Date.now();
const dir = mkdtempSync(join(tmpdir(), "finepose-faces-"));
process.once("exit", () => rmSync(dir, { recursive: true, force: true }));
for (const c of CORPUS) writeFileSync(join(dir, c.name), c.bytes);

// results[name][face] = {refused, crashed, message, ms}
const results = Object.fromEntries(CORPUS.map((c) => [c.name, {}]));

/** A CLI on one corpus file with the good partner: refused = exit code 1, crashed = a signal, a panic or an uncaught exception. */
function cli(command, prefix, c) {
  const file = join(dir, c.name);
  const args = [...prefix, "--model", c.kind === "model" ? file : GOOD.model, "--image", c.kind === "photo" ? file : GOOD.photo];
  const t0 = performance.now();
  const r = spawnSync(command, args, { encoding: "utf8", timeout: CALL_LIMIT_MS, stdio: ["ignore", "pipe", "pipe"] });
  const ms = performance.now() - t0;
  const stderr = (r.stderr ?? "").trim();
  const crashed = r.error !== undefined || r.signal !== null || /panicked|RUST_BACKTRACE|RuntimeError|unreachable|\n\s+at /.test(stderr);
  // The message: the last line of standard error (a CLI may print notes before it).
  return { refused: r.status === 1, crashed, message: stderr.split("\n").pop() ?? "", ms, detail: r.error?.code === "ETIMEDOUT" ? "timed out" : `exit ${r.status}, signal ${r.signal}` };
}

/** The npm API on one corpus file, in a fresh worker thread (terminated past the time limit). */
function api(c) {
  const code = `
    import { parentPort, workerData } from "node:worker_threads";
    import { readFileSync } from "node:fs";
    const { initSync, Model, Photo } = await import(workerData.pkg);
    initSync({ module: readFileSync(workerData.wasm) });
    const t0 = performance.now();
    try {
      const made = workerData.kind === "model" ? Model.fromBytes(workerData.bytes, workerData.name) : Photo.decode(workerData.bytes, workerData.name);
      made.free();
      parentPort.postMessage({ threw: false, ms: performance.now() - t0 });
    } catch (e) {
      parentPort.postMessage({ threw: true, isError: e instanceof Error, message: String(e?.message ?? e), ms: performance.now() - t0 });
    }`;
  return new Promise((resolve) => {
    const w = new Worker(new URL(`data:text/javascript,${encodeURIComponent(code)}`), {
      workerData: { pkg: new URL(`file://${join(ROOT, "pkg/finepose.js")}`).href, wasm: join(ROOT, "pkg/finepose_bg.wasm"), kind: c.kind, name: c.name, bytes: new Uint8Array(c.bytes) },
    });
    const timer = setTimeout(() => { w.terminate(); resolve({ refused: false, crashed: true, message: "", ms: CALL_LIMIT_MS, detail: "timed out" }); }, CALL_LIMIT_MS);
    w.once("message", (m) => {
      clearTimeout(timer);
      w.terminate();
      resolve({ refused: m.threw && m.isError, crashed: /RuntimeError|unreachable|panicked/.test(m.message ?? ""), message: m.message ?? "", ms: m.ms, detail: m.threw ? "threw" : "accepted" });
    });
    w.once("error", (e) => { clearTimeout(timer); resolve({ refused: false, crashed: true, message: String(e), ms: 0, detail: "the worker failed" }); });
  });
}

/**
 * Whether `r` is a clean refusal whose message names the file (if the face can) and the problem: a
 * check of `check` (harness.mjs's checker), whose promise is returned.
 */
function judge(check, face, c, r) {
  const namesFile = r.message.includes(c.name);
  const namesProblem = c.expect.test(r.message.split(c.name).join(""));
  r.namesFile = namesFile;
  r.namesProblem = namesProblem;
  r.ok = r.refused && !r.crashed && namesProblem && (namesFile || !face.namesFile);
  const checked = check(r.ok, `${face.id}: ${c.name} (${c.problem}) is refused with a message naming ${face.namesFile ? "the file and " : ""}the problem`,
    JSON.stringify({ detail: r.detail, crashed: r.crashed, namesFile, namesProblem, message: r.message }));
  console.log(`  info   ${r.ms.toFixed(0).padStart(5)} ms  ${r.message}`);
  return checked;
}

await test("every face refuses each file of the hostile corpus with a message naming it", async (t) => {
  const check = checker(t);
  for (const face of FACES.filter((f) => f.id !== "page")) {
    for (const c of CORPUS) {
      const r = face.id === "native" ? cli(NATIVE, ["detect"], c)
        : face.id === "node" ? cli(process.execPath, [join(ROOT, "www/cli.mjs")], c)
        : await api(c);
      results[c.name][face.id] = r;
      await judge(check, face, c, r);
    }
  }

  // ---- The page: each file picked in its input, the message read where the user reads it -----------

  const server = await serve();
  const { context, close } = await browser();
  try {
    const page = await context.newPage();
    const errors = pageErrors(page, "uncaught: ");
    await page.goto(server.page);
    await page.waitForFunction(() => ["idle", "error"].includes(document.body.dataset.state), null, { timeout: 30000 });
    const inputs = () => page.evaluate(() => ({
      model: document.getElementById("model-info").textContent,
      photo: document.getElementById("photo-info").textContent,
    }));
    const before = await inputs();
    const mimeType = (name) => ({ glb: "model/gltf-binary", gltf: "model/gltf+json", png: "image/png", jpg: "image/jpeg", webp: "image/webp" })[name.split(".").pop()] ?? "application/octet-stream";
    const face = FACES.find((f) => f.id === "page");
    let kept = true;
    for (const c of CORPUS) {
      const t0 = performance.now();
      await page.setInputFiles(c.kind === "model" ? "#model-file" : "#image-file", { name: c.name, mimeType: mimeType(c.name), buffer: c.bytes });
      const shown = await page.waitForFunction((n) => document.body.dataset.error?.includes(n), c.name, { timeout: PAGE_LIMIT_MS })
        .then(() => page.evaluate(() => {
          const el = document.getElementById("error");
          return { visible: !el.hidden && el.getClientRects().length > 0, message: el.textContent, state: document.body.dataset.state };
        }))
        .catch(() => ({ visible: false, message: "", state: "no message" }));
      const ms = performance.now() - t0;
      const now = await inputs();
      kept &&= now.model === before.model && now.photo === before.photo;
      const r = { refused: shown.visible && shown.state === "error", crashed: errors.length > 0, message: shown.message, ms, detail: shown.state };
      results[c.name].page = r;
      await judge(check, face, c, r);
    }
    await check(kept, "the page keeps the model and photo it had through every hostile file", JSON.stringify(await inputs()).slice(0, 200));
    await check(errors.length === 0, "no uncaught exception and no console error in the page", errors.join(" | "));
  } finally {
    await close();
    server.stop();
  }
});

const seconds = (Date.now() - started) / 1000;
const all = CORPUS.flatMap((c) => FACES.map((f) => results[c.name][f.id]));
console.log(`  info ${CORPUS.length} inputs × ${FACES.length} faces = ${all.length} calls, ${all.filter((r) => r.ok).length} refused as they should be, ${seconds.toFixed(1)} s`);

// ---- The table (--table): one row per input, one column per face ---------------------------------

if (WRITE_TABLE) {
  const cut = (s, n) => (s.length > n ? `${s.slice(0, n - 1).trimEnd()}…` : s);
  const cell = (text) => text.replaceAll("|", "\\|").replaceAll("\n", " ");
  const mark = (f, r) => (!r.ok ? "✘" : r.namesFile ? "✔" : "◐");
  const rows = CORPUS.map((c) => {
    // The loaders' own sentence, which every face wraps: the API's message without its name.
    const core = results[c.name].api.message.replace(/^the (model|photo) “[^”]*”: /, "");
    const wrapped = (f) => {
      const r = results[c.name][f.id];
      const m = r.message.split(`${dir}/`).join(""); // the temporary folder out: the file's name is left
      return `${mark(f, r)} ${cell(core && m.includes(core) ? m.replace(core, "…") : cut(m, 120))}`;
    };
    return `| \`${c.name}\` | ${c.problem} | ${FACES.map((f) => (f.id === "api" ? `${mark(f, results[c.name].api)} ${cell(cut(results[c.name].api.message, 130))}` : wrapped(f))).join(" | ")} |`;
  });
  const ok = all.filter((r) => r.ok).length;
  const count = (m) => CORPUS.flatMap((c) => FACES.map((f) => mark(f, results[c.name][f.id]))).filter((x) => x === m).length;
  const section = `## Every face, the same corpus (issue 30, item 3)

The hostile corpus of \`tests/hostile-corpus.mjs\` (${CORPUS.length} files: the page test's ten, and
inputs of \`tests/hostile_loaders.rs\` cheap to make in JS) given to each face, with a good partner
(the bundled model or photo), by

    node tests/browser/faces.test.mjs --table

which runs the checks and writes this section (the page as every browser test: the built site from a
sub-path, or \`FINEPOSE_PAGE=www\`). A face passes an input when it refuses it cleanly — the CLIs exit
with code 1 and a message on standard error, the npm API throws an \`Error\`, the page shows the
message and keeps the model and photo it had — with no crash, panic or hang (${CALL_LIMIT_MS / 1000} s a call,
${PAGE_LIMIT_MS / 1000} s on the page), and its message names the file and the problem.

${CORPUS.length} inputs × ${FACES.length} faces: ${ok} of ${all.length} pass (${seconds.toFixed(0)} s) — ${count("✔")} ✔, ${count("◐")} ◐, ${count("✘")} ✘. ✔ refused, the message naming
the file and the problem; ◐ refused, the message naming the problem but not the file; ✘ not so.
The npm API's column is its own sentence (\`Model.fromBytes(bytes, name)\` and
\`Photo.decode(bytes, name)\` begin it with \`the model “NAME”: \` / \`the photo “NAME”: \`, the
loaders' sentence after); in the others "…" stands for the loaders' sentence, so each cell shows how that
face names the file (the CLIs are given a path in a temporary folder, left out here).

| input | what is wrong | ${FACES.map((f) => f.title).join(" | ")} |
|---|---|${FACES.map(() => "---|").join("")}
${rows.join("\n")}
`;
  const path = join(ROOT, "docs/RELIABILITY.md");
  let doc = readFileSync(path, "utf8");
  const heading = "## Every face, the same corpus (issue 30, item 3)";
  const at = doc.indexOf(heading);
  if (at >= 0) {
    const next = doc.indexOf("\n## ", at + heading.length);
    doc = doc.slice(0, at) + section + (next >= 0 ? doc.slice(next) : "");
  } else {
    const notDone = doc.indexOf("## Not done");
    doc = notDone >= 0 ? `${doc.slice(0, notDone)}${section}\n${doc.slice(notDone)}` : `${doc.trimEnd()}\n\n${section}`;
  }
  writeFileSync(path, doc);
  console.log(`  info the table is in docs/RELIABILITY.md (${rows.length} rows)`);
}
