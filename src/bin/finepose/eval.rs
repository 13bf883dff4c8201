//! `finepose eval --gt DIR --det DIR [--models DIR] [--json OUT] [--symmetric]`: Eq. 9, pose AP,
//! box AP, median top-1 error per model (see `finepose::eval` for every definition).

use clap::Args;
use finepose::eval::{EvalOptions, dataset, evaluate, reliability};
use finepose::model::mesh::Mesh;
use std::path::{Path, PathBuf};

/// Arguments of `finepose eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// Ground truth: a folder holding gt/*.json (a `finepose scenes` output) or *.json directly.
    #[arg(long)]
    gt: PathBuf,
    /// Detections: a folder of <image stem>.json files; a missing file means no detections.
    #[arg(long)]
    det: PathBuf,
    /// The models' folder. Default: `models/` beside the ground-truth folder.
    #[arg(long)]
    models: Option<PathBuf>,
    /// Write the figures as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Also compute symmetry-aware figures (the error is the least over equivalent poses).
    #[arg(long)]
    symmetric: bool,
    /// Write one JSON line per detection (image, model, rank, score, best_other, confidence, error)
    /// to this file.
    #[arg(long)]
    rows: Option<PathBuf>,
}

/// The vertices of a model file, after node transforms.
///
/// The one place the evaluator touches model files: glTF loading lives in `finepose::model::gltf`
/// (another branch); the lead wires `load_model(bytes, external)` in here when it is merged.
fn load_model_vertices(path: &Path) -> Result<Mesh, String> {
    crate::load_mesh(path)
}

/// Runs the command; errors are sentences for stderr.
pub fn run(args: EvalArgs) -> Result<(), String> {
    let images = dataset::read_dataset(&args.gt, &args.det).map_err(|e| e.to_string())?;
    let models_dir = match args.models {
        Some(m) => m,
        None => {
            let base = if args.gt.join("gt").is_dir() {
                args.gt.clone()
            } else {
                args.gt.parent().map(Path::to_path_buf).unwrap_or_default()
            };
            base.join("models")
        }
    };
    let models = dataset::read_models(&images, &models_dir, &load_model_vertices)
        .map_err(|e| e.to_string())?;
    let report = evaluate(
        &images,
        &models,
        EvalOptions {
            symmetric: args.symmetric,
        },
    )
    .map_err(|e| e.to_string())?;
    print!("{}", report.table());
    println!("{} images", images.len());
    let rows = reliability::detection_rows(&images, &models, args.symmetric);
    let calibration = reliability::reliability(&rows);
    if let Some(r) = &calibration {
        print!("{}", r.table());
    }
    if let Some(out) = args.rows {
        let mut text = String::new();
        for r in &rows {
            text +=
                &serde_json::to_string(r).map_err(|e| format!("could not format a row: {e}"))?;
            text.push('\n');
        }
        std::fs::write(&out, text)
            .map_err(|e| format!("could not write {}: {e}", out.display()))?;
    }
    if let Some(out) = args.json {
        let mut json = report.to_json();
        if let (Some(r), Some(obj)) = (&calibration, json.as_object_mut()) {
            obj.insert(
                "confidence".into(),
                serde_json::json!({
                    "tops": r.tops, "tops_correct": r.tops_correct, "tops_found": r.tops_found,
                    "tops_found_correct": r.tops_found_correct, "precision": r.precision(),
                    "recall": r.recall(), "brier": r.brier, "bins": r.bins,
                }),
            );
        }
        let text = serde_json::to_string_pretty(&json)
            .map_err(|e| format!("could not format the figures: {e}"))?;
        std::fs::write(&out, text + "\n")
            .map_err(|e| format!("could not write {}: {e}", out.display()))?;
    }
    Ok(())
}
