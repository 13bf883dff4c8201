//! The page bundles the catalog as .glb files; they must be what `finepose models` writes today.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::model::catalog::catalog;
use finepose::model::gltf::write_glb;

#[test]
fn bundled_models_equal_the_catalog() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/www/assets/models");
    for m in catalog() {
        let path = format!("{dir}/{}.glb", m.name);
        let bundled = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert!(
            bundled == write_glb(&m.mesh, m.name),
            "{path} is stale: run `finepose models --out www/assets/models`"
        );
    }
}
