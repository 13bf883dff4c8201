// Shared set-up for the browser tests: a static server on 127.0.0.1, Debian's Chromium driven by
// playwright-core (never a downloaded browser), and the named checks of a file on node:test's runner.
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { cpSync, existsSync, mkdirSync, mkdtempSync, readdirSync, rmSync, statSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import net from "node:net";
import { chromium } from "playwright-core";

export const ROOT = join(dirname(fileURLToPath(import.meta.url)), "..", "..");

async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, "127.0.0.1", () => { const { port } = s.address(); s.close(() => resolve(port)); });
    s.on("error", reject);
  });
}

/** The page under test: the deployable site (scripts/build-site.sh) unless FINEPOSE_PAGE=www. */
export const LAYOUT = process.env.FINEPOSE_PAGE ?? "site";
// The sub-path the site is served from: two levels, as on a project page of a static host, so that a
// URL that leaves the folder (root-absolute, or "../") misses.
const SUB_PATH = "demo/finepose/";

/** The newest modification time of the files under `path`, except those named in `skip`, ms. */
function newest(path, skip = []) {
  const st = statSync(path);
  if (!st.isDirectory()) return st.mtimeMs;
  return Math.max(0, ...readdirSync(path).filter((e) => !skip.includes(e)).map((e) => newest(join(path, e))));
}

/**
 * Serves the page on 127.0.0.1 and returns
 *   {url: the origin, page: the page's URL (ends in "/"), pageDir: the folder served as the page,
 *    scope: the URL prefix every request of the page must stay under, pkg: finepose.js relative to
 *    the page, scratch: a fresh folder in the served tree for the test's files (relative(pageDir, f)
 *    is a file's URL from the page), stop}.
 * By default (FINEPOSE_PAGE=site) a copy of site/ sits at /demo/finepose/ of a temporary root, scope
 * being that sub-path; the copy keeps the tests' files out of site/. With FINEPOSE_PAGE=www (the
 * layout of scripts/demo.sh, or `layout: "www"`) the repository root is served, the page at /www/.
 */
export async function serve({ layout = LAYOUT } = {}) {
  let root, pageDir, pagePath, scratch, pkg, tmp = null;
  if (layout === "site") {
    const site = join(ROOT, "site");
    if (!existsSync(join(site, "index.html"))) throw new Error("site/ is not built: run scripts/build-site.sh (or set FINEPOSE_PAGE=www)");
    // A site older than its sources would test yesterday's page.
    const sources = Math.max(newest(join(ROOT, "www"), ["cli.mjs"]), newest(join(ROOT, "pkg/finepose.js")), newest(join(ROOT, "pkg/finepose_bg.wasm")));
    if (sources > newest(site) + 1) throw new Error("site/ is older than www/ or pkg/: run scripts/build-site.sh (or set FINEPOSE_PAGE=www)");
    tmp = mkdtempSync(join(tmpdir(), "finepose-site-"));
    root = tmp;
    pagePath = `/${SUB_PATH}`;
    pageDir = join(tmp, SUB_PATH);
    cpSync(site, pageDir, { recursive: true });
    scratch = join(pageDir, "test-files");
    pkg = "pkg/finepose.js";
  } else if (layout === "www") {
    root = ROOT;
    pagePath = "/www/";
    pageDir = join(ROOT, "www");
    scratch = join(ROOT, "target", `browser-test-${process.pid}`); // inside the served root, ignored by git
    pkg = "../pkg/finepose.js";
  } else {
    throw new Error(`FINEPOSE_PAGE must be "site" or "www", not "${layout}"`);
  }
  mkdirSync(scratch, { recursive: true });
  const port = await freePort();
  const server = spawn("python3", ["-m", "http.server", String(port), "--bind", "127.0.0.1"], { cwd: root, stdio: "ignore" });
  const url = `http://127.0.0.1:${port}`;
  const page = `${url}${pagePath}`;
  const cleanUp = () => {
    server.kill();
    rmSync(tmp ?? scratch, { recursive: true, force: true });
  };
  // A test that throws before its finally block must not leave the server or the files behind.
  process.once("exit", cleanUp);
  for (let i = 0; i < 100; i++) {
    try {
      if ((await fetch(`${page}index.html`)).ok) {
        return { url, page, pageDir, scope: layout === "site" ? page : `${url}/`, pkg, scratch, stop: cleanUp };
      }
    } catch { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  cleanUp();
  throw new Error("the static server did not start");
}

/**
 * Records the URL of every http(s) request the browser context makes (its pages and their workers);
 * `outside(scope)` lists those not under `scope` (serve()'s: the site's sub-path when the site is
 * under test, where a URL that left the folder would fail on a real host).
 */
export function watchRequests(context) {
  const urls = [];
  context.on("request", (r) => { const u = r.url(); if (/^https?:/.test(u)) urls.push(u); });
  return { urls, outside: (scope) => urls.filter((u) => !u.startsWith(scope)) };
}

/**
 * The page's console errors and uncaught exceptions (the latter after `uncaught`), as they come:
 * the array every test checks is empty at its end.
 * @param {import("playwright-core").Page} page
 * @param {string} [uncaught] what precedes an uncaught exception's message
 */
export function pageErrors(page, uncaught = "") {
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(uncaught + String(e)));
  return errors;
}

/** Launches headless Chromium with a fresh profile; returns {context, close}. */
export async function browser() {
  const dir = mkdtempSync(join(tmpdir(), "finepose-chromium-"));
  const context = await chromium.launchPersistentContext(dir, {
    executablePath: "/usr/bin/chromium",
    headless: true,
    viewport: { width: 1280, height: 800 },
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
      "--disable-component-update", "--disable-sync"],
  });
  return { context, close: async () => { await context.close(); rmSync(dir, { recursive: true, force: true }); } };
}

/**
 * The named checks of a test file on node:test's runner: `const check = checker(t)` in the file's
 * test (`test(title, async (t) => ...)`), then `await check(cond, name, detail)` reports a subtest
 * `name` that passes when `cond` holds and otherwise fails with `detail`. A failed check is a named
 * FAIL and the process exits non-zero, but the file goes on to its later checks; an exception (a
 * wait that times out) fails the file's test, named, with the checks before it reported.
 * @param {import("node:test").TestContext} t
 * @returns {(cond: unknown, name: string, detail?: string) => Promise<void>}
 */
export function checker(t) {
  return (cond, name, detail = "") => t.test(name, () => assert.ok(cond, detail || "the condition does not hold"));
}

/**
 * The JPEG `jpeg` with an Exif block (APP1, little-endian TIFF) stating FocalLengthIn35mmFilm = `mm`,
 * written here byte by byte (not by the Rust code under test): IFD0 holds only the Exif IFD
 * pointer (0x8769), the Exif IFD only tag 0xA405 (SHORT).
 */
export function withExif35mm(jpeg, mm) {
  const tiff = Buffer.alloc(8 + 2 + 12 + 4 + 2 + 12 + 4);
  tiff.write("II", 0, "latin1");
  tiff.writeUInt16LE(42, 2);
  tiff.writeUInt32LE(8, 4);
  tiff.writeUInt16LE(1, 8); // IFD0: one entry
  tiff.writeUInt16LE(0x8769, 10); tiff.writeUInt16LE(4, 12); tiff.writeUInt32LE(1, 14); tiff.writeUInt32LE(26, 18);
  tiff.writeUInt32LE(0, 22); // no next IFD
  tiff.writeUInt16LE(1, 26); // Exif IFD: one entry
  tiff.writeUInt16LE(0xa405, 28); tiff.writeUInt16LE(3, 30); tiff.writeUInt32LE(1, 32); tiff.writeUInt16LE(mm, 36);
  tiff.writeUInt32LE(0, 40);
  return withExif(jpeg, tiff);
}

/**
 * The JPEG `jpeg` with an Exif block stating Orientation (tag 0x0112, SHORT) = `orientation`, as a
 * phone writes for a photo taken turned (6: the stored pixels must be turned 90° clockwise to be
 * upright); byte by byte, like withExif35mm.
 */
export function withOrientation(jpeg, orientation) {
  const tiff = Buffer.alloc(8 + 2 + 12 + 4);
  tiff.write("II", 0, "latin1");
  tiff.writeUInt16LE(42, 2);
  tiff.writeUInt32LE(8, 4);
  tiff.writeUInt16LE(1, 8); // IFD0: one entry
  tiff.writeUInt16LE(0x0112, 10); tiff.writeUInt16LE(3, 12); tiff.writeUInt32LE(1, 14); tiff.writeUInt16LE(orientation, 18);
  tiff.writeUInt32LE(0, 22); // no next IFD
  return withExif(jpeg, tiff);
}

/** The JPEG `jpeg` with an APP1 Exif segment holding the TIFF block `tiff`, right after its SOI. */
function withExif(jpeg, tiff) {
  const payload = Buffer.concat([Buffer.from("Exif\0\0", "latin1"), tiff]);
  const app1 = Buffer.alloc(4);
  app1.writeUInt16BE(0xffe1, 0);
  app1.writeUInt16BE(payload.length + 2, 2);
  if (jpeg[0] !== 0xff || jpeg[1] !== 0xd8) throw new Error("not a JPEG");
  return Buffer.concat([jpeg.subarray(0, 2), app1, payload, jpeg.subarray(2)]);
}
