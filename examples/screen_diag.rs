//! Diagnostic: why a correct RANSAC candidate is screened out. Every admissible candidate of the
//! first `score_top` gets G(P) (no screening), then per scene: the rank of the first correct one
//! (symmetric Eq. 9 below 0.1) by (inliers, D), by the screening score, by the preselection score,
//! and its verification features beside the screening winner's.
//! `cargo run --release --example screen_diag -- SCENES FIRST LAST [score_top]`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions, Stage, Units, VERIFY_DIM, screen_weights};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let first: usize = args[2].parse().unwrap();
    let last: usize = args[3].parse().unwrap();
    let score_top: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(192);
    for i in first..=last {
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
            focal_px: Some(o.focal_px),
            score_top,
            full_top: usize::MAX,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let rows: Vec<(f64, f64, f64, [f64; VERIFY_DIM])> = s
            .scored()
            .iter()
            .map(|c| {
                let f = s.verification_features(c).unwrap_or([0.0; VERIFY_DIM]);
                let screen: f64 = f
                    .iter()
                    .zip(screen_weights().iter())
                    .map(|(a, b)| a * b)
                    .sum();
                (
                    symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose),
                    screen,
                    s.preselection_score(c),
                    f,
                )
            })
            .collect();
        let rank_by =
            |key: &dyn Fn(&(f64, f64, f64, [f64; VERIFY_DIM])) -> f64| -> (Option<usize>, usize) {
                let mut idx: Vec<usize> = (0..rows.len()).collect();
                idx.sort_by(|&a, &b| key(&rows[b]).total_cmp(&key(&rows[a])));
                (idx.iter().position(|&k| rows[k].0 < 0.1), idx[0])
            };
        // `scored()` keeps the (inliers, D) order.
        let by_inl = rows.iter().position(|r| r.0 < 0.1);
        let (by_screen, top_screen) = rank_by(&|r| r.1);
        let (by_pre, _) = rank_by(&|r| r.2);
        let best = rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.0 < 0.1)
            .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
            .map(|(k, _)| k);
        println!(
            "{stem} {:16} n {:4} correct {:3} rank inliers {:?} screen {:?} pre {:?}",
            o.model,
            rows.len(),
            rows.iter().filter(|r| r.0 < 0.1).count(),
            by_inl,
            by_screen,
            by_pre
        );
        let show = |name: &str, k: usize| {
            let r = &rows[k];
            let f: Vec<String> = r.3.iter().map(|x| format!("{x:.2}")).collect();
            println!(
                "   {name:6} err {:.3} screen {:.2} pre {:.2} | {}",
                r.0,
                r.1,
                r.2,
                f.join(" ")
            );
        };
        show("top", top_screen);
        if let Some(k) = best {
            show("okbest", k);
        }
    }
}
