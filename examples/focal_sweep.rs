//! Experiment: is the focal length observable from edge alignment? From the ground-truth pose with
//! f scaled by a factor (t scaled with it, so the object's centre projects to the same pixel and its
//! size stays about the same), refine at that fixed f and measure the alignment; print the factor
//! each measure prefers. `cargo run --release --example focal_sweep -- SCENES N`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::render::Renderer;
use finepose::score::features::Proposal;
use finepose::score::refine::{RefineOptions, oriented_coverages, refine_pose};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let factors: Vec<f64> = if args.len() > 3 {
        vec![
            0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.4, 1.6, 1.8, 2.0, 2.4, 2.8,
        ]
    } else {
        vec![0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.4, 1.6]
    };
    // Optional: start from the top detection of a detections folder instead of the truth.
    let det_dir = args.get(3).map(std::path::PathBuf::from);
    let iterations: u32 = std::env::var("FP_IT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(12);
    let mut renderer = Renderer::new();
    for i in 0..n {
        let Some(common::SceneCase {
            stem,
            object: o,
            mesh,
            photo,
        }) = common::load_scene(dir, i)
        else {
            break;
        };
        let scale = photo.scale;
        let s = common::session_with_photo_features(&mesh, photo, o.focal_px);
        let pf = s.photo_features().unwrap();
        let sym = detect_symmetry(&mesh);
        let centre = mesh.bounds().centre();
        let (start_pose, start_f) = match &det_dir {
            Some(d) => {
                let text = std::fs::read(d.join(format!("{stem}.json"))).unwrap();
                let det = finepose::eval::contract::read_detections(&text, "det").unwrap();
                let top = &det.detections[0];
                (top.pose, top.focal_px)
            }
            None => (o.pose, o.focal_px),
        };
        let mut line = Vec::new();
        let mut best = (f64::NEG_INFINITY, 0.0);
        for &k in &factors {
            let mut pose = start_pose;
            // Scale the depth of the centre; keep its projection.
            let c = pose.apply(&centre).coords;
            pose.translation += c * (k - 1.0);
            let start = Proposal {
                pose,
                focal_px: start_f * scale * k,
            };
            let out = refine_pose(
                &mut renderer,
                &mesh,
                pf,
                &start,
                &RefineOptions {
                    max_iterations: iterations,
                    ..RefineOptions::default()
                },
            )
            .unwrap();
            let cov = oriented_coverages(&mut renderer, &mesh, pf, &out.candidate, &[1.5, 3.0])
                .unwrap_or_default();
            let err = symmetric_pose_error(mesh.positions(), &sym, &out.candidate.pose, &o.pose);
            let score = cov.first().copied().unwrap_or(0.0) + cov.get(1).copied().unwrap_or(0.0);
            if score > best.0 {
                best = (score, k);
            }
            line.push(format!(
                "{:.2}:{:.3}/e{:.2}",
                k * start_f / o.focal_px,
                score,
                err
            ));
        }
        println!("{stem} {:14} best {} | {}", o.model, best.1, line.join(" "));
    }
}
