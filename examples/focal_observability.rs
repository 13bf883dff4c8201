//! Experiment: can a wrong focal length explain the same image? For each scene and factor k, the
//! pose that best reprojects the mesh's vertices (as the true camera sees them) through a camera of
//! focal length k·f (least squares, `solve_pnp`): its RMS and 90th-percentile vertex residual in
//! pixels, and its Eq. 9 error against the truth. A residual of a pixel or two is below what edges
//! tell apart: the focal length (and the depth with it, and Eq. 9) is then not observable from the
//! photo, however good the search. `cargo run --release --example focal_observability -- SCENES N`
mod common;

use finepose::Intrinsics;
use finepose::eval::metric::pose_error;
use finepose::geometry::lm::{PointMatch, Robust};
use finepose::geometry::pnp::solve_pnp;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(18);
    let mut medians = Vec::new();
    println!("scene model              depth  diag_px  k=1.1: rms p90 eq9   k=1.25: rms p90 eq9");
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
        let (w, h) = (photo.original_width, photo.original_height);
        let k0 = Intrinsics::new(o.focal_px, w, h).unwrap();
        let centre = mesh.bounds().centre();
        let c = o.pose.apply(&centre).coords;
        let base: Vec<_> = mesh
            .positions()
            .iter()
            .filter_map(|x| k0.project(&o.pose.apply(x)))
            .collect();
        let (mut lo, mut hi) = (base[0], base[0]);
        for p in &base {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let diag = (hi - lo).norm();
        let mut cols = Vec::new();
        for k in [1.1, 1.25] {
            let kk = Intrinsics::new(o.focal_px * k, w, h).unwrap();
            let step = (mesh.positions().len() / 400).max(1);
            let matches: Vec<PointMatch> = mesh
                .positions()
                .iter()
                .step_by(step)
                .filter_map(|x| {
                    k0.project(&o.pose.apply(x)).map(|p| PointMatch {
                        model_xyz: *x,
                        pixel: p,
                    })
                })
                .collect();
            let Ok(fit) = solve_pnp(&matches, &kk, Robust::None) else {
                cols.push("   (no fit)          ".into());
                continue;
            };
            let mut d: Vec<f64> = matches
                .iter()
                .filter_map(|m| {
                    kk.project(&fit.pose.apply(&m.model_xyz))
                        .map(|q| (q - m.pixel).norm())
                })
                .collect();
            d.sort_by(f64::total_cmp);
            let p90 = d[d.len() * 9 / 10];
            let err = pose_error(mesh.positions(), &fit.pose, &o.pose);
            if k == 1.1 {
                medians.push(fit.rms_px);
            }
            cols.push(format!("{:6.2} {p90:6.2} {err:5.3}", fit.rms_px));
        }
        println!(
            "{stem}  {:18} {:5.1} {diag:7.0}   {}   {}",
            o.model, c.z, cols[0], cols[1]
        );
    }
    medians.sort_by(f64::total_cmp);
    let below = medians.iter().filter(|&&m| m < 1.0).count();
    println!(
        "k = 1.1: the best pose at the wrong focal length reprojects within 1 px RMS in {below} of {} scenes (median RMS {:.2} px)",
        medians.len(),
        medians[medians.len() / 2]
    );
}
