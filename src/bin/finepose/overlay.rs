//! `finepose overlay`: a pose's outline over its image (ground truth in green, detections in
//! magenta, the best one thickest) — the first thing a person looks at.

use finepose::eval::contract::{read_detections, read_ground_truth};
use finepose::model::edges::MeshEdges;
use finepose::render::draw_outline;
use finepose::{Camera, Intrinsics};
use std::path::PathBuf;

/// Ground-truth outline colour.
pub const GT_COLOUR: [u8; 3] = [40, 220, 60];
/// Detection outline colour.
pub const DET_COLOUR: [u8; 3] = [255, 40, 200];

/// Arguments of `finepose overlay`.
#[derive(clap::Args)]
pub struct OverlayArgs {
    /// The image.
    #[arg(long)]
    image: PathBuf,
    /// The model (.glb/.gltf).
    #[arg(long)]
    model: PathBuf,
    /// A ground-truth or detections JSON file (may repeat; the kind is read from the file).
    #[arg(long, required = true)]
    pose: Vec<PathBuf>,
    /// How many detections to draw from a detections file.
    #[arg(long, default_value_t = 1)]
    top: usize,
    /// The output PNG.
    #[arg(long)]
    out: PathBuf,
}

/// Draws the outlines and writes the PNG.
pub fn run(a: OverlayArgs) -> Result<(), String> {
    let mesh = crate::load_mesh(&a.model)?;
    let edges = MeshEdges::new(&mesh);
    // Upright and at full size: poses are stated in the upright original's pixels.
    let mut img = crate::read_photo(&a.image)?;
    let (w, h) = img.dimensions();
    let line = (w.max(h) as f64 / 320.0).max(1.5);
    let model_name = a
        .model
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for p in &a.pose {
        let bytes = std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        let name = p.display().to_string();
        let poses: Vec<(finepose::ModelToCamera, f64, [u8; 3], f64)> =
            match read_ground_truth(&bytes, &name) {
                Ok(gt) => gt
                    .objects
                    .iter()
                    .filter(|o| o.model == model_name)
                    .map(|o| (o.pose, o.focal_px, GT_COLOUR, line))
                    .collect(),
                Err(_) => read_detections(&bytes, &name)
                    .map_err(|e| {
                        format!(
                            "{} is neither ground truth nor detections: {e}",
                            p.display()
                        )
                    })?
                    .detections
                    .iter()
                    .filter(|d| d.model == model_name)
                    .take(a.top)
                    .enumerate()
                    .map(|(i, d)| {
                        (
                            d.pose,
                            d.focal_px,
                            DET_COLOUR,
                            if i == 0 { line * 1.3 } else { line * 0.7 },
                        )
                    })
                    .collect(),
            };
        if poses.is_empty() {
            eprintln!(
                "finepose: note: {} has no pose of {model_name}",
                p.display()
            );
        }
        for (pose, f, colour, width) in poses.into_iter().rev() {
            let intrinsics = Intrinsics::new(f, w, h).map_err(|e| e.to_string())?;
            draw_outline(
                &mut img,
                &mesh,
                &edges,
                &Camera { intrinsics, pose },
                colour,
                width,
            );
        }
    }
    img.save(&a.out)
        .map_err(|e| format!("cannot write {}: {e}", a.out.display()))
}
