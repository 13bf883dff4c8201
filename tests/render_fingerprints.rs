//! Golden fingerprints of catalog renders: the native side of the native-vs-wasm identity check.
//! `tests/wasm.rs` computes the same fingerprints inside wasm (Node) and compares with the same file.
//! `REGENERATE=1 cargo test --test render_fingerprints` rewrites tests/data/truth/render_fingerprints.json.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::model::catalog::catalog;
use finepose::model::gltf::{load_model, write_glb};
use finepose::preview::{PreviewView, preview_camera};

/// The views every catalog model is rendered at (shared with tests/wasm.rs through the JSON file).
fn views() -> Vec<PreviewView> {
    [
        (30.0, 20.0, 0.0, 3.0, 700.0),
        (-120.0, 40.0, 3.0, 4.5, 1100.0),
        (75.0, 8.0, -2.0, 2.2, 520.0),
    ]
    .into_iter()
    .map(|(azimuth, elevation, roll, distance, focal)| PreviewView {
        azimuth,
        elevation,
        roll,
        distance,
        focal,
        width: 640,
        height: 480,
        x: 310.0,
        y: 250.0,
    })
    .collect()
}

#[test]
fn catalog_render_fingerprints_match_the_golden_file() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/truth/render_fingerprints.json"
    );
    let mut rows = Vec::new();
    for m in catalog() {
        let glb = write_glb(&m.mesh, m.name);
        let loaded = load_model(&glb, &|_| None).expect("catalog glb loads");
        for v in views() {
            let cam = preview_camera(&loaded.mesh, &v).expect("valid view");
            let r = finepose::render::render(&loaded.mesh, &cam);
            assert!(
                r.face.iter().any(|&f| f != u32::MAX),
                "{} is visible",
                m.name
            );
            rows.push(serde_json::json!({
                "model": m.name, "view": v, "pose": {"R": cam.pose.rows(), "t": cam.pose.t_array(), "f": cam.intrinsics.focal_px},
                "fingerprint": format!("{:016x}", finepose::render::fingerprint(&r)),
            }));
        }
    }
    let now = serde_json::to_string_pretty(&rows).expect("json");
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::write(path, &now).expect("write golden file");
    }
    let golden =
        std::fs::read_to_string(path).expect("golden file exists (REGENERATE=1 writes it)");
    let golden: serde_json::Value = serde_json::from_str(&golden).expect("golden json");
    let now: serde_json::Value = serde_json::from_str(&now).expect("json");
    assert_eq!(
        golden, now,
        "renders changed: if on purpose, REGENERATE=1 cargo test --test render_fingerprints"
    );
}
