//! `finepose models --out DIR`: writes every catalog model as `DIR/<name>.glb` and a
//! `DIR/catalog.json` listing them (name, title, file, size in metres, triangle and part counts).

use finepose::model::catalog::catalog;
use finepose::model::gltf::write_glb;
use serde_json::json;
use std::path::Path;

/// Writes the catalog into `out` (created if missing). Errors are sentences.
pub fn run(out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out)
        .map_err(|e| format!("cannot create the directory {}: {e}", out.display()))?;
    let mut entries = Vec::new();
    for m in catalog() {
        let file = format!("{}.glb", m.name);
        let path = out.join(&file);
        std::fs::write(&path, write_glb(&m.mesh, m.name))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let size = m.mesh.bounds().size();
        entries.push(json!({
            "name": m.name,
            "title": m.title,
            "file": file,
            "size_m": [size.x, size.y, size.z],
            "triangles": m.mesh.triangles().len(),
            "parts": m.mesh.part_names().len(),
        }));
        println!(
            "{:<14} {:<32} {:.3} x {:.3} x {:.3} m  {:>5} triangles",
            m.name,
            m.title,
            size.x,
            size.y,
            size.z,
            m.mesh.triangles().len()
        );
    }
    let index = out.join("catalog.json");
    let text = serde_json::to_string_pretty(&json!({ "models": entries }))
        .map_err(|e| format!("cannot encode the catalog index: {e}"))?;
    std::fs::write(&index, text + "\n")
        .map_err(|e| format!("cannot write {}: {e}", index.display()))?;
    Ok(())
}
