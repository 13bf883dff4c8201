//! Experiment data: the refined candidates of photos that do not contain the model (every one a
//! negative), as JSON lines in `collect_verify`'s format (`err` = 1e9), for learning a verification
//! score that also knows what clutter looks like.
//! `cargo run --release --example collect_empty -- PHOTOS_DIR MODELS_DIR [all]`
use finepose::image::decode::{DecodeLimits, decode_image};
use finepose::session::{Session, SessionOptions, Stage, Units};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let photos = std::path::Path::new(&args[1]);
    let models = std::path::Path::new(&args[2]);
    let mut photo_paths: Vec<_> = std::fs::read_dir(photos)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    photo_paths.sort();
    let mut model_paths: Vec<_> = std::fs::read_dir(models)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "glb"))
        .collect();
    model_paths.sort();
    for (k, p) in photo_paths.iter().enumerate() {
        let Ok(photo) = decode_image(&std::fs::read(p).unwrap(), &DecodeLimits::default()) else {
            continue;
        };
        // Two models per photo, in turn over the catalog (every model with a third argument `all`);
        // a typical focal length (1.2 × the long side).
        let chosen: Vec<&std::path::PathBuf> = if args.get(3).is_some_and(|a| a == "all") {
            model_paths.iter().collect()
        } else {
            vec![
                &model_paths[(2 * k) % model_paths.len()],
                &model_paths[(2 * k + 1) % model_paths.len()],
            ]
        };
        for m in chosen {
            let mesh = finepose::model::gltf::load_model(&std::fs::read(m).unwrap(), &|_| None)
                .unwrap()
                .mesh;
            let f = 1.2 * photo.original_width.max(photo.original_height) as f64;
            let mut s = Session::new(
                mesh,
                photo.clone(),
                SessionOptions {
                    focal_px: Some(f),
                    ..SessionOptions::default()
                },
            )
            .unwrap();
            while s.stage() != Stage::Done {
                s.step(&mut Units(64)).unwrap();
            }
            let scene = format!("{}#{}", p.display(), m.display());
            for c in s.scored().iter().filter(|c| c.coverage.is_some()) {
                let Some(x) = s.verification_features(c) else {
                    continue;
                };
                println!(
                    "{}",
                    serde_json::json!({"scene": scene, "model": m.file_name().unwrap().to_string_lossy(), "kind": "refined", "err": 1e9, "x": x})
                );
            }
        }
    }
}
