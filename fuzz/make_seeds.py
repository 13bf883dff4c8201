"""Writes the seed corpora of fuzz/corpus/<target>/ (small files; run from the repository root):

  target/release/finepose models --out /tmp/fz-models && python3 fuzz/make_seeds.py /tmp/fz-models

fuzz_gltf: three catalog .glb files, the trimesh exporter files of tests/data/models/, the same split
as `JSON \\0BIN\\0 BIN` (the target's structured form), a .gltf with a data: URI and one with an
external buffer. fuzz_image: 6 parameter bytes (see fuzz_targets/fuzz_image.rs) + PNGs written here by
hand (1x1, 16-bit RGB, 16-bit grey+alpha, grey+alpha, 1-bit grey, palette with tRNS, RGBA) and the JPEG fixtures of
tests/data/images/. fuzz_contract: the docs/METHOD.md examples and variants. Only the standard library.
"""
import base64, json, os, struct, sys, zlib

root = os.getcwd()
models = sys.argv[1] if len(sys.argv) > 1 else "/tmp/fz-models"
out = os.path.join(root, "fuzz", "corpus")


def put(target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def split_glb(b):
    """(json bytes, bin bytes) of a .glb."""
    jlen = struct.unpack_from("<I", b, 12)[0]
    j = b[20:20 + jlen]
    rest = b[20 + jlen:]
    binc = rest[8:8 + struct.unpack_from("<I", rest, 0)[0]] if len(rest) >= 8 else b""
    return j, binc


# --- glTF
for name in ["lack", "billy", "micke"]:
    b = open(os.path.join(models, name + ".glb"), "rb").read()
    put("fuzz_gltf", name + ".glb", b)
    j, binc = split_glb(b)
    put("fuzz_gltf", name + ".split", j.rstrip(b" ") + b"\0BIN\0" + binc)
for name in ["trimesh_box", "trimesh_scene"]:
    b = open(os.path.join(root, "tests/data/models", name + ".glb"), "rb").read()
    put("fuzz_gltf", name + ".glb", b)
    j, binc = split_glb(b)
    put("fuzz_gltf", name + ".split", j.rstrip(b" ") + b"\0BIN\0" + binc)
tri = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<3H", 0, 1, 2) + b"\0\0"
doc = {
    "asset": {"version": "2.0"},
    "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64," + base64.b64encode(tri).decode()}],
    "bufferViews": [{"buffer": 0, "byteLength": 36, "byteStride": 12}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": 3,
         "sparse": {"count": 1, "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 0}}},
        {"bufferView": 1, "componentType": 5123, "type": "SCALAR", "count": 3},
    ],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}, {"attributes": {"POSITION": 0}, "mode": 5}]}],
    "nodes": [{"name": "root", "children": [1], "translation": [1, 2, 3], "rotation": [0, 1, 0, 0], "scale": [2, 2, -2]},
              {"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1]}],
    "scenes": [{"nodes": [0]}], "scene": 0,
    "extensionsRequired": ["KHR_mesh_quantization"], "extensionsUsed": ["KHR_mesh_quantization"],
}
put("fuzz_gltf", "triangle_data_uri.gltf", json.dumps(doc).encode())
doc["buffers"][0]["uri"] = "tri%20angle.bin"
put("fuzz_gltf", "triangle_external.split", json.dumps(doc).encode() + b"\0BIN\0" + tri)
del doc["buffers"][0]["uri"]
put("fuzz_gltf", "triangle_bin.split", json.dumps(doc).encode() + b"\0BIN\0" + tri)


# --- PNG by hand
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png(w, h, depth, colour, rows, plte=None, trns=None, interlace=0):
    raw = b"".join(b"\0" + r for r in rows)
    s = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, interlace))
    if plte:
        s += chunk(b"PLTE", plte)
    if trns:
        s += chunk(b"tRNS", trns)
    return s + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


params = bytes([255, 0, 4, 0, 3, 0])  # long side 1021, default pixel limit, rgba 4 x 3
shrink = bytes([1, 1, 9, 0, 7, 0])    # long side 5, 64 K pixels, rgba 9 x 7
put("fuzz_image", "rgb_1x1.png", params + png(1, 1, 8, 2, [b"\x01\x02\x03"]))
put("fuzz_image", "rgb16_3x2.png", params + png(3, 2, 16, 2, [struct.pack(">9H", *([0x8080, 0, 65535] * 3))] * 2))
put("fuzz_image", "grey_alpha_2x1.png", params + png(2, 1, 8, 4, [b"\x64\x00\x64\xff"]))
put("fuzz_image", "palette_4x2.png", params + png(4, 2, 2, 3, [b"\x1b", b"\xe4"], plte=bytes([220, 30, 30, 30, 200, 60, 40, 50, 210, 128, 128, 128]), trns=b"\xff\x80"))
put("fuzz_image", "grey1_16x2.png", params + png(16, 2, 1, 0, [b"\xaa\x55", b"\x0f\xf0"]))
put("fuzz_image", "rgba_12x8.png", shrink + png(12, 8, 8, 6, [bytes(sum(([x * 20, y * 30, 99, 255 - x * 10] for x in range(12)), [])) for y in range(8)]))
put("fuzz_image", "grey16_alpha_2x2.png", shrink + png(2, 2, 16, 4, [struct.pack(">4H", 1000, 65535, 50000, 0)] * 2))
for f in ["quadrants_palette.png", "quadrants_progressive.jpg", "quadrants_cmyk.jpg"]:
    put("fuzz_image", f, shrink + open(os.path.join(root, "tests/data/images", f), "rb").read())
put("fuzz_image", "render_table_depth.png", params + open(os.path.join(root, "tests/data/truth/render_table_depth.png"), "rb").read())

# --- JSON contracts
gt = {"image": "0001.png", "width": 640, "height": 480,
      "objects": [{"model": "lack.glb", "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0.0, 0.1, 3.0],
                   "f": 700.0, "bbox": [10, 20, 110, 220], "visible_fraction": 1.0}]}
put("fuzz_contract", "gt.json", json.dumps(gt).encode())
c, s = 0.6, 0.8
gt["objects"].append({"model": "billy.glb", "R": [[c, 0, s], [0, 1, 0], [-s, 0, c]], "t": [-0.5, 0.2, 4.5], "f": 512.25,
                      "bbox": [0.5, 1.5, 639.5, 479.0], "visible_fraction": 0.25})
put("fuzz_contract", "gt_two.json", json.dumps(gt, indent=1).encode())
det = {"detections": [{"model": "lack.glb", "score": 1.7, "R": [[1, 0, 0], [0, 0, -1], [0, 1, 0]], "t": [0.1, 0.0, 2.0],
                       "f": 700.0, "bbox": [1, 2, 3, 4]}], "timings_ms": {"edges": 12.5, "hog": 3}}
put("fuzz_contract", "det.json", json.dumps(det).encode())
put("fuzz_contract", "det_empty.json", b'{"detections": []}')
put("fuzz_contract", "det_unknown_keys.json", b'{"detections": [], "extra": {"a": [1e308, -0.0, null, true]}, "timings_ms": {}}')

# --- Sessions (arbitrary::Unstructured bytes, fuzz_targets/fuzz_session.rs): all 0xFF runs a whole
# session of the second model, uncropped, with a known focal length and the largest caps; all 0x00
# the smallest everything; the others mix the two with each focal kind.
put("fuzz_session", "whole.bin", b"\xff" * 200)
put("fuzz_session", "zeros.bin", b"\x00" * 64)
for k, focal in enumerate([b"\x00", b"\x01" + struct.pack("<d", float("nan")), b"\x02\x03", b"\x03\x10\x00"]):
    put("fuzz_session", f"focal{k}.bin", b"\x01\xff\xff" + focal + b"\x07" * 8 + b"\xff" * 24)
