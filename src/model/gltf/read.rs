//! Reading glTF 2.0 (`.glb`, `.gltf`) into one [`Mesh`].
//!
//! What is read: the default scene (`scene`, else scene 0; with no scenes at all, every root node),
//! its whole node hierarchy with `matrix` or TRS transforms (world = parent · local, column vectors),
//! and every primitive of mode TRIANGLES (4), TRIANGLE_STRIP (5) or TRIANGLE_FAN (6), indexed
//! (u8/u16/u32) or not, with POSITION as float or as the (normalized or not) 8/16-bit integers
//! KHR_mesh_quantization allows. Sparse accessors and accessors without a buffer view (zeros) are
//! honoured. A node whose world matrix mirrors (negative determinant) has its triangles' winding
//! flipped, as the specification requires, so every triangle of the result is counter-clockwise
//! seen from outside. Each node that contributes triangles becomes one part, named after the node
//! (or `node N`).
//!
//! **Why serde and not the `gltf` crate.** `gltf` 1.4 rejects every `extensionsRequired` entry
//! outside a fixed list compiled in through features: KHR_mesh_quantization is rejected
//! unconditionally (its own test asserts it), and KHR_materials_clearcoat/sheen/specular/volume and
//! others have no feature at all, so files from current exporters would be refused. Its validation
//! also reports problems as paths, not as the typed errors this loader promises. The loader needs
//! only a dozen JSON fields, so it deserialises exactly those with `serde_json` (which ignores
//! unknown fields, and has a recursion limit of 128 against deeply nested JSON) and checks every
//! index, offset, length and count itself with checked `u64` arithmetic.
//!
//! **Hostile input.** Nothing here panics or indexes unchecked. Node traversal uses an explicit
//! stack (no recursion) with a depth limit ([`MAX_NODE_DEPTH`]), detects cycles, and visits every
//! node at most once (a node with two parents is an error, as the specification says), so the work
//! is linear in the file. Every accessor's byte range is checked against its buffer view and buffer
//! before it is read, and the triangle and vertex totals over all node instances are checked against
//! [`TRIANGLE_CAP`] and [`VERTEX_CAP`] *before* anything is allocated for them, so no count in the
//! file can ask for more memory than the caps allow.
//!
//! Length: one reader of one format, about 1 200 lines of code and its tests after them; the
//! glTF structures, accessors, transforms and limits are read and checked in one pass, together.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::collections::btree_map::Entry;

use base64::Engine as _;
use nalgebra::{Matrix4, Quaternion, UnitQuaternion, Vector4};
use serde::Deserialize;

use crate::geometry::{Point3, Real};
use crate::model::mesh::{Mesh, MeshError, TRIANGLE_CAP};

/// The deepest node nesting accepted (a root node has depth 1). Default: 1024.
pub const MAX_NODE_DEPTH: usize = 1024;

/// The most vertices (summed over all node instances) a model may have. Default: 3 × [`TRIANGLE_CAP`].
pub const VERTEX_CAP: u64 = 3 * TRIANGLE_CAP as u64;

/// Required extensions that do not change positions or connectivity: accepted (with a note).
const GEOMETRY_NEUTRAL: &[&str] = &[
    "KHR_mesh_quantization", // read here: integer positions
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "KHR_lights_punctual",
    "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "KHR_materials_emissive_strength",
    "KHR_materials_variants",
    "KHR_animation_pointer",
    "KHR_xmp_json_ld",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "MSFT_texture_dds",
];

/// Required extensions that change geometry and that this loader cannot decode: refused.
const GEOMETRY_CHANGING: &[&str] = &[
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "EXT_mesh_gpu_instancing",
];

/// What is wrong with a glTF file. Each message is a sentence naming the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GltfError {
    /// No bytes at all (an empty file, or a download that never arrived).
    #[error("the model file is empty (0 bytes)")]
    Empty,
    /// Neither the binary container nor JSON.
    #[error(
        "the file is not glTF: it is neither a binary glTF (.glb, starting with \"glTF\") nor glTF JSON (.gltf, starting with '{{')"
    )]
    NotGltf,
    /// A glTF version other than 2.
    #[error("the file is glTF version {0}, but only glTF 2.0 is supported")]
    UnsupportedVersion(String),
    /// The .glb is shorter than its header says (or shorter than a header).
    #[error("the .glb file is truncated: it should be {expected} bytes long but has only {actual}")]
    Truncated {
        /// Bytes the header declares (or the 12 of a header).
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// A .glb chunk is malformed.
    #[error("the .glb file is malformed: {0}")]
    BadChunk(String),
    /// The JSON could not be parsed into glTF.
    #[error("the glTF JSON is invalid: {0}")]
    Json(String),
    /// A required extension changes geometry and is not supported.
    #[error(
        "the model requires the extension {0}, which changes its geometry and is not supported: export it without compression or instancing"
    )]
    UnsupportedExtension(String),
    /// An index into one of the top-level arrays is out of range.
    #[error(
        "{from} refers to {kind} {index}, which does not exist (the file has {count}, numbered from 0)"
    )]
    MissingReference {
        /// Who refers (e.g. "node 3").
        from: String,
        /// What kind of object ("mesh", "accessor", ...).
        kind: &'static str,
        /// The bad index.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// An accessor reads past the end of its buffer view.
    #[error(
        "accessor {accessor} needs {needed} bytes of its buffer view, which has only {available}"
    )]
    AccessorOutOfRange {
        /// The accessor.
        accessor: usize,
        /// Bytes it needs from the start of the view.
        needed: u64,
        /// Bytes in the view.
        available: u64,
    },
    /// A buffer view reads past the end of its buffer.
    #[error("buffer view {view} ends at byte {needed}, but its buffer has only {available} bytes")]
    BufferViewOutOfRange {
        /// The buffer view.
        view: usize,
        /// Its end in the buffer.
        needed: u64,
        /// Bytes in the buffer.
        available: u64,
    },
    /// An accessor has a type, component type or stride this use does not allow.
    #[error("accessor {accessor} cannot be used here: {reason}")]
    BadAccessor {
        /// The accessor.
        accessor: usize,
        /// Why.
        reason: String,
    },
    /// A primitive's index refers to a vertex that does not exist.
    #[error(
        "mesh {mesh} primitive {primitive} uses vertex {index}, but it has only {vertices} vertices"
    )]
    IndexOutOfRange {
        /// The mesh.
        mesh: usize,
        /// The primitive within it.
        primitive: usize,
        /// The bad index.
        index: u32,
        /// Vertices of the primitive.
        vertices: u64,
    },
    /// Nothing to draw.
    #[error("the model has no triangles{0}")]
    NoTriangles(String),
    /// More triangles than [`TRIANGLE_CAP`] (counted before reading them).
    #[error("the model has {count} triangles, more than the limit of {cap}")]
    TooManyTriangles {
        /// Triangles over all node instances.
        count: u64,
        /// The limit.
        cap: u64,
    },
    /// More vertices than [`VERTEX_CAP`] (counted before reading them).
    #[error("the model has {count} vertices, more than the limit of {cap}")]
    TooManyVertices {
        /// Vertices over all node instances.
        count: u64,
        /// The limit.
        cap: u64,
    },
    /// The node graph has a cycle.
    #[error("the node hierarchy has a cycle through node {0}")]
    Cycle(usize),
    /// A node is the child of two nodes (or listed twice).
    #[error("node {0} has more than one parent, which glTF does not allow")]
    MultipleParents(usize),
    /// The node hierarchy is deeper than [`MAX_NODE_DEPTH`].
    #[error("the node hierarchy is more than {0} levels deep")]
    TooDeep(usize),
    /// A node's transform holds NaN or infinity, or a zero rotation quaternion.
    #[error("node {0} has a transform with a NaN, an infinite number or a zero-length rotation")]
    BadTransform(usize),
    /// A `data:` URI is not valid base64.
    #[error("buffer {buffer} has a data: URI that is not valid base64: {reason}")]
    Base64 {
        /// The buffer.
        buffer: usize,
        /// The decoder's complaint.
        reason: String,
    },
    /// A buffer refers to an external file the resolver could not supply.
    #[error(
        "buffer {buffer} is in the external file \"{uri}\", which could not be loaded (external buffers are unsupported here, or the file is missing): use a .glb or a .gltf with embedded data: URIs"
    )]
    ExternalUnavailable {
        /// The buffer.
        buffer: usize,
        /// Its URI (percent-decoded).
        uri: String,
    },
    /// A buffer has fewer bytes than its `byteLength`.
    #[error("buffer {buffer} should hold {declared} bytes but has only {actual}")]
    BufferTooShort {
        /// The buffer.
        buffer: usize,
        /// Its `byteLength`.
        declared: u64,
        /// Bytes available.
        actual: u64,
    },
    /// The mesh built from the file failed validation (e.g. NaN or infinite positions).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// A loaded model: the mesh in the model frame, and notes for the user (skipped primitives, a
/// size sanity note from [`Mesh::size_note`], accepted or unknown extensions, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedModel {
    /// The validated mesh; one part per node that has triangles.
    pub mesh: Mesh,
    /// Sentences worth showing the user; empty when nothing is remarkable.
    pub notes: Vec<String>,
}

/// Loads a `.glb` or `.gltf` from its bytes.
///
/// `external(uri)` supplies the bytes of a buffer stored in a separate file (`uri` percent-decoded,
/// relative to the model); return `None` where there are no files (the page), which gives
/// [`GltfError::ExternalUnavailable`]. `data:` URIs and the .glb BIN chunk are read directly.
pub fn load_model(
    bytes: &[u8],
    external: &dyn Fn(&str) -> Option<Vec<u8>>,
) -> Result<LoadedModel, GltfError> {
    let (json, bin) = split_container(bytes)?;
    let root: Root = serde_json::from_slice(json).map_err(|e| GltfError::Json(e.to_string()))?;
    let mut notes = Vec::new();
    check_version(&root)?;
    check_extensions(&root, &mut notes)?;
    let loader = Loader {
        root: &root,
        bin,
        external,
        buffers: BTreeMap::new(),
    };
    loader.load(notes)
}

// ---------------------------------------------------------------------------------------------
// Container

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a .glb into its JSON and BIN chunks, or returns a .gltf's bytes as the JSON.
fn split_container(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), GltfError> {
    if bytes.is_empty() {
        return Err(GltfError::Empty);
    }
    if bytes.starts_with(GLB_MAGIC) {
        return split_glb(bytes);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Ok((text, None)),
        _ if bytes.len() < 4 && GLB_MAGIC.starts_with(bytes) && !bytes.is_empty() => {
            Err(GltfError::Truncated {
                expected: 12,
                actual: bytes.len() as u64,
            })
        }
        _ => Err(GltfError::NotGltf),
    }
}

fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), GltfError> {
    let actual = bytes.len() as u64;
    let (Some(version), Some(length)) = (le_u32(bytes, 4), le_u32(bytes, 8)) else {
        return Err(GltfError::Truncated {
            expected: 12,
            actual,
        });
    };
    if version != 2 {
        return Err(GltfError::UnsupportedVersion(version.to_string()));
    }
    if u64::from(length) > actual {
        return Err(GltfError::Truncated {
            expected: length.into(),
            actual,
        });
    }
    if length < 12 {
        return Err(GltfError::BadChunk(format!(
            "the header gives a total length of {length} bytes, less than the header itself"
        )));
    }
    let body = &bytes[..length as usize];
    let mut at = 12usize;
    let (mut json, mut bin) = (None, None);
    let mut index = 0usize;
    while at < body.len() {
        let (Some(len), Some(kind)) = (le_u32(body, at), le_u32(body, at + 4)) else {
            return Err(GltfError::BadChunk(format!(
                "chunk {index} starts at byte {at} but its 8-byte header does not fit in the file"
            )));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= body.len())
            .ok_or_else(|| {
                GltfError::BadChunk(format!(
                    "chunk {index} claims {len} bytes, but only {} remain in the file",
                    body.len() - start
                ))
            })?;
        let data = &body[start..end];
        match (index, kind) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, _) => {
                return Err(GltfError::BadChunk(
                    "the first chunk is not the JSON chunk".into(),
                ));
            }
            (1, CHUNK_BIN) => bin = Some(data),
            _ => {} // unknown chunks are ignored, as the specification says
        }
        // Chunks are 4-byte aligned; a writer that forgot the padding still ends at `end`.
        at = end;
        index += 1;
    }
    let json = json.ok_or_else(|| GltfError::BadChunk("the file has no JSON chunk".into()))?;
    Ok((json, bin))
}

// ---------------------------------------------------------------------------------------------
// JSON (only the fields the loader reads)

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Root {
    asset: Option<Asset>,
    #[serde(default)]
    extensions_required: Vec<String>,
    #[serde(default)]
    extensions_used: Vec<String>,
    #[serde(default)]
    buffers: Vec<Buffer>,
    #[serde(default)]
    buffer_views: Vec<BufferView>,
    #[serde(default)]
    accessors: Vec<Accessor>,
    #[serde(default)]
    meshes: Vec<MeshDef>,
    #[serde(default)]
    nodes: Vec<Node>,
    #[serde(default)]
    scenes: Vec<Scene>,
    scene: Option<usize>,
}

#[derive(Deserialize)]
struct Asset {
    version: Option<String>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Buffer {
    uri: Option<String>,
    byte_length: u64,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct BufferView {
    buffer: usize,
    #[serde(default)]
    byte_offset: u64,
    byte_length: u64,
    byte_stride: Option<u64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Accessor {
    buffer_view: Option<usize>,
    #[serde(default)]
    byte_offset: u64,
    component_type: u32,
    #[serde(default)]
    normalized: bool,
    count: u64,
    #[serde(rename = "type")]
    kind: String,
    sparse: Option<Sparse>,
}

#[derive(Deserialize)]
struct Sparse {
    count: u64,
    indices: SparseIndices,
    values: SparseValues,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct SparseIndices {
    buffer_view: usize,
    #[serde(default)]
    byte_offset: u64,
    component_type: u32,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct SparseValues {
    buffer_view: usize,
    #[serde(default)]
    byte_offset: u64,
}

#[derive(Deserialize)]
struct MeshDef {
    #[serde(default)]
    primitives: Vec<Primitive>,
}

#[derive(Deserialize)]
struct Primitive {
    #[serde(default)]
    attributes: BTreeMap<String, usize>,
    indices: Option<usize>,
    mode: Option<u32>,
}

#[derive(Deserialize)]
struct Node {
    name: Option<String>,
    #[serde(default)]
    children: Vec<usize>,
    mesh: Option<usize>,
    matrix: Option<[f64; 16]>,
    translation: Option<[f64; 3]>,
    rotation: Option<[f64; 4]>,
    scale: Option<[f64; 3]>,
}

#[derive(Deserialize)]
struct Scene {
    #[serde(default)]
    nodes: Vec<usize>,
}

fn check_version(root: &Root) -> Result<(), GltfError> {
    match root.asset.as_ref().and_then(|a| a.version.as_deref()) {
        Some(v) if v.split('.').next() != Some("2") => {
            Err(GltfError::UnsupportedVersion(v.chars().take(20).collect()))
        }
        _ => Ok(()),
    }
}

fn check_extensions(root: &Root, notes: &mut Vec<String>) -> Result<(), GltfError> {
    if let Some(bad) = root
        .extensions_required
        .iter()
        .find(|e| GEOMETRY_CHANGING.contains(&e.as_str()))
    {
        return Err(GltfError::UnsupportedExtension(bad.clone()));
    }
    for e in &root.extensions_required {
        if GEOMETRY_NEUTRAL.contains(&e.as_str()) {
            notes.push(format!(
                "required extension {e} accepted (it does not change the geometry)"
            ));
        } else {
            notes.push(format!("required extension {e} is unknown to this loader and was ignored: the geometry may be incomplete"));
        }
    }
    for e in &root.extensions_used {
        if GEOMETRY_CHANGING.contains(&e.as_str()) && !root.extensions_required.contains(e) {
            notes.push(format!(
                "the file uses {e} but also carries uncompressed data, which was read instead"
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Loading

fn reference<'r, T>(
    items: &'r [T],
    index: usize,
    kind: &'static str,
    from: impl FnOnce() -> String,
) -> Result<&'r T, GltfError> {
    items.get(index).ok_or_else(|| GltfError::MissingReference {
        from: from(),
        kind,
        index,
        count: items.len(),
    })
}

struct Loader<'a> {
    root: &'a Root,
    bin: Option<&'a [u8]>,
    external: &'a dyn Fn(&str) -> Option<Vec<u8>>,
    buffers: BTreeMap<usize, Cow<'a, [u8]>>,
}

/// One node that draws a mesh, with its world matrix.
struct Instance {
    node: usize,
    mesh: usize,
    world: Matrix4<Real>,
}

/// A primitive to read, after counting.
struct Plan {
    mesh: usize,
    primitive: usize,
    mode: u32,
    position: usize,
    indices: Option<usize>,
}

/// A primitive's local positions and its triangles (indices into them).
type ReadPrimitive = (Vec<[f64; 3]>, Vec<[u32; 3]>);

const MODE_TRIANGLES: u32 = 4;
const MODE_STRIP: u32 = 5;
const MODE_FAN: u32 = 6;

fn mode_name(mode: u32) -> &'static str {
    match mode {
        0 => "POINTS",
        1 => "LINES",
        2 => "LINE_LOOP",
        3 => "LINE_STRIP",
        4 => "TRIANGLES",
        5 => "TRIANGLE_STRIP",
        6 => "TRIANGLE_FAN",
        _ => "unknown",
    }
}

/// Triangles a primitive of `mode` with `n` vertices (or indices) yields.
fn triangle_count(mode: u32, n: u64) -> u64 {
    match mode {
        MODE_TRIANGLES => n / 3,
        _ => n.saturating_sub(2),
    }
}

impl<'a> Loader<'a> {
    fn load(mut self, mut notes: Vec<String>) -> Result<LoadedModel, GltfError> {
        let root = self.root;
        let instances = self.instances(&mut notes)?;

        // Plan every primitive and count triangles and vertices before reading anything.
        let mut plans: BTreeMap<usize, Vec<Plan>> = BTreeMap::new();
        let (mut triangles, mut vertices) = (0u64, 0u64);
        let mut skipped = 0usize;
        for inst in &instances {
            if let Entry::Vacant(slot) = plans.entry(inst.mesh) {
                let mesh = reference(&root.meshes, inst.mesh, "mesh", || {
                    format!("node {}", inst.node)
                })?;
                let mut list = Vec::new();
                for (p, prim) in mesh.primitives.iter().enumerate() {
                    let mode = prim.mode.unwrap_or(MODE_TRIANGLES);
                    if !matches!(mode, MODE_TRIANGLES | MODE_STRIP | MODE_FAN) {
                        notes.push(format!(
                            "mesh {} primitive {p} skipped: mode {} ({mode}) has no triangles",
                            inst.mesh,
                            mode_name(mode)
                        ));
                        skipped += 1;
                        continue;
                    }
                    let Some(&position) = prim.attributes.get("POSITION") else {
                        notes.push(format!(
                            "mesh {} primitive {p} skipped: it has no POSITION attribute",
                            inst.mesh
                        ));
                        skipped += 1;
                        continue;
                    };
                    list.push(Plan {
                        mesh: inst.mesh,
                        primitive: p,
                        mode,
                        position,
                        indices: prim.indices,
                    });
                }
                slot.insert(list);
            }
            for plan in plans.get(&inst.mesh).into_iter().flatten() {
                let from = || format!("mesh {} primitive {}", plan.mesh, plan.primitive);
                let pos = reference(&root.accessors, plan.position, "accessor", from)?;
                let n = match plan.indices {
                    Some(i) => reference(&root.accessors, i, "accessor", from)?.count,
                    None => pos.count,
                };
                triangles = triangles.saturating_add(triangle_count(plan.mode, n));
                vertices = vertices.saturating_add(pos.count);
            }
        }
        if triangles > TRIANGLE_CAP as u64 {
            return Err(GltfError::TooManyTriangles {
                count: triangles,
                cap: TRIANGLE_CAP as u64,
            });
        }
        if vertices > VERTEX_CAP {
            return Err(GltfError::TooManyVertices {
                count: vertices,
                cap: VERTEX_CAP,
            });
        }
        if triangles == 0 {
            let why = if skipped > 0 {
                format!(" ({skipped} primitives of other kinds were skipped)")
            } else {
                String::new()
            };
            return Err(GltfError::NoTriangles(why));
        }

        // Read, primitive by primitive; the caps above bound every allocation.
        // No reservation from the counts: a file may claim counts its data does not hold, so the
        // vectors grow only with data already read and checked.
        let mut positions: Vec<Point3> = Vec::new();
        let mut tris: Vec<[u32; 3]> = Vec::new();
        let mut parts: Vec<u32> = Vec::new();
        let mut part_names: Vec<String> = Vec::new();
        let mut read_cache: BTreeMap<(usize, usize), ReadPrimitive> = BTreeMap::new();
        for inst in &instances {
            let part = part_names.len() as u32;
            let mut contributed = false;
            let flip = inst.world.fixed_view::<3, 3>(0, 0).determinant() < 0.0;
            for (k, plan) in plans.get(&inst.mesh).into_iter().flatten().enumerate() {
                let key = (inst.mesh, k); // read each primitive once, however many nodes draw it
                if let Entry::Vacant(slot) = read_cache.entry(key) {
                    let local = self.read_positions(plan.position)?;
                    let corners = self.read_triangles(plan, local.len() as u64)?;
                    slot.insert((local, corners));
                }
                let Some((local, corners)) = read_cache.get(&key) else {
                    continue;
                };
                let base = positions.len() as u32;
                positions.extend(local.iter().map(|&[x, y, z]| {
                    let p = inst.world * Vector4::new(x, y, z, 1.0);
                    Point3::new(p.x, p.y, p.z)
                }));
                for &[a, b, c] in corners {
                    tris.push(if flip {
                        [base + a, base + c, base + b]
                    } else {
                        [base + a, base + b, base + c]
                    });
                    parts.push(part);
                }
                contributed |= !corners.is_empty();
            }
            if contributed {
                let name = root
                    .nodes
                    .get(inst.node)
                    .and_then(|n| n.name.clone())
                    .filter(|n| !n.is_empty());
                part_names.push(name.unwrap_or_else(|| format!("node {}", inst.node)));
            }
        }
        let mesh = Mesh::new(positions, tris, parts, part_names)?;
        if let Some(note) = mesh.size_note() {
            notes.push(note);
        }
        Ok(LoadedModel { mesh, notes })
    }

    /// The nodes that draw meshes, in depth-first order, with world matrices.
    fn instances(&self, notes: &mut Vec<String>) -> Result<Vec<Instance>, GltfError> {
        let root = self.root;
        let n = root.nodes.len();
        let roots: Vec<usize> = if root.scenes.is_empty() {
            if n == 0 {
                // No nodes at all: draw every mesh once, untransformed.
                notes.push("the file has no nodes: every mesh was loaded untransformed".into());
                return Ok((0..root.meshes.len())
                    .map(|m| Instance {
                        node: m,
                        mesh: m,
                        world: Matrix4::identity(),
                    })
                    .collect());
            }
            let mut is_child = vec![false; n];
            for (i, node) in root.nodes.iter().enumerate() {
                for &c in &node.children {
                    *is_child.get_mut(c).ok_or(GltfError::MissingReference {
                        from: format!("node {i}"),
                        kind: "node",
                        index: c,
                        count: n,
                    })? = true;
                }
            }
            let roots: Vec<usize> = (0..n).filter(|&i| !is_child[i]).collect();
            if roots.is_empty() {
                // Every node has a parent: the graph must contain a cycle.
                return Err(GltfError::Cycle(0));
            }
            notes.push("the file has no scene: every root node was loaded".into());
            roots
        } else {
            let s = root.scene.unwrap_or(0);
            reference(&root.scenes, s, "scene", || "the default scene".into())?
                .nodes
                .clone()
        };

        // Iterative depth-first traversal. `state`: 0 unvisited, 1 on the current path, 2 done.
        let mut state = vec![0u8; n];
        let mut out = Vec::new();
        // Stack entries: (node, world matrix of its parent, depth, entering?)
        let mut stack: Vec<(usize, Matrix4<Real>, usize, bool)> = Vec::new();
        for &r in roots.iter().rev() {
            stack.push((r, Matrix4::identity(), 1, true));
        }
        while let Some((i, parent, depth, entering)) = stack.pop() {
            let node = reference(&root.nodes, i, "node", || "the scene".into())?;
            if !entering {
                state[i] = 2;
                continue;
            }
            match state[i] {
                1 => return Err(GltfError::Cycle(i)),
                2 => return Err(GltfError::MultipleParents(i)),
                _ => {}
            }
            if depth > MAX_NODE_DEPTH {
                return Err(GltfError::TooDeep(MAX_NODE_DEPTH));
            }
            state[i] = 1;
            let world = parent * local_matrix(node).ok_or(GltfError::BadTransform(i))?;
            if let Some(m) = node.mesh {
                out.push(Instance {
                    node: i,
                    mesh: m,
                    world,
                });
            }
            stack.push((i, parent, depth, false));
            for &c in node.children.iter().rev() {
                if c >= n {
                    return Err(GltfError::MissingReference {
                        from: format!("node {i}"),
                        kind: "node",
                        index: c,
                        count: n,
                    });
                }
                if state[c] == 1 {
                    return Err(GltfError::Cycle(c));
                }
                stack.push((c, world, depth + 1, true));
            }
        }
        Ok(out)
    }

    /// The bytes of buffer `b` (BIN chunk, data: URI or external file), at least `byteLength` long.
    fn buffer(&mut self, b: usize) -> Result<&[u8], GltfError> {
        if !self.buffers.contains_key(&b) {
            let def = reference(&self.root.buffers, b, "buffer", || "a buffer view".into())?;
            let data: Cow<'a, [u8]> = match def.uri.as_deref() {
                None => match self.bin {
                    Some(bin) if b == 0 => Cow::Borrowed(bin),
                    _ => {
                        return Err(GltfError::BufferTooShort {
                            buffer: b,
                            declared: def.byte_length,
                            actual: 0,
                        });
                    }
                },
                Some(uri) if uri.starts_with("data:") => Cow::Owned(decode_data_uri(b, uri)?),
                Some(uri) => {
                    let uri = percent_decode(uri);
                    Cow::Owned(
                        (self.external)(&uri)
                            .ok_or(GltfError::ExternalUnavailable { buffer: b, uri })?,
                    )
                }
            };
            if (data.len() as u64) < def.byte_length {
                return Err(GltfError::BufferTooShort {
                    buffer: b,
                    declared: def.byte_length,
                    actual: data.len() as u64,
                });
            }
            self.buffers.insert(b, data);
        }
        Ok(self.buffers.get(&b).map(|c| c.as_ref()).unwrap_or(&[]))
    }

    /// The bytes of buffer view `v` and its stride (if given).
    fn view(
        &mut self,
        v: usize,
        from: impl FnOnce() -> String,
    ) -> Result<(&[u8], Option<u64>), GltfError> {
        let root = self.root;
        let def = reference(&root.buffer_views, v, "buffer view", from)?;
        let buffer = self.buffer(def.buffer)?;
        let end = def.byte_offset.saturating_add(def.byte_length);
        let available = buffer.len() as u64;
        if end > available {
            return Err(GltfError::BufferViewOutOfRange {
                view: v,
                needed: end,
                available,
            });
        }
        Ok((
            &buffer[def.byte_offset as usize..end as usize],
            def.byte_stride,
        ))
    }

    /// `count` elements of `elem` bytes at `offset` in view `v` (stride from the view), checked.
    fn elements(
        &mut self,
        accessor: usize,
        v: usize,
        offset: u64,
        count: u64,
        elem: u64,
    ) -> Result<Vec<&[u8]>, GltfError> {
        let (data, stride) = self.view(v, || format!("accessor {accessor}"))?;
        let stride = stride.unwrap_or(elem);
        if stride < elem {
            return Err(GltfError::BadAccessor {
                accessor,
                reason: format!(
                    "its buffer view's stride of {stride} bytes is shorter than an element ({elem} bytes)"
                ),
            });
        }
        if count == 0 {
            return Ok(Vec::new());
        }
        let needed = stride
            .checked_mul(count - 1)
            .and_then(|x| x.checked_add(elem))
            .and_then(|x| x.checked_add(offset))
            .unwrap_or(u64::MAX);
        let available = data.len() as u64;
        if needed > available {
            return Err(GltfError::AccessorOutOfRange {
                accessor,
                needed,
                available,
            });
        }
        // In range: count ≤ available / stride, so this allocation is bounded by the file size.
        Ok((0..count)
            .map(|i| {
                let at = (offset + i * stride) as usize;
                &data[at..at + elem as usize]
            })
            .collect())
    }

    /// The positions of accessor `a` (VEC3 of float or KHR_mesh_quantization integers), as f64.
    fn read_positions(&mut self, a: usize) -> Result<Vec<[f64; 3]>, GltfError> {
        let root = self.root;
        let acc = reference(&root.accessors, a, "accessor", || "a primitive".into())?;
        if acc.kind != "VEC3" {
            return Err(GltfError::BadAccessor {
                accessor: a,
                reason: format!(
                    "POSITION must be VEC3, not {}",
                    acc.kind.chars().take(16).collect::<String>()
                ),
            });
        }
        let ct = acc.component_type;
        let size = match ct {
            5126 => 4,
            5120 | 5121 => 1,
            5122 | 5123 => 2,
            _ => {
                return Err(GltfError::BadAccessor {
                    accessor: a,
                    reason: format!("POSITION cannot have component type {ct}"),
                });
            }
        };
        let norm = acc.normalized;
        let decode = move |b: &[u8]| -> [f64; 3] {
            std::array::from_fn(|k| {
                component(ct, norm, b.get(k * size..(k + 1) * size).unwrap_or(&[]))
            })
        };
        let mut out = match acc.buffer_view {
            Some(v) => self
                .elements(a, v, acc.byte_offset, acc.count, 3 * size as u64)?
                .into_iter()
                .map(decode)
                .collect(),
            // No view: zeros (bounded by VERTEX_CAP, checked by the caller).
            None => vec![[0.0; 3]; acc.count as usize],
        };
        if let Some(sp) = &acc.sparse {
            let (idx, vals) = self.sparse(a, sp, acc.count, 3 * size as u64)?;
            for (i, b) in idx.into_iter().zip(vals) {
                if let Some(p) = out.get_mut(i as usize) {
                    *p = decode(b);
                }
            }
        }
        Ok(out)
    }

    /// A sparse accessor's (index, value bytes) pairs, checked.
    fn sparse(
        &mut self,
        a: usize,
        sp: &Sparse,
        count: u64,
        elem: u64,
    ) -> Result<(Vec<u32>, Vec<&[u8]>), GltfError> {
        if sp.count > count {
            return Err(GltfError::BadAccessor {
                accessor: a,
                reason: format!("its sparse count {} exceeds its count {count}", sp.count),
            });
        }
        let isize_ =
            index_size(sp.indices.component_type).ok_or_else(|| GltfError::BadAccessor {
                accessor: a,
                reason: format!(
                    "sparse indices cannot have component type {}",
                    sp.indices.component_type
                ),
            })?;
        let idx: Vec<u32> = self
            .elements(
                a,
                sp.indices.buffer_view,
                sp.indices.byte_offset,
                sp.count,
                isize_,
            )?
            .into_iter()
            .map(read_index)
            .collect();
        if let Some(&bad) = idx.iter().find(|&&i| u64::from(i) >= count) {
            return Err(GltfError::BadAccessor {
                accessor: a,
                reason: format!("a sparse index {bad} is past its count {count}"),
            });
        }
        // The views of sparse data are tightly packed (no stride), per the specification; `elements`
        // uses the view's stride if a writer set one.
        let vals = self.elements(
            a,
            sp.values.buffer_view,
            sp.values.byte_offset,
            sp.count,
            elem,
        )?;
        Ok((idx, vals))
    }

    /// The triangles of a primitive, as indices into its own vertices (checked against `vertices`).
    fn read_triangles(&mut self, plan: &Plan, vertices: u64) -> Result<Vec<[u32; 3]>, GltfError> {
        let root = self.root;
        let indices: Vec<u32> = match plan.indices {
            None => (0..vertices.min(u64::from(u32::MAX)) as u32).collect(),
            Some(a) => {
                let acc = reference(&root.accessors, a, "accessor", || "a primitive".into())?;
                if acc.kind != "SCALAR" {
                    return Err(GltfError::BadAccessor {
                        accessor: a,
                        reason: "indices must be SCALAR".into(),
                    });
                }
                let size =
                    index_size(acc.component_type).ok_or_else(|| GltfError::BadAccessor {
                        accessor: a,
                        reason: format!(
                            "indices cannot have component type {}",
                            acc.component_type
                        ),
                    })?;
                let mut idx: Vec<u32> = match acc.buffer_view {
                    Some(v) => self
                        .elements(a, v, acc.byte_offset, acc.count, size)?
                        .into_iter()
                        .map(read_index)
                        .collect(),
                    None => vec![0; acc.count as usize], // bounded by TRIANGLE_CAP via the count check
                };
                if let Some(sp) = &acc.sparse {
                    let (si, sv) = self.sparse(a, sp, acc.count, size)?;
                    for (i, b) in si.into_iter().zip(sv) {
                        if let Some(x) = idx.get_mut(i as usize) {
                            *x = read_index(b);
                        }
                    }
                }
                if let Some(&index) = idx.iter().find(|&&i| u64::from(i) >= vertices) {
                    return Err(GltfError::IndexOutOfRange {
                        mesh: plan.mesh,
                        primitive: plan.primitive,
                        index,
                        vertices,
                    });
                }
                idx
            }
        };
        Ok(assemble(plan.mode, &indices))
    }
}

/// Triangles from an index list, per the specification's §3.7.2.1 (strip: `{v_i, v_{i+1+i%2},
/// v_{i+2-i%2}}`; fan: `{v_{i+1}, v_{i+2}, v_0}`). A trailing partial triangle is ignored.
fn assemble(mode: u32, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        MODE_TRIANGLES => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        MODE_STRIP => idx
            .windows(3)
            .enumerate()
            .map(|(i, w)| {
                if i % 2 == 0 {
                    [w[0], w[1], w[2]]
                } else {
                    [w[0], w[2], w[1]]
                }
            })
            .collect(),
        MODE_FAN => match idx.split_first() {
            Some((&first, rest)) => rest.windows(2).map(|w| [w[0], w[1], first]).collect(),
            None => Vec::new(),
        },
        _ => Vec::new(),
    }
}

fn index_size(component_type: u32) -> Option<u64> {
    match component_type {
        5121 => Some(1),
        5123 => Some(2),
        5125 => Some(4),
        _ => None,
    }
}

fn read_index(b: &[u8]) -> u32 {
    match *b {
        [x] => u32::from(x),
        [x, y] => u32::from(u16::from_le_bytes([x, y])),
        [x, y, z, w] => u32::from_le_bytes([x, y, z, w]),
        _ => u32::MAX,
    }
}

/// One component of `ct` (glTF component type) from little-endian bytes, with the specification's
/// normalisation (§3.11: `max(c / 127, −1)`, `c / 255`, `max(c / 32767, −1)`, `c / 65535`).
fn component(ct: u32, normalized: bool, b: &[u8]) -> f64 {
    match (ct, b) {
        (5126, &[x, y, z, w]) => f64::from(f32::from_le_bytes([x, y, z, w])),
        (5120, &[x]) => {
            let c = f64::from(x as i8);
            if normalized { (c / 127.0).max(-1.0) } else { c }
        }
        (5121, &[x]) => {
            let c = f64::from(x);
            if normalized { c / 255.0 } else { c }
        }
        (5122, &[x, y]) => {
            let c = f64::from(i16::from_le_bytes([x, y]));
            if normalized {
                (c / 32767.0).max(-1.0)
            } else {
                c
            }
        }
        (5123, &[x, y]) => {
            let c = f64::from(u16::from_le_bytes([x, y]));
            if normalized { c / 65535.0 } else { c }
        }
        _ => f64::NAN,
    }
}

/// A node's local matrix: `matrix` (column-major) if given, else T · R · S. `None` if not finite.
fn local_matrix(node: &Node) -> Option<Matrix4<Real>> {
    let m = if let Some(m) = node.matrix {
        Matrix4::from_column_slice(&m)
    } else {
        let t = node.translation.unwrap_or([0.0; 3]);
        let [x, y, z, w] = node.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
        let s = node.scale.unwrap_or([1.0; 3]);
        let q = Quaternion::new(w, x, y, z);
        let norm = q.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let r = UnitQuaternion::new_unchecked(q / norm).to_rotation_matrix();
        let mut m = Matrix4::identity();
        for c in 0..3 {
            for row in 0..3 {
                m[(row, c)] = r[(row, c)] * s[c];
            }
            m[(c, 3)] = t[c];
        }
        m
    };
    m.iter().all(|v| v.is_finite()).then_some(m)
}

/// The payload of a `data:[<type>][;base64],<data>` URI.
fn decode_data_uri(buffer: usize, uri: &str) -> Result<Vec<u8>, GltfError> {
    let Some((header, payload)) = uri.split_once(',') else {
        return Err(GltfError::Base64 {
            buffer,
            reason: "the URI has no ',' before its data".into(),
        });
    };
    if !header.ends_with(";base64") {
        return Err(GltfError::Base64 {
            buffer,
            reason: "only base64 data: URIs are supported".into(),
        });
    }
    // Some writers wrap lines or leave spaces; the standard engine is strict, so drop whitespace.
    let cleaned: Vec<u8> = payload
        .bytes()
        .filter(|b| !b.is_ascii_whitespace())
        .collect();
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    engine.decode(&cleaned).map_err(|e| GltfError::Base64 {
        buffer,
        reason: e.to_string(),
    })
}

/// `%XX` escapes decoded (invalid ones kept as written).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        match (
            b[i],
            b.get(i + 1).copied().and_then(hex),
            b.get(i + 2).copied().and_then(hex),
        ) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
pub(crate) mod fixture {
    //! Hand-built glTF files for tests: accessors over one binary buffer, written as .glb or as
    //! .gltf with a data: URI.
    use base64::Engine as _;
    use serde_json::{Value, json};

    #[derive(Default)]
    pub struct Fixture {
        pub bin: Vec<u8>,
        pub views: Vec<Value>,
        pub accessors: Vec<Value>,
    }

    impl Fixture {
        /// Adds `bytes` as a new buffer view and an accessor over it; returns the accessor index.
        pub fn accessor(
            &mut self,
            bytes: &[u8],
            component_type: u32,
            kind: &str,
            count: usize,
            extra: Value,
        ) -> usize {
            while self.bin.len() % 4 != 0 {
                self.bin.push(0);
            }
            let view =
                json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
            self.bin.extend_from_slice(bytes);
            self.views.push(view);
            let mut a = json!({"bufferView": self.views.len() - 1, "componentType": component_type, "type": kind, "count": count});
            if let (Some(a), Value::Object(e)) = (a.as_object_mut(), extra) {
                a.extend(e);
            }
            self.accessors.push(a);
            self.accessors.len() - 1
        }
        pub fn positions(&mut self, p: &[[f32; 3]]) -> usize {
            let bytes: Vec<u8> = p.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
            self.accessor(&bytes, 5126, "VEC3", p.len(), json!({}))
        }
        pub fn indices_u16(&mut self, i: &[u16]) -> usize {
            let bytes: Vec<u8> = i.iter().flat_map(|v| v.to_le_bytes()).collect();
            self.accessor(&bytes, 5123, "SCALAR", i.len(), json!({}))
        }
        /// The glTF JSON with `rest` (meshes, nodes, scenes, ...) merged in.
        pub fn json(&self, rest: Value) -> Value {
            let mut j = json!({
                "asset": {"version": "2.0"},
                "buffers": [{"byteLength": self.bin.len()}],
                "bufferViews": self.views,
                "accessors": self.accessors,
            });
            if let (Some(o), Value::Object(r)) = (j.as_object_mut(), rest) {
                o.extend(r);
            }
            j
        }
        pub fn glb(&self, rest: Value) -> Vec<u8> {
            glb(&self.json(rest), &self.bin)
        }
        pub fn gltf(&self, rest: Value) -> Vec<u8> {
            let mut j = self.json(rest);
            j["buffers"][0]["uri"] = Value::String(format!(
                "data:application/octet-stream;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(&self.bin)
            ));
            serde_json::to_vec(&j).unwrap()
        }
    }

    /// A .glb of `json` and `bin` (each chunk padded to 4 bytes).
    pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
        let mut j = serde_json::to_vec(json).unwrap();
        while j.len() % 4 != 0 {
            j.push(b' ');
        }
        let mut b = bin.to_vec();
        while b.len() % 4 != 0 {
            b.push(0);
        }
        let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(j.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
        out.extend_from_slice(&j);
        if !b.is_empty() {
            out.extend_from_slice(&(b.len() as u32).to_le_bytes());
            out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
            out.extend_from_slice(&b);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::fixture::*;
    use super::*;
    use serde_json::json;

    fn none(_: &str) -> Option<Vec<u8>> {
        None
    }
    fn load(bytes: &[u8]) -> Result<LoadedModel, GltfError> {
        load_model(bytes, &none)
    }
    const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    const QUAD: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];

    /// One triangle (mesh 0) drawn by a single node.
    fn one_triangle() -> Fixture {
        let mut f = Fixture::default();
        f.positions(&TRI);
        f
    }
    fn single(node: serde_json::Value) -> serde_json::Value {
        json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [node], "scenes": [{"nodes": [0]}], "scene": 0})
    }
    fn pts(m: &Mesh) -> Vec<[f64; 3]> {
        m.positions().iter().map(|p| [p.x, p.y, p.z]).collect()
    }

    #[test]
    fn node_hierarchy_with_trs_and_matrix_transforms_exactly() {
        let f = one_triangle();
        // Root: T(1,2,3) · R(180° about y) · S(2); child: matrix = T(0,0,5) · diag(3,1,1).
        let child = [
            3.0, 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 5., 1.,
        ];
        let rest = json!({
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": [
                {"name": "root", "mesh": 0, "translation": [1, 2, 3], "rotation": [0, 1, 0, 0], "scale": [2, 2, 2], "children": [1]},
                {"mesh": 0, "matrix": child}
            ],
            "scenes": [{"nodes": [0]}]
        });
        for bytes in [f.glb(rest.clone()), f.gltf(rest)] {
            let m = load(&bytes).unwrap().mesh;
            // Hand-computed: p ↦ (1 − 2x, 2 + 2y, 3 − 2z); child first maps p ↦ (3x, y, z + 5).
            assert_eq!(
                pts(&m),
                vec![
                    [1., 2., 3.],
                    [-1., 2., 3.],
                    [1., 4., 3.],
                    [1., 2., -7.],
                    [-5., 2., -7.],
                    [1., 4., -7.]
                ]
            );
            assert_eq!(m.triangles(), &[[0, 1, 2], [3, 4, 5]]);
            assert_eq!(m.part_names(), &["root".to_owned(), "node 1".to_owned()]);
            assert_eq!(m.triangle_parts(), &[0, 1]);
        }
    }

    #[test]
    fn a_mirroring_node_flips_the_winding() {
        let f = one_triangle();
        let m = load(&f.glb(single(json!({"mesh": 0, "scale": [-1, 1, 1]}))))
            .unwrap()
            .mesh;
        assert_eq!(pts(&m), vec![[0., 0., 0.], [-1., 0., 0.], [0., 1., 0.]]);
        // Mirrored, the face still points +z (towards where it pointed): winding was flipped.
        assert!(m.triangle_normal(0).z > 0.0);
    }

    #[test]
    fn strips_and_fans_follow_the_specification() {
        let mut f = Fixture::default();
        f.positions(&QUAD);
        let rest = json!({
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 5}, {"attributes": {"POSITION": 0}, "mode": 6}]}],
            "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]
        });
        let m = load(&f.glb(rest)).unwrap().mesh;
        // Strip: {0,1,2}, {1,3,2}; fan: {1,2,0}, {2,3,0} (offset by 4 for the second primitive).
        assert_eq!(m.triangles(), &[[0, 1, 2], [1, 3, 2], [5, 6, 4], [6, 7, 4]]);
        for t in 0..2 {
            assert!(
                m.triangle_normal(t).z > 0.0,
                "strip triangle {t} keeps the winding"
            );
        }
    }

    #[test]
    fn u8_u16_u32_indices_and_non_indexed_give_the_same_triangles() {
        let idx = [0u32, 1, 2, 2, 1, 3];
        for (ct, size) in [(5121u32, 1usize), (5123, 2), (5125, 4)] {
            let mut f = Fixture::default();
            f.positions(&QUAD);
            let bytes: Vec<u8> = idx
                .iter()
                .flat_map(|&i| i.to_le_bytes()[..size].to_vec())
                .collect();
            f.accessor(&bytes, ct, "SCALAR", 6, json!({}));
            let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}], "nodes": [{"mesh": 0}]});
            let model = load(&f.glb(rest)).unwrap();
            assert_eq!(
                model.mesh.triangles(),
                &[[0, 1, 2], [2, 1, 3]],
                "component type {ct}"
            );
            assert!(model.notes.iter().any(|n| n.contains("no scene")));
        }
        let mut f = Fixture::default();
        f.positions(&[TRI[0], TRI[1], TRI[2], TRI[2], TRI[1], QUAD[3]]);
        let m = load(&f.glb(single(json!({"mesh": 0})))).unwrap().mesh;
        assert_eq!(m.triangles(), &[[0, 1, 2], [3, 4, 5]]);
    }

    #[test]
    fn quantized_positions_are_decoded_per_khr_mesh_quantization() {
        // i16 normalized: 32767 → 1, −32768 → −1; u8 raw: 200 → 200; i8 normalized −128 → −1.
        let mut f = Fixture::default();
        let i16s: Vec<u8> = [0i16, 0, 0, 32767, 0, 0, 0, -32768, 0, 0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        // VEC3 of i16 is 6 bytes; elements of 2-byte components need a 4-byte-aligned stride: 8.
        let mut padded = Vec::new();
        for c in i16s[..18].chunks(6) {
            padded.extend_from_slice(c);
            padded.extend_from_slice(&[0, 0]);
        }
        f.accessor(&padded, 5122, "VEC3", 3, json!({"normalized": true}));
        f.views[0]["byteStride"] = json!(8);
        f.accessor(
            &[0, 0, 0, 0, 200, 0, 0, 0, 0, 200, 0, 0],
            5121,
            "VEC3",
            3,
            json!({}),
        );
        f.views[1]["byteStride"] = json!(4);
        f.accessor(
            &[0, 0, 0, 0, 0x80, 0, 0, 0, 0, 0x7F, 0, 0],
            5120,
            "VEC3",
            3,
            json!({"normalized": true}),
        );
        f.views[2]["byteStride"] = json!(4);
        let rest = json!({
            "extensionsRequired": ["KHR_mesh_quantization"], "extensionsUsed": ["KHR_mesh_quantization"],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}, {"attributes": {"POSITION": 1}}, {"attributes": {"POSITION": 2}}]}],
            "nodes": [{"mesh": 0}]
        });
        let model = load(&f.glb(rest)).unwrap();
        assert_eq!(
            pts(&model.mesh),
            vec![
                [0., 0., 0.],
                [1., 0., 0.],
                [0., -1., 0.],
                [0., 0., 0.],
                [200., 0., 0.],
                [0., 200., 0.],
                [0., 0., 0.],
                [-1., 0., 0.],
                [0., 1., 0.]
            ]
        );
        assert!(
            model
                .notes
                .iter()
                .any(|n| n.contains("KHR_mesh_quantization accepted"))
        );
        assert!(
            model.notes.iter().any(|n| n.contains("201.0 units across")),
            "size note: {:?}",
            model.notes
        );
    }

    #[test]
    fn external_buffers_go_through_the_resolver() {
        let f = one_triangle();
        let mut j = f.json(single(json!({"mesh": 0})));
        j["buffers"][0]["uri"] = json!("my%20data.bin");
        let bytes = serde_json::to_vec(&j).unwrap();
        let bin = f.bin.clone();
        let resolver = move |uri: &str| (uri == "my data.bin").then(|| bin.clone());
        assert_eq!(
            load_model(&bytes, &resolver)
                .unwrap()
                .mesh
                .triangles()
                .len(),
            1
        );
        let e = load(&bytes).unwrap_err();
        assert!(matches!(&e, GltfError::ExternalUnavailable { uri, .. } if uri == "my data.bin"));
        assert!(
            e.to_string()
                .contains("external buffers are unsupported here"),
            "{e}"
        );
    }

    #[test]
    fn other_modes_are_skipped_with_a_note_and_neutral_extensions_accepted() {
        let f = one_triangle();
        let rest = json!({
            "extensionsRequired": ["KHR_texture_transform", "KHR_materials_clearcoat"],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 1}, {"attributes": {"POSITION": 0}}]}],
            "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]
        });
        let model = load(&f.glb(rest)).unwrap();
        assert_eq!(model.mesh.triangles().len(), 1);
        assert!(
            model.notes.iter().any(|n| n.contains("mode LINES (1)")),
            "{:?}",
            model.notes
        );
        assert!(
            model
                .notes
                .iter()
                .any(|n| n.contains("KHR_materials_clearcoat accepted"))
        );
    }

    #[test]
    fn sparse_positions_replace_the_listed_vertices() {
        let mut f = Fixture::default();
        f.positions(&TRI);
        f.indices_u16(&[2]);
        let moved: Vec<u8> = [0f32, 5.0, 0.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        f.accessor(&moved, 5126, "VEC3", 1, json!({}));
        f.accessors[0]["sparse"] = json!({"count": 1, "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 2}});
        let m = load(&f.glb(single(json!({"mesh": 0})))).unwrap().mesh;
        assert_eq!(pts(&m)[2], [0.0, 5.0, 0.0]);
    }

    fn err(bytes: &[u8]) -> GltfError {
        load(bytes).expect_err("must fail")
    }

    #[test]
    fn each_problem_gets_its_own_error_naming_it() {
        let f = one_triangle();
        let good = f.glb(single(json!({"mesh": 0})));
        assert_eq!(err(b"hello"), GltfError::NotGltf);
        assert!(matches!(
            err(&good[..good.len() - 4]),
            GltfError::Truncated { .. }
        ));
        assert!(
            err(&good[..good.len() - 4])
                .to_string()
                .contains("truncated")
        );
        let mut v1 = good.clone();
        v1[4] = 1;
        assert_eq!(err(&v1), GltfError::UnsupportedVersion("1".into()));
        let mut chunk = good.clone();
        chunk[12..16].copy_from_slice(&100_000u32.to_le_bytes());
        let e = err(&chunk);
        assert!(
            matches!(e, GltfError::BadChunk(_))
                && e.to_string().contains("chunk 0 claims 100000 bytes"),
            "{e}"
        );

        // Accessor past its view; view past its buffer.
        let mut g = one_triangle();
        g.accessors[0]["count"] = json!(4);
        let e = err(&g.glb(single(json!({"mesh": 0}))));
        assert_eq!(
            e,
            GltfError::AccessorOutOfRange {
                accessor: 0,
                needed: 48,
                available: 36
            }
        );
        assert!(e.to_string().contains("accessor 0 needs 48 bytes"));
        let mut g = one_triangle();
        g.views[0]["byteLength"] = json!(400);
        assert!(matches!(
            err(&g.glb(single(json!({"mesh": 0})))),
            GltfError::BufferViewOutOfRange { view: 0, .. }
        ));

        // Index out of range.
        let mut g = one_triangle();
        g.indices_u16(&[0, 1, 3]);
        let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}], "nodes": [{"mesh": 0}]});
        let e = err(&g.glb(rest));
        assert_eq!(
            e,
            GltfError::IndexOutOfRange {
                mesh: 0,
                primitive: 0,
                index: 3,
                vertices: 3
            }
        );
        assert!(e.to_string().contains("uses vertex 3"));

        // NaN / infinite positions.
        let mut g = Fixture::default();
        g.positions(&[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        let e = err(&g.glb(single(json!({"mesh": 0}))));
        assert_eq!(e, GltfError::Mesh(MeshError::NotFinite(1)));
        assert!(e.to_string().contains("NaN or infinite"));
        let mut g = Fixture::default();
        g.positions(&[[0.0, 0.0, 0.0], [1.0, f32::INFINITY, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(
            err(&g.glb(single(json!({"mesh": 0})))),
            GltfError::Mesh(MeshError::NotFinite(1))
        );

        // No triangles (only points).
        let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 0}]}], "nodes": [{"mesh": 0}]});
        let e = err(&f.glb(rest));
        assert!(
            matches!(e, GltfError::NoTriangles(_))
                && e.to_string()
                    .contains("1 primitives of other kinds were skipped"),
            "{e}"
        );

        // Above the cap, from the count alone (no buffer that large exists).
        let mut g = one_triangle();
        g.accessors
            .push(json!({"componentType": 5125, "type": "SCALAR", "count": 3_000_000_000u64}));
        let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}], "nodes": [{"mesh": 0}]});
        let e = err(&g.glb(rest));
        assert_eq!(
            e,
            GltfError::TooManyTriangles {
                count: 1_000_000_000,
                cap: TRIANGLE_CAP as u64
            }
        );
        assert!(e.to_string().contains("more than the limit"));

        // Cycles, two parents, depth.
        let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}], "scenes": [{"nodes": [0]}]});
        let e = err(&f.glb(rest));
        assert_eq!(e, GltfError::Cycle(0));
        assert!(e.to_string().contains("cycle"));
        let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": [{"children": [2]}, {"children": [2]}, {"mesh": 0}], "scenes": [{"nodes": [0, 1]}]});
        assert_eq!(err(&f.glb(rest)), GltfError::MultipleParents(2));
        let nodes: Vec<_> = (0..1100)
            .map(|i| {
                if i < 1099 {
                    json!({"children": [i + 1]})
                } else {
                    json!({"mesh": 0})
                }
            })
            .collect();
        let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": nodes, "scenes": [{"nodes": [0]}]});
        let e = err(&f.glb(rest));
        assert_eq!(e, GltfError::TooDeep(MAX_NODE_DEPTH));
        assert!(e.to_string().contains("1024 levels deep"));

        // Broken base64.
        let mut j = f.json(single(json!({"mesh": 0})));
        j["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,AAAA*AAA");
        let e = err(&serde_json::to_vec(&j).unwrap());
        assert!(
            matches!(e, GltfError::Base64 { buffer: 0, .. })
                && e.to_string().contains("not valid base64"),
            "{e}"
        );

        // Compression required.
        for ext in ["KHR_draco_mesh_compression", "EXT_meshopt_compression"] {
            let mut rest = single(json!({"mesh": 0}));
            rest["extensionsRequired"] = json!([ext]);
            let e = err(&f.glb(rest));
            assert_eq!(e, GltfError::UnsupportedExtension(ext.into()));
            assert!(e.to_string().contains(ext));
        }

        // Dangling references and wrong JSON types.
        let e = err(&f.glb(single(json!({"mesh": 7}))));
        assert!(
            matches!(e, GltfError::MissingReference { index: 7, .. })
                && e.to_string()
                    .contains("node 0 refers to mesh 7, which does not exist"),
            "{e}"
        );
        let e = err(&f.glb(single(json!({"mesh": "zero"}))));
        assert!(
            matches!(e, GltfError::Json(_)) && e.to_string().contains("invalid"),
            "{e}"
        );
        let e = err(&f.glb(single(json!({"mesh": 0, "rotation": [0, 0, 0, 0]}))));
        assert_eq!(e, GltfError::BadTransform(0));
    }
}
