//! Experiment: does refinement converge from near the truth on real scenes? For each scene, nudged
//! true poses (rotation ~3°, depth ±4 %, a few pixels of shift), refined with the session's options;
//! prints the symmetric Eq. 9 error before → after and the coverage at 1.5 px after.
//! `cargo run --release --example refine_conv -- SCENES N` (env FP_RI: iterations, FP_SIL: silhouette-only iterations)
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::geometry::{Vector3, exp_so3};
use finepose::render::Renderer;
use finepose::score::features::Proposal;
use finepose::score::refine::{RefineOptions, oriented_coverages, refine_pose};
use finepose::session::SessionOptions;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    // FP_FOCAL = k: the start's focal length is k·f and its translation k·t (same size in the
    // image, wrong perspective), refined with the focal length free; prints f/f_gt after.
    let focal_factor = env("FP_FOCAL", 1.0);
    let d = RefineOptions {
        max_iterations: SessionOptions::default().refine_iterations,
        ..RefineOptions::default()
    };
    let options = RefineOptions {
        max_iterations: env("FP_RI", d.max_iterations as f64) as u32,
        silhouette_iterations: env("FP_SIL", d.silhouette_iterations as f64) as u32,
        initial_radius_px: env("FP_R0", d.initial_radius_px),
        final_radius_px: env("FP_R1", d.final_radius_px),
        refine_focal: focal_factor != 1.0,
        ..d
    };
    let nudges = [
        ([0.04, -0.03, 0.02], 1.04),
        ([-0.03, 0.04, -0.02], 0.96),
        ([0.02, 0.03, 0.04], 1.03),
        ([-0.04, -0.02, 0.03], 0.97),
    ];
    let mut renderer = Renderer::new();
    let (mut ok_before, mut ok_after, mut total, mut sum_after) = (0, 0, 0, 0.0);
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
        let mut line = Vec::new();
        let amp = env("FP_NUDGE", 1.0);
        for (w, k) in nudges {
            let (w, k) = (w.map(|v| v * amp), 1.0 + (k - 1.0) * amp);
            let mut pose = o.pose;
            let c = pose.apply(&centre).coords;
            let r = exp_so3(&Vector3::new(w[0], w[1], w[2]));
            pose.rotation = r * pose.rotation;
            pose.translation = r * (pose.translation - c)
                + c
                + c * (k - 1.0)
                + Vector3::new(0.01, -0.01, 0.0) * (c.z * amp);
            pose.translation *= focal_factor;
            let start = Proposal {
                pose,
                focal_px: o.focal_px * scale * focal_factor,
            };
            let e0 = symmetric_pose_error(mesh.positions(), &sym, &pose, &o.pose);
            // FP_MS = "1.06,0.94": also refine from the start moved along its viewing ray by these
            // depth factors; keep the result with the best coverage at 1.5 px.
            let factors: Vec<f64> = std::iter::once(1.0)
                .chain(
                    std::env::var("FP_MS")
                        .unwrap_or_default()
                        .split(',')
                        .filter_map(|v| v.parse().ok()),
                )
                .collect();
            // FP_YAW = degrees: two more starts turned by ± that about the model's up axis through its centre.
            let yaw = env("FP_YAW", 0.0).to_radians();
            let mut starts: Vec<(f64, f64)> = factors.iter().map(|&k| (k, 0.0)).collect();
            if yaw != 0.0 {
                starts.push((1.0, yaw));
                starts.push((1.0, -yaw));
            }
            let mut best: Option<(f64, finepose::score::refine::RefineOutcome)> = None;
            for (k, a) in starts {
                let mut st = start;
                st.pose.translation *= k;
                if a != 0.0 {
                    let up = st.pose.rotation * Vector3::new(0.0, 1.0, 0.0);
                    let c = st.pose.apply(&centre).coords;
                    let r = exp_so3(&(up * a));
                    st.pose.rotation = r * st.pose.rotation;
                    st.pose.translation = r * (st.pose.translation - c) + c;
                }
                let out = refine_pose(&mut renderer, &mesh, pf, &st, &options).unwrap();
                let cov = if std::env::var("FP_MS_COST").is_ok() {
                    -out.cost_after
                } else {
                    oriented_coverages(&mut renderer, &mesh, pf, &out.candidate, &[1.5])
                        .unwrap_or_default()
                        .first()
                        .copied()
                        .unwrap_or(0.0)
                };
                if best.as_ref().is_none_or(|b| cov > b.0) {
                    best = Some((cov, out));
                }
            }
            let out = best.unwrap().1;
            let e1 = symmetric_pose_error(mesh.positions(), &sym, &out.candidate.pose, &o.pose);
            let cov = oriented_coverages(&mut renderer, &mesh, pf, &out.candidate, &[1.5])
                .unwrap_or_default();
            ok_before += (e0 < 0.05) as usize;
            ok_after += (e1 < 0.05) as usize;
            sum_after += e1;
            total += 1;
            let fr = out.candidate.focal_px / (o.focal_px * scale);
            line.push(format!(
                "{e0:.3}->{e1:.3} c{:.2} {}it f{fr:.2}",
                cov.first().copied().unwrap_or(0.0),
                out.iterations
            ));
        }
        println!("{stem} {:14} {}", o.model, line.join(" | "));
    }
    println!(
        "below 0.05: before {ok_before}/{total}, after {ok_after}/{total}; mean after {:.4}",
        sum_after / total as f64
    );
}
