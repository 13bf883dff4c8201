// The hostile corpus every face is given (issue 30 item 3): broken models and photos, made here as
// small buffers (nothing fetched, nothing large written). Used by tests/browser/hostile.test.mjs (the
// page: its file inputs and a drop) and tests/browser/faces.test.mjs (the native CLI, `node
// www/cli.mjs`, the npm API and the page, with the table in docs/RELIABILITY.md).
//
// Each entry: {name: the file name, kind: "model" | "photo", bytes: a Buffer, problem: a short phrase
// of what is wrong, expect: a regex the message must match (outside the file name) for it to name the
// problem, page: whether tests/browser/hostile.test.mjs drops it (the first ten, its fixed list)}.
import { readFileSync } from "node:fs";
import { deflateSync } from "node:zlib";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";

const ROOT = join(dirname(fileURLToPath(import.meta.url)), "..");

function crc32(buf) {
  let c = ~0;
  for (const b of buf) {
    c ^= b;
    for (let k = 0; k < 8; k++) c = (c >>> 1) ^ (0xedb88320 & -(c & 1));
  }
  return ~c >>> 0;
}

function pngChunk(kind, data) {
  const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
  const body = Buffer.concat([Buffer.from(kind, "latin1"), data]);
  const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(body));
  return Buffer.concat([len, body, crc]);
}

const PNG_SIGNATURE = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

/** A PNG of `w` × `h` pixels (`colour`: 2 RGB, 0 grey; 8 bits) whose one IDAT holds `idat`. */
function png(w, h, colour, idat) {
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4);
  ihdr[8] = 8; ihdr[9] = colour;
  return Buffer.concat([PNG_SIGNATURE, pngChunk("IHDR", ihdr), pngChunk("IDAT", idat), pngChunk("IEND", Buffer.alloc(0))]);
}

/** A PNG whose header claims `w` × `h` RGB pixels, with one tiny IDAT and IEND. */
export function pngHeader(w, h) {
  return png(w, h, 2, Buffer.from([0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]));
}

/** A real decompression bomb: `n` × `n` grey pixels, all zero, deflated (a few tens of kB). */
function pngBomb(n) {
  return png(n, n, 0, deflateSync(Buffer.alloc(n * (n + 1)), { level: 9 }));
}

/** A .glb of `json` and the binary chunk `bin`. */
export function glb(json, bin) {
  const pad = (b, fill) => Buffer.concat([b, Buffer.alloc((4 - (b.length % 4)) % 4, fill)]);
  const j = pad(Buffer.from(JSON.stringify(json)), 0x20);
  const b = pad(bin, 0);
  const head = Buffer.alloc(12);
  head.write("glTF", 0, "latin1"); head.writeUInt32LE(2, 4); head.writeUInt32LE(12 + 8 + j.length + 8 + b.length, 8);
  const chunkHead = (len, kind) => { const h = Buffer.alloc(8); h.writeUInt32LE(len, 0); h.write(kind, 4, "latin1"); return h; };
  return Buffer.concat([head, chunkHead(j.length, "JSON"), j, chunkHead(b.length, "BIN\0"), b]);
}

/** One primitive of three vertices (no indices) in `mode` (4 = triangles, 0 = points): its JSON and binary. */
function threeVertex(positions, mode = 4) {
  const bin = Buffer.from(new Float32Array(positions).buffer);
  return [{
    asset: { version: "2.0" }, scene: 0, scenes: [{ nodes: [0] }], nodes: [{ mesh: 0 }],
    meshes: [{ primitives: [{ attributes: { POSITION: 0 }, mode }] }],
    accessors: [{ bufferView: 0, componentType: 5126, count: 3, type: "VEC3" }],
    bufferViews: [{ buffer: 0, byteLength: bin.length }], buffers: [{ byteLength: bin.length }],
  }, bin];
}

const threeVertexGlb = (positions, mode) => glb(...threeVertex(positions, mode));

/** The one-triangle model with its JSON changed by `edit`, as a .glb. */
function triangleGlb(edit) {
  const [json, bin] = threeVertex([0, 0, 0, 1, 0, 0, 0, 1, 0]);
  edit(json);
  return glb(json, bin);
}

const lack = readFileSync(join(ROOT, "www/assets/models/lack.glb"));
const jpeg = readFileSync(join(ROOT, "tests/data/images/quadrants_progressive.jpg"));
const sos = jpeg.indexOf(Buffer.from([0xff, 0xda])); // cut before the first scan: no pixels at all
const text = Buffer.from("These are my shopping notes, not a model and not a photograph.\n");

/** The progressive JPEG with its frame header (SOF2) claiming 65500 × 65500 pixels. */
function hugeJpegHeader() {
  const b = Buffer.from(jpeg);
  const sof = b.indexOf(Buffer.from([0xff, 0xc2]));
  b.writeUInt16BE(65500, sof + 5); b.writeUInt16BE(65500, sof + 7);
  return b;
}

/** A glTF (JSON) whose one buffer is the external file `uri`, which is not there. */
function externalBuffer(uri) {
  const [json] = threeVertex([0, 0, 0, 1, 0, 0, 0, 1, 0]);
  json.buffers[0].uri = uri;
  return Buffer.from(JSON.stringify(json));
}

const entry = (name, kind, bytes, problem, expect, page = false) => ({ name, kind, bytes, problem, expect, page });

/** The corpus: the page test's ten first, then inputs from tests/hostile_loaders.rs. */
export const CORPUS = [
  entry("truncated.glb", "model", lack.subarray(0, 100), "a .glb cut after 100 bytes", /truncated/i, true),
  entry("wrong-magic.glb", "model", Buffer.concat([Buffer.from("gLTX"), lack.subarray(4)]), "a .glb whose magic is not glTF", /not glTF/i, true),
  entry("notes-renamed.glb", "model", text, "a text file renamed .glb", /not glTF/i, true),
  entry("nan-positions.glb", "model", threeVertexGlb([NaN, 0, 0, 1, 0, 0, 0, 1, 0], 4), "a vertex position is NaN", /NaN|finite/i, true),
  entry("no-triangles.glb", "model", threeVertexGlb([0, 0, 0, 1, 0, 0, 0, 1, 0], 0), "points only, no triangles", /no triangles/i, true),
  entry("empty.glb", "model", Buffer.alloc(0), "an empty model file", /empty/i, true),
  entry("huge-header.png", "photo", pngHeader(30000, 30000), "a PNG header of 30000 × 30000 pixels", /30000|pixels|too large|limit/i, true),
  entry("truncated.jpg", "photo", jpeg.subarray(0, sos), "a JPEG cut before its first scan", /truncated|end|incomplete|scan|corrupt|invalid|format/i, true),
  entry("notes-renamed.png", "photo", text, "a text file renamed .png", /not|unsupported|unknown|format|recogni/i, true),
  entry("empty.png", "photo", Buffer.alloc(0), "an empty photo file", /empty/i, true),
  // From tests/hostile_loaders.rs, where they are cheap to make here.
  entry("version-3.glb", "model", (() => { const b = Buffer.from(lack); b.writeUInt32LE(3, 4); return b; })(), "a .glb of container version 3", /version 3/i),
  entry("chunk-past-end.glb", "model", (() => { const b = Buffer.from(lack); b.writeUInt32LE(0xffffffff, 12); return b; })(), "its JSON chunk claims 4 GB", /chunk 0 claims|chunk/i),
  entry("cyclic-nodes.glb", "model", triangleGlb((j) => { j.nodes = [{ mesh: 0, children: [1] }, { children: [2] }, { children: [1] }]; }), "a node graph with a cycle", /cycle/i),
  entry("huge-index-count.glb", "model", triangleGlb((j) => {
    j.accessors.push({ componentType: 5125, type: "SCALAR", count: 150_000_000 });
    j.meshes[0].primitives[0].indices = 1;
  }), "an index accessor of 150 million entries (no data)", /50000000|more than the limit|too many/i),
  entry("index-out-of-range.glb", "model", (() => {
    const [j, bin] = threeVertex([0, 0, 0, 1, 0, 0, 0, 1, 0]);
    const b = Buffer.concat([bin, Buffer.from([0, 0, 1, 0, 9, 0, 0, 0])]);
    j.buffers[0].byteLength = b.length;
    j.bufferViews.push({ buffer: 0, byteOffset: 36, byteLength: 6 });
    j.accessors.push({ bufferView: 1, componentType: 5123, type: "SCALAR", count: 3 });
    j.meshes[0].primitives[0].indices = 1;
    return glb(j, b);
  })(), "a triangle index (9) past its 3 vertices", /vertex 9|only 3 vertices|out of range/i),
  entry("draco.glb", "model", triangleGlb((j) => { j.extensionsRequired = ["KHR_draco_mesh_compression"]; }), "Draco-compressed (a required extension)", /KHR_draco_mesh_compression/),
  entry("external-buffer.gltf", "model", externalBuffer("tri.bin"), "its buffer is an external file (tri.bin), not there", /external|tri\.bin/i),
  entry("bad-base64.gltf", "model", externalBuffer("data:application/gltf-buffer;base64,@@@@"), "its buffer's data URI is not base64", /base64/i),
  entry("photo-as-model.glb", "model", readFileSync(join(ROOT, "www/assets/default.png")), "a PNG photo given as the model", /not glTF/i),
  entry("bomb.png", "photo", pngBomb(6400), "a decompression bomb: 6400 × 6400 pixels in a few kB", /6400|megapixels|pixels|limit/i),
  entry("huge-header.jpg", "photo", hugeJpegHeader(), "a JPEG frame header of 65500 × 65500 pixels", /65500|megapixels|pixels|limit/i),
  entry("no-pixels.png", "photo", png(0, 10, 2, Buffer.from([0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01])), "a PNG header of 0 × 10 pixels", /0 × 10|no pixels|zero|empty/i),
  // A format the page hands to the browser's decoder (the CLIs do not read WebP): its signature, then junk.
  entry("broken.webp", "photo", Buffer.concat([Buffer.from("RIFF"), Buffer.from([20, 0, 0, 0]), Buffer.from("WEBPVP8 "), text.subarray(0, 12)]), "a WebP signature with no image after it", /not a PNG or JPEG|cannot decode/i),
  entry("model-as-photo.jpg", "photo", lack, "a .glb model given as the photo", /not a PNG or JPEG|not|unsupported|unknown|format/i),
];

/** The page test's fixed list (tests/browser/hostile.test.mjs): [file name, kind, bytes, regex]. */
export const PAGE_HOSTILE = CORPUS.filter((c) => c.page).map((c) => [c.name, c.kind, c.bytes, c.expect]);
