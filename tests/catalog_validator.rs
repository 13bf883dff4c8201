//! Writes the catalog as .glb files into a temporary directory and runs the Khronos
//! glTF-Validator over them (tests/validate_models.mjs, npm `gltf-validator`): no errors allowed.
//! Needs `node` on PATH and `npm install` run at the repository root; fails (not skips) otherwise.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::model::catalog::catalog;
use finepose::model::gltf::write_glb;
use std::process::Command;

#[test]
#[ignore = "needs Node and npm install (the glTF validator); scripts/test.sh runs it"]
fn every_catalog_model_passes_the_khronos_validator() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("finepose-catalog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let models = catalog();
    for m in &models {
        std::fs::write(
            dir.join(format!("{}.glb", m.name)),
            write_glb(&m.mesh, m.name),
        )
        .unwrap();
    }
    let out = Command::new("node")
        .arg(format!("{root}/tests/validate_models.mjs"))
        .arg(&dir)
        .current_dir(root)
        .output()
        .expect("node is needed for the glTF-Validator test: install Node.js");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "the glTF-Validator found errors (or is missing: run npm install):\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains(&format!("{} files: 0 errors", models.len())),
        "{stdout}"
    );
}
