//! Writing a [`Mesh`] as a binary glTF 2.0 file (`.glb`), after the Khronos glTF 2.0
//! specification (<https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html>, §4.4 "GLB File
//! Format Specification").
//!
//! Layout: one node and one mesh per part (node and mesh named after the part, so part ids and
//! names survive a write → read round trip), all nodes at the root of the one scene, no
//! transforms. Each part's primitive has flat shading: vertices are split per face, every
//! triangle's corners carry its unit normal (vertices shared only where position and normal are
//! both equal), with `POSITION` (float32, exact `min`/`max`), `NORMAL` (float32) and indices
//! (uint16 when the part has at most 65 535 vertices, else uint32), one material (matte grey).
//! Every buffer view starts on a 4-byte boundary; the JSON chunk is padded with spaces and the
//! binary chunk with zeros to 4 bytes, as §4.4.3 requires.
//!
//! The JSON is written with `serde_json` rather than the `gltf` crate's `gltf-json` types: the
//! document is small and fixed, and the reader module is the one place that interprets glTF.

use crate::geometry::Vector3;
use crate::model::mesh::Mesh;
use serde_json::{Value, json};
use std::collections::HashMap;

/// glTF component type of 32-bit floats.
const FLOAT: u32 = 5126;
/// glTF component type of unsigned 16-bit integers.
const UNSIGNED_SHORT: u32 = 5123;
/// glTF component type of unsigned 32-bit integers.
const UNSIGNED_INT: u32 = 5125;
/// Buffer view target of vertex attributes.
const ARRAY_BUFFER: u32 = 34962;
/// Buffer view target of indices.
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// Primitive mode of triangle lists.
const TRIANGLES: u32 = 4;

/// The flat-shaded vertices and indices of one part.
struct PartGeometry {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u32>,
}

/// Splits the triangles of `part` into flat-shaded vertices, shared only when positions are
/// bit-identical and normals agree to 1e-6 (the two triangles of a planar quad), keeping the
/// first normal.
fn part_geometry(mesh: &Mesh, part: u32) -> PartGeometry {
    let mut g = PartGeometry {
        positions: Vec::new(),
        normals: Vec::new(),
        indices: Vec::new(),
    };
    let mut seen: HashMap<([u32; 3], [i64; 3]), u32> = HashMap::new();
    for (t, _) in mesh
        .triangle_parts()
        .iter()
        .enumerate()
        .filter(|(_, p)| **p == part)
    {
        let n = mesh.triangle_normal(t);
        let len = n.norm();
        // A zero-area triangle has no normal; +Y keeps the NORMAL accessor unit length.
        let unit = if len > 0.0 && len.is_finite() {
            n / len
        } else {
            Vector3::y()
        };
        let normal = [unit.x as f32, unit.y as f32, unit.z as f32];
        for p in mesh.triangle(t) {
            let position = [p.x as f32, p.y as f32, p.z as f32];
            let key = (
                position.map(f32::to_bits),
                [unit.x, unit.y, unit.z].map(|c| (c * 1e6).round() as i64),
            );
            let index = *seen.entry(key).or_insert_with(|| {
                g.positions.push(position);
                g.normals.push(normal);
                (g.positions.len() - 1) as u32
            });
            g.indices.push(index);
        }
    }
    g
}

/// Appends `bytes` to the binary chunk, padded with zeros to 4 bytes, and returns a buffer view
/// over them.
fn push_view(bin: &mut Vec<u8>, bytes: &[u8], target: u32) -> Value {
    let offset = bin.len();
    bin.extend_from_slice(bytes);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target})
}

/// Componentwise min and max of float triples (at least one).
fn min_max(values: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for v in values {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

/// The mesh as a binary glTF 2.0 file: one node + mesh per part (named after the part), flat
/// normals, `asset.generator` = `"finepose"`, the scene named `name`. Positions are written as
/// float32 (model frame, metres, as in the [`Mesh`]); a part without triangles becomes a node
/// without a mesh.
pub fn write_glb(mesh: &Mesh, name: &str) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let (mut nodes, mut meshes, mut accessors, mut views) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (part, part_name) in mesh.part_names().iter().enumerate() {
        let g = part_geometry(mesh, part as u32);
        if g.indices.is_empty() {
            nodes.push(json!({"name": part_name}));
            continue;
        }
        // As f64 so the JSON holds the float32 values exactly (serde_json would print an f32's
        // shortest decimal, which reads back as a different f64).
        let (lo, hi) = min_max(&g.positions);
        let (lo, hi) = (lo.map(f64::from), hi.map(f64::from));
        let floats = |v: &[[f32; 3]]| {
            v.iter()
                .flatten()
                .flat_map(|c| c.to_le_bytes())
                .collect::<Vec<u8>>()
        };
        let position_view = views.len();
        views.push(push_view(&mut bin, &floats(&g.positions), ARRAY_BUFFER));
        let normal_view = views.len();
        views.push(push_view(&mut bin, &floats(&g.normals), ARRAY_BUFFER));
        let (index_bytes, index_type): (Vec<u8>, u32) =
            if g.positions.len() <= usize::from(u16::MAX) {
                (
                    g.indices
                        .iter()
                        .flat_map(|&i| (i as u16).to_le_bytes())
                        .collect(),
                    UNSIGNED_SHORT,
                )
            } else {
                (
                    g.indices.iter().flat_map(|&i| i.to_le_bytes()).collect(),
                    UNSIGNED_INT,
                )
            };
        let index_view = views.len();
        views.push(push_view(&mut bin, &index_bytes, ELEMENT_ARRAY_BUFFER));
        let first = accessors.len();
        accessors.push(json!({
            "bufferView": position_view, "componentType": FLOAT, "count": g.positions.len(), "type": "VEC3",
            "min": lo, "max": hi,
        }));
        accessors.push(json!({"bufferView": normal_view, "componentType": FLOAT, "count": g.normals.len(), "type": "VEC3"}));
        accessors.push(json!({"bufferView": index_view, "componentType": index_type, "count": g.indices.len(), "type": "SCALAR"}));
        nodes.push(json!({"name": part_name, "mesh": meshes.len()}));
        meshes.push(json!({
            "name": part_name,
            "primitives": [{
                "attributes": {"POSITION": first, "NORMAL": first + 1},
                "indices": first + 2, "material": 0, "mode": TRIANGLES,
            }],
        }));
    }
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "finepose"},
        "scene": 0,
        "scenes": [{"name": name, "nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "materials": [{
            "name": "matte grey",
            "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.78, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8},
        }],
    });
    if !meshes.is_empty() {
        doc["meshes"] = Value::Array(meshes);
        doc["accessors"] = Value::Array(accessors);
        doc["bufferViews"] = Value::Array(views);
        doc["buffers"] = json!([{"byteLength": bin.len()}]);
    }
    glb(&doc, &bin)
}

/// Wraps a JSON document and its binary buffer into the GLB container (§4.4): a 12-byte header,
/// the JSON chunk padded with spaces, the BIN chunk (when not empty) padded with zeros.
fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_bytes = doc.to_string().into_bytes();
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = 12 + 8 + json_bytes.len() + bin_chunk;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;
    use crate::model::catalog::catalog;

    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    /// Splits a GLB into its JSON document and binary chunk, checking the container on the way.
    fn parse(glb: &[u8]) -> (Value, Vec<u8>) {
        assert_eq!(&glb[0..4], b"glTF");
        assert_eq!(u32_at(glb, 4), 2);
        assert_eq!(u32_at(glb, 8) as usize, glb.len());
        let json_len = u32_at(glb, 12) as usize;
        assert_eq!(&glb[16..20], b"JSON");
        assert_eq!(json_len % 4, 0);
        let doc: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
        let rest = &glb[20 + json_len..];
        if rest.is_empty() {
            return (doc, Vec::new());
        }
        let bin_len = u32_at(rest, 0) as usize;
        assert_eq!(&rest[4..8], b"BIN\0");
        assert_eq!(bin_len % 4, 0);
        assert_eq!(rest.len(), 8 + bin_len);
        (doc, rest[8..].to_vec())
    }

    fn floats(bin: &[u8], view: &Value) -> Vec<f32> {
        let (o, l) = (
            view["byteOffset"].as_u64().unwrap() as usize,
            view["byteLength"].as_u64().unwrap() as usize,
        );
        bin[o..o + l]
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    #[test]
    fn every_catalog_model_writes_a_consistent_glb() {
        for m in catalog() {
            let glb = write_glb(&m.mesh, m.name);
            let (doc, bin) = parse(&glb);
            assert_eq!(doc["asset"]["version"], "2.0");
            assert_eq!(doc["asset"]["generator"], "finepose");
            assert_eq!(
                doc["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
                bin.len()
            );
            let names: Vec<&str> = doc["nodes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n["name"].as_str().unwrap())
                .collect();
            let want: Vec<&str> = m.mesh.part_names().iter().map(String::as_str).collect();
            assert_eq!(names, want, "{}: one node per part, in order", m.name);
            let views = doc["bufferViews"].as_array().unwrap();
            for v in views {
                assert_eq!(v["byteOffset"].as_u64().unwrap() % 4, 0);
                let end = v["byteOffset"].as_u64().unwrap() + v["byteLength"].as_u64().unwrap();
                assert!(end as usize <= bin.len());
            }
            let accessors = doc["accessors"].as_array().unwrap();
            let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            let mut triangles = 0;
            for (part, node) in doc["nodes"].as_array().unwrap().iter().enumerate() {
                let mesh_index = node["mesh"].as_u64().unwrap() as usize;
                let prim = &doc["meshes"][mesh_index]["primitives"][0];
                let pos = &accessors[prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
                let nor = &accessors[prim["attributes"]["NORMAL"].as_u64().unwrap() as usize];
                let idx = &accessors[prim["indices"].as_u64().unwrap() as usize];
                let count = pos["count"].as_u64().unwrap() as usize;
                assert_eq!(nor["count"].as_u64().unwrap() as usize, count);
                let part_tris = m
                    .mesh
                    .triangle_parts()
                    .iter()
                    .filter(|p| **p as usize == part)
                    .count();
                assert_eq!(idx["count"].as_u64().unwrap() as usize, 3 * part_tris);
                triangles += part_tris;
                let p = floats(&bin, &views[pos["bufferView"].as_u64().unwrap() as usize]);
                assert_eq!(p.len(), 3 * count);
                for k in 0..3 {
                    let col = p.iter().skip(k).step_by(3).map(|&c| c as f64);
                    let (a, b) = (
                        col.clone().fold(f64::INFINITY, f64::min),
                        col.fold(f64::NEG_INFINITY, f64::max),
                    );
                    // serde_json's default parser may be 1 ulp off in f64 (the validator's test reads
                    // the text exactly); as float32 the values must be equal.
                    assert_eq!(pos["min"][k].as_f64().unwrap() as f32, a as f32);
                    assert_eq!(pos["max"][k].as_f64().unwrap() as f32, b as f32);
                    lo[k] = lo[k].min(a);
                    hi[k] = hi[k].max(b);
                }
                for n in
                    floats(&bin, &views[nor["bufferView"].as_u64().unwrap() as usize]).chunks(3)
                {
                    let len = (n[0] as f64).hypot(n[1] as f64).hypot(n[2] as f64);
                    assert!((len - 1.0).abs() < 1e-6);
                }
            }
            assert_eq!(triangles, m.mesh.triangles().len());
            // The accessors' bounds together are the mesh's bounds (to float32 precision).
            let b = m.mesh.bounds();
            for k in 0..3 {
                assert!(
                    (lo[k] - b.min[k]).abs() < 1e-6 && (hi[k] - b.max[k]).abs() < 1e-6,
                    "{}",
                    m.name
                );
            }
        }
    }

    #[test]
    fn flat_normals_point_out_of_each_face_and_indices_rebuild_the_triangles() {
        // A single triangle in the plane z = 1, counter-clockwise from +z.
        let mesh = Mesh::new(
            vec![
                Point3::new(0.0, 0.0, 1.0),
                Point3::new(1.0, 0.0, 1.0),
                Point3::new(0.0, 2.0, 1.0),
            ],
            vec![[0, 1, 2]],
            vec![],
            vec![],
        )
        .unwrap();
        let (doc, bin) = parse(&write_glb(&mesh, "one"));
        assert_eq!(doc["scenes"][0]["name"], "one");
        let views = doc["bufferViews"].as_array().unwrap();
        assert_eq!(
            floats(&bin, &views[0]),
            vec![0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 2.0, 1.0]
        );
        assert_eq!(
            floats(&bin, &views[1]),
            vec![0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]
        );
        let o = views[2]["byteOffset"].as_u64().unwrap() as usize;
        let idx: Vec<u16> = bin[o..o + 6]
            .chunks(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        assert_eq!(idx, vec![0, 1, 2]);
        assert_eq!(doc["accessors"][2]["componentType"], UNSIGNED_SHORT);
        // 6 index bytes padded to 8: the chunk stays aligned.
        assert_eq!(bin.len(), 36 + 36 + 8);
    }

    #[test]
    fn a_cube_shares_vertices_only_within_a_face() {
        let cube = crate::model::shapes::cuboid(Point3::origin(), Point3::new(1.0, 1.0, 1.0));
        let mesh = Mesh::new(cube.positions, cube.triangles, vec![], vec![]).unwrap();
        let (doc, _) = parse(&write_glb(&mesh, "cube"));
        // 6 faces × 4 corners: each corner split three ways, shared by the face's two triangles.
        assert_eq!(doc["accessors"][0]["count"], 24);
        assert_eq!(doc["accessors"][2]["count"], 36);
    }

    #[test]
    fn the_gltf_crate_reads_back_every_part_with_its_triangles() {
        // An independent parser: node names, triangle counts and positions survive the trip.
        for m in catalog() {
            let glb = write_glb(&m.mesh, m.name);
            let doc = ::gltf::Gltf::from_slice(&glb).unwrap();
            let blob = doc.blob.clone().unwrap();
            let nodes: Vec<_> = doc.nodes().collect();
            assert_eq!(nodes.len(), m.mesh.part_names().len());
            for (part, node) in nodes.iter().enumerate() {
                assert_eq!(node.name(), Some(m.mesh.part_names()[part].as_str()));
                let prim = node.mesh().unwrap().primitives().next().unwrap();
                let reader = prim.reader(|_| Some(&blob[..]));
                let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
                let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
                let ours: Vec<usize> = (0..m.mesh.triangles().len())
                    .filter(|&t| m.mesh.triangle_parts()[t] as usize == part)
                    .collect();
                assert_eq!(indices.len(), 3 * ours.len());
                for (k, &t) in ours.iter().enumerate() {
                    for (c, p) in m.mesh.triangle(t).iter().enumerate() {
                        let q = positions[indices[3 * k + c] as usize];
                        assert!(
                            (p - Point3::new(q[0] as f64, q[1] as f64, q[2] as f64)).norm() < 1e-6
                        );
                    }
                }
            }
        }
    }
}
