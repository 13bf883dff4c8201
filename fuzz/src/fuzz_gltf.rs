//! Fuzzes the glTF loader (`finepose::model::gltf::load_model`) and what the wasm facade does right
//! after a successful load (`MeshEdges::new`, the outline at a framed preview camera).
//!
//! The input is used three ways:
//! 1. as the file's bytes (a .glb or a .gltf, as the user dropped it);
//! 2. when it contains the separator `\0BIN\0`: the part before it as the JSON chunk and the part
//!    after it as the BIN chunk of a .glb built here, so that mutations of the JSON keep a valid
//!    container (libFuzzer's insertions would otherwise break the chunk lengths at once);
//! 3. in both, external buffers (`uri` not `data:`) resolve to the BIN part, except "missing.bin".
//!
//! Invariants checked on success: at most `TRIANGLE_CAP` triangles, finite positions, indices in
//! range, a finite outline.

use finepose::model::edges::MeshEdges;
use finepose::model::gltf::load_model;
use finepose::model::mesh::TRIANGLE_CAP;
use finepose::preview::{PreviewView, outline_flat, preview_camera};
use finepose::render::Renderer;

const SEP: &[u8] = b"\0BIN\0";

fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |v: &[u8], fill: u8| {
        let mut v = v.to_vec();
        while !v.len().is_multiple_of(4) {
            v.push(fill);
        }
        v
    };
    let (j, b) = (pad(json, b' '), pad(bin, 0));
    let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
    let mut out = b"glTF".to_vec();
    for v in [2u32, total as u32, j.len() as u32, 0x4E4F_534A] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&j);
    if !b.is_empty() {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&b);
    }
    out
}

fn check(bytes: &[u8], bin: &[u8]) {
    let resolver = |uri: &str| (uri != "missing.bin").then(|| bin.to_vec());
    let Ok(model) = load_model(bytes, &resolver) else {
        return;
    };
    let mesh = &model.mesh;
    assert!(!mesh.triangles().is_empty() && mesh.triangles().len() <= TRIANGLE_CAP);
    assert!(
        mesh.positions()
            .iter()
            .all(|p| p.iter().all(|c| c.is_finite()))
    );
    let n = mesh.positions().len();
    assert!(mesh.triangles().iter().flatten().all(|&i| (i as usize) < n));
    if mesh.triangles().len() > 20_000 {
        return; // keep executions fast; the loader itself was exercised
    }
    // What Model::fromBytes and the page's first preview do with it.
    let edges = MeshEdges::new(mesh);
    let b = mesh.bounds();
    let s = b.size();
    let longest = s.x.max(s.y).max(s.z);
    let view = PreviewView {
        azimuth: 30.0,
        elevation: 20.0,
        roll: 0.0,
        distance: 3.0 * longest.max(1e-6),
        focal: 100.0,
        width: 64,
        height: 48,
        x: 32.0,
        y: 24.0,
    };
    if let Ok(cam) = preview_camera(mesh, &view) {
        let mut r = Renderer::new();
        let segs = outline_flat(mesh, &edges, &mut r, &cam);
        assert!(segs.iter().all(|v| !v.is_nan()), "NaN in an outline");
    }
}

/// The body of `fuzz_gltf`.
pub fn fuzz_gltf(data: &[u8]) {
    check(data, &[]);
    if let Some(at) = data.windows(SEP.len()).position(|w| w == SEP) {
        let (json, bin) = (&data[..at], &data[at + SEP.len()..]);
        check(&glb(json, bin), bin);
        check(json, bin);
    }
}
