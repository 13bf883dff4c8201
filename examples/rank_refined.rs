//! Experiment: after the session, compare rankings of the refined (verified) candidates.
//! `cargo run --release --example rank_refined -- SCENES N [known|unknown]`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::render::Renderer;
use finepose::score::refine::oriented_coverages;
use finepose::session::{Session, SessionOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let known = args.get(3).map(|s| s == "known").unwrap_or(true);
    let mut renderer = Renderer::new();
    let mut tally = std::collections::BTreeMap::<&str, usize>::new();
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
        let rt = std::env::var("FP_RT")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(SessionOptions::default().refine_top);
        let ri = std::env::var("FP_RI")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(SessionOptions::default().refine_iterations);
        let opts = SessionOptions {
            focal_px: known.then_some(o.focal_px),
            refine_top: rt,
            refine_iterations: ri,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        s.run(|_| {}).unwrap();
        let sym = detect_symmetry(&mesh);
        let pf = s.photo_features().unwrap();
        let rows: Vec<(f64, f64, f64, f64, Vec<f64>, usize, f64)> = s
            .scored()
            .iter()
            .filter(|c| c.coverage.is_some())
            .filter_map(|c| {
                let [cov2, cov, cov5, ..] = c.coverages?;
                let err = symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose);
                Some((err, cov, cov2, cov5, c.features.clone(), c.inliers, c.score))
            })
            .collect();
        let p2: usize = std::env::var("FP_P2")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        let t0 = std::time::Instant::now();
        let mut rows = rows;
        if p2 > 0 {
            let mut verified: Vec<&finepose::session::ScoredCandidate> =
                s.scored().iter().filter(|c| c.coverage.is_some()).collect();
            verified.sort_by(|a, b| b.coverage.unwrap().total_cmp(&a.coverage.unwrap()));
            rows.clear();
            let ro = finepose::score::RefineOptions {
                max_iterations: 20,
                silhouette_iterations: 0,
                initial_radius_px: 10.0,
                refine_focal: !known,
                ..Default::default()
            };
            for c in verified.iter().take(p2) {
                let out = finepose::score::refine_pose(&mut renderer, &mesh, pf, &c.proposal, &ro)
                    .unwrap();
                let cand = out.candidate;
                let c3 = oriented_coverages(&mut renderer, &mesh, pf, &cand, &[3.0, 1.5])
                    .unwrap_or_default();
                let (cov, cov2) = (
                    c3.first().copied().unwrap_or(0.0),
                    c3.get(1).copied().unwrap_or(0.0),
                );
                let err = symmetric_pose_error(mesh.positions(), &sym, &cand.pose, &o.pose);
                rows.push((err, cov, cov2, cov, c.features.clone(), c.inliers, c.score));
            }
        }
        let p2ms = t0.elapsed().as_secs_f64() * 1e3;
        if p2 > 0 {
            println!("pass2 {p2ms:.0} ms");
        }
        let best = rows.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let all_best = s
            .scored()
            .iter()
            .map(|c| symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose))
            .fold(f64::INFINITY, f64::min);
        let pick = |f: &dyn Fn(&(f64, f64, f64, f64, Vec<f64>, usize, f64)) -> f64| {
            rows.iter()
                .max_by(|a, b| f(a).total_cmp(&f(b)))
                .map(|r| r.0)
                .unwrap_or(f64::NAN)
        };
        let cands: Vec<(&str, f64)> = vec![
            ("cov3", pick(&|r| r.1)),
            ("cov1.5", pick(&|r| r.2)),
            ("cov5", pick(&|r| r.3)),
            ("svm", pick(&|r| r.6)),
            ("hogm", pick(&|r| r.4[1])),
            ("cov3*hogm", pick(&|r| r.1 * r.4[1])),
            ("cov1.5+cov3", pick(&|r| r.1 + r.2)),
            ("cov3-c25/50", pick(&|r| r.1 - r.4[4] / 50.0)),
            ("cov3+0.01inl", pick(&|r| r.1 + 0.01 * r.5 as f64)),
            ("cov3*region", pick(&|r| r.1 * r.4[2].min(1.0))),
            ("cov3+tex", pick(&|r| r.1 + 0.5 * r.4[7])),
        ];
        for (k, e) in &cands {
            if *e < 0.1 {
                *tally.entry(k).or_default() += 1;
            }
        }
        if best < 0.1 {
            *tally.entry("oracle_refined").or_default() += 1;
        }
        if all_best < 0.1 {
            *tally.entry("oracle_scored").or_default() += 1;
        }
        let line: Vec<String> = cands.iter().map(|(k, e)| format!("{k} {e:.3}")).collect();
        println!(
            "{stem} {:16} refined {} best {best:.3} (scored best {all_best:.3}) | {}",
            o.model,
            rows.len(),
            line.join(" | ")
        );
    }
    println!("TALLY over {n}: {tally:?}");
}
