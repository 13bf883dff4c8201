//! Diagnostics of the pipeline on scenes: where the correct pose is lost.
mod common;

use finepose::eval::metric::pose_error;
use finepose::session::{Session, SessionOptions};

fn main() {
    let common::SceneArgs { dir, n, known, .. } = common::SceneArgs::from_env();
    let dir = dir.as_path();
    for i in 0..n {
        let Some(common::SceneCase {
            stem,
            object,
            mesh,
            photo,
        }) = common::load_scene(dir, i)
        else {
            break;
        };
        let o = &object;
        let opts = SessionOptions {
            focal_px: known.then_some(o.focal_px),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        s.run(|_| {}).unwrap();
        let v = mesh.positions();
        // correspondences: how many points have a detection within 10 px of truth
        let cam = finepose::Camera {
            intrinsics: finepose::Intrinsics::new(o.focal_px, 640, 480).unwrap(),
            pose: o.pose,
        };
        let corr = s.correspondences();
        let mut good_pts = std::collections::BTreeSet::new();
        let mut good = 0;
        for c in corr {
            if let Some(p) = cam.project(&c.model_xyz) {
                if (p - finepose::geometry::Point2::new(c.pixel.x, c.pixel.y)).norm() < 10.0 {
                    good += 1;
                    good_pts.insert(c.point);
                }
            }
        }
        let scored = s.scored();
        let errs: Vec<f64> = scored
            .iter()
            .map(|c| pose_error(v, &c.proposal.pose, &o.pose))
            .collect();
        let best = errs.iter().cloned().fold(f64::INFINITY, f64::min);
        let top = scored
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.score.total_cmp(&b.1.score))
            .map(|(i, _)| i);
        let top_err = top.map(|i| errs[i]).unwrap_or(f64::NAN);
        let top_inl = top.map(|i| scored[i].inliers).unwrap_or(0);
        let n_below = errs.iter().filter(|&&e| e < 0.1).count();
        let fbest = scored
            .iter()
            .zip(&errs)
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(c, _)| c.proposal.focal_px)
            .unwrap_or(0.0);
        let pick = |f: &dyn Fn(&finepose::session::ScoredCandidate) -> f64| {
            scored
                .iter()
                .enumerate()
                .max_by(|a, b| f(a.1).total_cmp(&f(b.1)))
                .map(|(i, _)| errs[i])
                .unwrap_or(f64::NAN)
        };
        let by_inl = pick(&|c| c.inliers as f64 - c.d_cost * 1e-6);
        let mix1 = pick(&|c| c.score + 0.05 * c.inliers as f64);
        let mix2 = pick(&|c| c.score + 0.2 * c.inliers as f64);
        if std::env::var("FP_FEAT").is_ok() {
            let bi = errs
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map(|x| x.0)
                .unwrap_or(0);
            for (tag, j) in [("best", bi), ("top ", top.unwrap_or(0))] {
                let c = &scored[j];
                let f: Vec<String> = c.features[..8].iter().map(|v| format!("{v:6.3}")).collect();
                eprintln!(
                    "  {tag} err {:.3} inl {:2} d {:6.1} score {:7.3} | {}",
                    errs[j],
                    c.inliers,
                    c.d_cost,
                    c.score,
                    f.join(" ")
                );
            }
        }
        eprintln!(
            "RANK {stem} svm {top_err:.3} inliers {by_inl:.3} mix0.05 {mix1:.3} mix0.2 {mix2:.3} best {best:.3}"
        );
        println!(
            "{stem} {:12} vis {:.2} corr {:4} good {:3} pts {:2}/{:2} | scored {:3} best_err {:.3} (f {:.0} vs {:.0}) n<0.1 {:2} top_err {:.3} top_inl {}",
            o.model,
            o.visible_fraction,
            corr.len(),
            good,
            good_pts.len(),
            s.interest_points().len(),
            scored.len(),
            best,
            fbest,
            o.focal_px,
            n_below,
            top_err,
            top_inl
        );
    }
}
