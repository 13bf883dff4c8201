//! `finepose inspect --model M.glb`: load a glTF model and print what the loader made of it.

use std::path::Path;

use finepose::model::gltf::load_model;

/// Loads `model` (external buffers are read from files next to it) and prints triangle, vertex and
/// part counts, the bounds in metres and the loader's notes.
pub fn run(model: &Path) -> Result<(), String> {
    let bytes =
        std::fs::read(model).map_err(|e| format!("cannot read {}: {e}", model.display()))?;
    let dir = model.parent().map(Path::to_path_buf).unwrap_or_default();
    let external = move |uri: &str| -> Option<Vec<u8>> {
        // Only plain relative paths: no absolute paths, no "..", no URL schemes.
        let rel = Path::new(uri);
        let safe = !uri.contains(':')
            && rel
                .components()
                .all(|c| matches!(c, std::path::Component::Normal(_)));
        if safe {
            std::fs::read(dir.join(rel)).ok()
        } else {
            None
        }
    };
    let loaded = load_model(&bytes, &external)
        .map_err(|e| format!("cannot load {}: {e}", model.display()))?;
    let m = &loaded.mesh;
    let b = m.bounds();
    let s = b.size();
    println!("model:     {}", model.display());
    println!("triangles: {}", m.triangles().len());
    println!("vertices:  {}", m.positions().len());
    println!(
        "parts:     {} ({})",
        m.part_names().len(),
        m.part_names().join(", ")
    );
    println!(
        "bounds:    min ({:.4}, {:.4}, {:.4}) m, max ({:.4}, {:.4}, {:.4}) m",
        b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
    );
    println!("size:      {:.4} × {:.4} × {:.4} m", s.x, s.y, s.z);
    for n in &loaded.notes {
        println!("note:      {n}");
    }
    Ok(())
}
