//! `finepose outline`: the outline of a model at a slider pose, as JSON (what the page draws).

use finepose::model::edges::MeshEdges;
use finepose::preview::{PreviewView, outline_flat, preview_camera};
use finepose::render::Renderer;
use std::path::PathBuf;

/// Arguments of `finepose outline`.
#[derive(clap::Args)]
pub struct OutlineArgs {
    /// The model (.glb or .gltf).
    #[arg(long)]
    model: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 640)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// Focal length in pixels.
    #[arg(long, default_value_t = 700.0)]
    focal: f64,
    /// Azimuth in degrees.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    azimuth: f64,
    /// Elevation in degrees.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    elevation: f64,
    /// Roll in degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    roll: f64,
    /// Distance to the model's box centre in metres.
    #[arg(long, default_value_t = 3.0)]
    distance: f64,
    /// Where the box centre lands (pixels); default: the image centre.
    #[arg(long, allow_hyphen_values = true)]
    x: Option<f64>,
    /// Where the box centre lands (pixels); default: the image centre.
    #[arg(long, allow_hyphen_values = true)]
    y: Option<f64>,
    /// Instead of the slider pose, print the slider settings that reproduce the first object of this
    /// ground-truth file (what the page's default view is made from).
    #[arg(long)]
    view_of: Option<PathBuf>,
}

/// Prints `{"pose": {R, t, f}, "segments": [x0, y0, x1, y1, ...]}`.
pub fn run(a: OutlineArgs) -> Result<(), String> {
    let mesh = crate::load_mesh(&a.model)?;
    if let Some(gt_path) = &a.view_of {
        let bytes = std::fs::read(gt_path)
            .map_err(|e| format!("cannot read {}: {e}", gt_path.display()))?;
        let gt =
            finepose::eval::contract::read_ground_truth(&bytes, &gt_path.display().to_string())
                .map_err(|e| e.to_string())?;
        let o = gt
            .objects
            .first()
            .ok_or_else(|| format!("{} has no objects", gt_path.display()))?;
        let intrinsics = finepose::Intrinsics::new(o.focal_px, gt.width, gt.height)
            .map_err(|e| e.to_string())?;
        let view = finepose::preview::preview_view_of(
            &mesh,
            &finepose::Camera {
                intrinsics,
                pose: o.pose,
            },
        );
        println!(
            "{}",
            serde_json::to_string(&view).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    let view = PreviewView {
        azimuth: a.azimuth,
        elevation: a.elevation,
        roll: a.roll,
        distance: a.distance,
        focal: a.focal,
        width: a.width,
        height: a.height,
        x: a.x.unwrap_or(a.width as f64 / 2.0),
        y: a.y.unwrap_or(a.height as f64 / 2.0),
    };
    let cam = preview_camera(&mesh, &view).map_err(|e| e.to_string())?;
    let segments = outline_flat(&mesh, &MeshEdges::new(&mesh), &mut Renderer::new(), &cam);
    let out = serde_json::json!({
        "pose": {"R": cam.pose.rows(), "t": cam.pose.t_array(), "f": cam.intrinsics.focal_px},
        "segments": segments,
    });
    println!("{out}");
    Ok(())
}
