//! Diagnostic: how the wrong refined poses differ from the truth. Per scene, for the reported top
//! and for every refined candidate with symmetric Eq. 9 between 0.1 and 0.6: the rotation that takes
//! the truth to it in the model frame (angle, axis), its depth ratio and its error.
//! `cargo run --release --example rot_diag -- SCENES N [known|unknown]`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions};

fn main() {
    let common::SceneArgs { dir, n, known, .. } = common::SceneArgs::from_env();
    let dir = dir.as_path();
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
        let sym = detect_symmetry(&mesh);
        let opts = SessionOptions {
            focal_px: known.then_some(o.focal_px),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        s.run(|_| {}).unwrap();
        let describe = |p: &finepose::geometry::camera::ModelToCamera| {
            let d = o.pose.rotation.transpose() * p.rotation;
            let angle = ((d.trace() - 1.0) / 2.0)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            let axis = nalgebra::Vector3::new(
                d[(2, 1)] - d[(1, 2)],
                d[(0, 2)] - d[(2, 0)],
                d[(1, 0)] - d[(0, 1)],
            );
            let axis = if axis.norm() > 1e-9 {
                axis.normalize()
            } else {
                axis
            };
            format!(
                "err {:.3} angle {:5.1} axis [{:5.2} {:5.2} {:5.2}] depth {:.2}",
                symmetric_pose_error(mesh.positions(), &sym, p, &o.pose),
                angle,
                axis.x,
                axis.y,
                axis.z,
                p.translation.z / o.pose.translation.z
            )
        };
        let top = s
            .result()
            .and_then(|d| d.detections.first())
            .map(|d| describe(&d.pose))
            .unwrap_or_default();
        println!("{stem} {} TOP {top}", o.model);
        for c in s.scored().iter().filter(|c| c.coverage.is_some()) {
            let e = symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose);
            if e < 0.6 {
                println!(
                    "{stem} {} ref {} verify {:.2}",
                    o.model,
                    describe(&c.proposal.pose),
                    s.verification_score(c).unwrap_or(f64::NAN)
                );
            }
        }
    }
}
