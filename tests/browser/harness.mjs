// Shared set-up for the browser tests: a static server on 127.0.0.1 and Debian's Chromium driven by
// playwright-core (never a downloaded browser).
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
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

/** Serves the repository root; returns {url, stop}. */
export async function serve() {
  const port = await freePort();
  const server = spawn("python3", ["-m", "http.server", String(port), "--bind", "127.0.0.1"], { cwd: ROOT, stdio: "ignore" });
  const url = `http://127.0.0.1:${port}`;
  for (let i = 0; i < 100; i++) {
    try { if ((await fetch(`${url}/www/index.html`)).ok) return { url, stop: () => server.kill() }; } catch { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  server.kill();
  throw new Error("the static server did not start");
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

/** A tiny test runner: named checks, a summary line, a non-zero exit on failure. */
export function checks() {
  let passed = 0; const failed = [];
  return {
    ok(cond, name, detail = "") {
      if (cond) { passed++; console.log(`  ok   ${name}`); } else { failed.push(name); console.log(`  FAIL ${name} ${detail}`); }
    },
    finish() {
      console.log(`${passed} passed, ${failed.length} failed`);
      process.exitCode = failed.length ? 1 : 0;
    },
  };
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
  const payload = Buffer.concat([Buffer.from("Exif\0\0", "latin1"), tiff]);
  const app1 = Buffer.alloc(4);
  app1.writeUInt16BE(0xffe1, 0);
  app1.writeUInt16BE(payload.length + 2, 2);
  if (jpeg[0] !== 0xff || jpeg[1] !== 0xd8) throw new Error("not a JPEG");
  return Buffer.concat([jpeg.subarray(0, 2), app1, payload, jpeg.subarray(2)]);
}
