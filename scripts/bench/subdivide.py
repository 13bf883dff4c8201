#!/usr/bin/env python3
"""Writes a GLB whose every triangle is split into k x k coplanar sub-triangles (k per edge).

The shape, its creases and its outline stay exactly the same, only the triangle count grows
(n -> n k^2), so `finepose detect` on the result times the pipeline against model complexity
alone. Vertices on a shared edge are shared between the two sides (no cracks, no new boundary
edges). Nodes, part names and materials are kept; each primitive's POSITION and NORMAL are
interpolated, indices become u32. Standard library only.

    scripts/bench/subdivide.py IN.glb OUT.glb K        # K = 1 copies the geometry
"""
import json
import struct
import sys

FLOAT, U8, U16, U32 = 5126, 5121, 5123, 5125


def read_glb(path):
    data = open(path, "rb").read()
    magic, _version, _length = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67, "not a GLB"
    off, doc, binary = 12, None, b""
    while off < len(data):
        n, kind = struct.unpack_from("<II", data, off)
        chunk = data[off + 8 : off + 8 + n]
        if kind == 0x4E4F534A:
            doc = json.loads(chunk)
        elif kind == 0x004E4942:
            binary = chunk
        off += 8 + n
    return doc, binary


def accessor(doc, binary, i):
    a = doc["accessors"][i]
    v = doc["bufferViews"][a["bufferView"]]
    base = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a["type"]]
    fmt = {FLOAT: "f", U8: "B", U16: "H", U32: "I"}[a["componentType"]]
    size = struct.calcsize(fmt)
    stride = v.get("byteStride", size * width)
    return [struct.unpack_from("<" + fmt * width, binary, base + j * stride) for j in range(a["count"])]


def split(positions, normals, triangles, k):
    """k x k split of each triangle; returns new positions, normals, triangles."""
    out_p, out_n, out_t, index = [], [], [], {}

    def vertex(tri, i, j):
        # Barycentric (i, j, k - i - j) / k on corners (a, b, c) of `tri`. A vertex is keyed by the
        # corners it lies between and its weights on them, so both triangles of an edge share it.
        weights = {}
        for corner, w in zip(tri, (i, j, k - i - j)):
            if w:
                weights[corner] = weights.get(corner, 0) + w
        key = tuple(sorted(weights.items()))
        if key not in index:
            index[key] = len(out_p)
            out_p.append(tuple(sum(positions[c][d] * w for c, w in key) / k for d in range(3)))
            n = [sum(normals[c][d] * w for c, w in key) / k for d in range(3)] if normals else [0.0, 0.0, 1.0]
            norm = sum(x * x for x in n) ** 0.5 or 1.0
            out_n.append(tuple(x / norm for x in n))
        return index[key]

    for tri in triangles:
        for i in range(k):
            for j in range(k - i):
                a, b, c = vertex(tri, i, j), vertex(tri, i + 1, j), vertex(tri, i, j + 1)
                out_t.append((a, b, c))
                if i + j < k - 1:
                    out_t.append((b, vertex(tri, i + 1, j + 1), c))
    return out_p, out_n, out_t


def main():
    src, dst, k = sys.argv[1], sys.argv[2], int(sys.argv[3])
    doc, binary = read_glb(src)
    new_bin, accessors, views = bytearray(), [], []

    def push(payload, target, acc):
        while len(new_bin) % 4:
            new_bin.append(0)
        views.append({"buffer": 0, "byteOffset": len(new_bin), "byteLength": len(payload), "target": target})
        new_bin.extend(payload)
        acc["bufferView"] = len(views) - 1
        accessors.append(acc)
        return len(accessors) - 1

    total = 0
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            assert prim.get("mode", 4) == 4, "triangles only"
            pos = accessor(doc, binary, prim["attributes"]["POSITION"])
            nrm = accessor(doc, binary, prim["attributes"]["NORMAL"]) if "NORMAL" in prim["attributes"] else None
            if "indices" in prim:
                flat = [i[0] for i in accessor(doc, binary, prim["indices"])]
            else:
                flat = list(range(len(pos)))
            tris = [tuple(flat[t : t + 3]) for t in range(0, len(flat), 3)]
            p, n, t = split(pos, nrm, tris, k)
            total += len(t)
            lo = [min(v[d] for v in p) for d in range(3)]
            hi = [max(v[d] for v in p) for d in range(3)]
            attrs = {
                "POSITION": push(struct.pack("<%df" % (3 * len(p)), *[c for v in p for c in v]), 34962,
                                 {"componentType": FLOAT, "count": len(p), "type": "VEC3", "min": lo, "max": hi}),
                "NORMAL": push(struct.pack("<%df" % (3 * len(n)), *[c for v in n for c in v]), 34962,
                               {"componentType": FLOAT, "count": len(n), "type": "VEC3"}),
            }
            prim["indices"] = push(struct.pack("<%dI" % (3 * len(t)), *[i for tri in t for i in tri]), 34963,
                                   {"componentType": U32, "count": 3 * len(t), "type": "SCALAR"})
            prim["attributes"] = attrs
    while len(new_bin) % 4:
        new_bin.append(0)
    doc["accessors"], doc["bufferViews"], doc["buffers"] = accessors, views, [{"byteLength": len(new_bin)}]
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    with open(dst, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(new_bin)))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(new_bin), 0x004E4942) + bytes(new_bin))
    print(f"{dst}: {total} triangles (k = {k})", file=sys.stderr)


if __name__ == "__main__":
    main()
