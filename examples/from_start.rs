//! Diagnostic: the labelling tool's "refine with the detector" on validation scenes. Per scene a
//! start a few degrees and centimetres off the truth (seeded, the same for every build), the
//! session run from it (f known), and the symmetric Eq. 9 error of the start and of the detection
//! reported first (the answer to the start).
//! `cargo run --release --example from_start -- SCENES N`; with `FP_START_ALONE=1` the start is
//! refined and verified alone (no search candidate scored or refined): its own refinement.
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::geometry::{Vector3, exp_so3};
use finepose::session::{Session, SessionOptions};

/// A deterministic number in [−1, 1) from a scene index and a draw.
fn draw(scene: usize, k: u64) -> f64 {
    let mut x = (scene as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ k.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 31;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn main() {
    let common::SceneArgs { dir, n, .. } = common::SceneArgs::from_env();
    let alone = std::env::var("FP_START_ALONE").is_ok();
    let mut rows: Vec<(f64, f64)> = Vec::new();
    let mut shifts: Vec<f64> = Vec::new();
    for i in 0..n {
        let Some(common::SceneCase {
            stem,
            object: o,
            mesh,
            photo,
        }) = common::load_scene(dir.as_path(), i)
        else {
            break;
        };
        let sym = detect_symmetry(&mesh);
        let err = |p: &finepose::geometry::camera::ModelToCamera| {
            symmetric_pose_error(mesh.positions(), &sym, p, &o.pose)
        };
        // About 2–3.5° and 3–5 % of the depth off.
        let axis = Vector3::new(draw(i, 1), draw(i, 2), draw(i, 3));
        let angle = (2.0 + 1.5 * draw(i, 4).abs()).to_radians();
        let shift = Vector3::new(draw(i, 5), draw(i, 6), draw(i, 7));
        let depth = o.pose.translation.norm();
        let start = finepose::ModelToCamera {
            rotation: exp_so3(&(axis.normalize() * angle)) * o.pose.rotation,
            translation: o.pose.translation
                + shift.normalize() * depth * (0.03 + 0.02 * draw(i, 8).abs()),
        };
        let mut options = SessionOptions {
            focal_px: Some(o.focal_px),
            initial: Some((start, o.focal_px)),
            ..SessionOptions::default()
        };
        if alone {
            // The start alone: scored, refined and verified without the search's candidates.
            options.score_top = 1;
            options.full_top = 1;
            options.refine_top = 1;
            options.turn_parents = 0;
        }
        let det = Session::new(mesh.clone(), photo, options)
            .unwrap()
            .run(|_| {})
            .unwrap()
            .clone();
        let Some(first) = det.detections.first() else {
            println!("{stem} {} start {:.3} no detection", o.model, err(&start));
            continue;
        };
        let (before, after) = (err(&start), err(&first.pose));
        // How far the start moves the object's origin in the image.
        let image = |t: &Vector3| Vector3::new(t.x / t.z, t.y / t.z, 0.0) * o.focal_px;
        let shift_px = (image(&start.translation) - image(&o.pose.translation)).norm();
        println!(
            "{stem} {} start {before:.3} answer {after:.3} score {:.2} shift {shift_px:.0} px",
            o.model, first.score
        );
        rows.push((before, after));
        shifts.push(shift_px);
    }
    shifts.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (shifts.first(), shifts.last()) {
        println!(
            "the starts move the object {lo:.0}–{hi:.0} px in the image (median {:.0})",
            shifts[shifts.len() / 2]
        );
    }
    let within = |b: f64, pick: fn(&(f64, f64)) -> f64| rows.iter().filter(|r| pick(r) < b).count();
    for b in [0.02, 0.05, 0.1] {
        println!(
            "TALLY over {}: within {b}: starts {}, answers {}",
            rows.len(),
            within(b, |r| r.0),
            within(b, |r| r.1)
        );
    }
}
