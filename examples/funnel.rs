//! Diagnostic: where the correct pose is lost, stage by stage (the funnel).
//! `cargo run --release --example funnel -- SCENES N [known|unknown]`
//! Per scene: the best symmetric Eq. 9 error among all admissible RANSAC candidates (and the rank of
//! the first correct one by inliers), among the scored top, among the refined, and the reported one.
//! With `FP_CANDIDATES_ONLY=1`, only the 1-based rank of the first candidate below 0.1 and below 0.05
//! (the data of the paper's Fig. 7, `scripts/fig7.py`).
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions, Stage, Units};

fn main() {
    let common::SceneArgs { dir, n, known, .. } = common::SceneArgs::from_env();
    let dir = dir.as_path();
    let mut tally = std::collections::BTreeMap::<&str, usize>::new();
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
        let err = |p: &finepose::geometry::camera::ModelToCamera| {
            symmetric_pose_error(mesh.positions(), &sym, p, &o.pose)
        };
        // All candidates: a session with no cap, stopped when scoring starts.
        let opts = SessionOptions {
            focal_px: known.then_some(o.focal_px),
            score_top: usize::MAX,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo.clone(), opts).unwrap();
        while s.stage() != Stage::Scoring && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let all = s.candidates();
        let errs: Vec<f64> = all.iter().map(|c| err(&c.0)).collect();
        let all_best = errs.iter().copied().fold(f64::INFINITY, f64::min);
        let first_ok = errs.iter().position(|&e| e < 0.1);
        let first_fine = errs.iter().position(|&e| e < 0.05);
        if std::env::var("FP_CANDIDATES_ONLY").is_ok() {
            // Fig. 7's data: the rank (by inliers, then D) of the first correct candidate.
            let rank = |r: Option<usize>| r.map_or("-".to_string(), |r| (r + 1).to_string());
            println!(
                "{stem} {} candidates {} first@0.1 {} first@0.05 {}",
                o.model,
                all.len(),
                rank(first_ok),
                rank(first_fine)
            );
            continue;
        }
        // The real session.
        let opts = SessionOptions {
            focal_px: known.then_some(o.focal_px),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let before: Vec<f64> = s.scored().iter().map(|c| err(&c.proposal.pose)).collect();
        s.run(|_| {}).unwrap();
        // Refined candidates: error before → after.
        let pairs: Vec<String> = s
            .scored()
            .iter()
            .enumerate()
            .filter(|(_, c)| c.coverage.is_some())
            .filter(|(i, c)| {
                before.get(*i).is_some_and(|&b| b < 0.2) || err(&c.proposal.pose) < 0.2
            })
            .map(|(i, c)| {
                format!(
                    "{:.3}->{:.3}",
                    before.get(i).copied().unwrap_or(f64::NAN),
                    err(&c.proposal.pose)
                )
            })
            .collect();
        let scored_before_best = before.iter().copied().fold(f64::INFINITY, f64::min);
        let scored_best = s
            .scored()
            .iter()
            .map(|c| err(&c.proposal.pose))
            .fold(f64::INFINITY, f64::min);
        let refined: Vec<(f64, f64)> = s
            .scored()
            .iter()
            .filter_map(|c| Some((err(&c.proposal.pose), c.coverage?)))
            .collect();
        let refined_best = refined.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let top = s
            .result()
            .and_then(|d| d.detections.first())
            .map(|d| err(&d.pose))
            .unwrap_or(f64::NAN);
        for (k, e) in [
            ("all", all_best),
            ("prescored", scored_before_best),
            ("scored", scored_best),
            ("refined", refined_best),
            ("top", top),
        ] {
            if e < 0.1 {
                *tally.entry(k).or_default() += 1;
            }
            if e < 0.05 {
                *tally
                    .entry(match k {
                        "all" => "all@.05",
                        "scored" => "scored@.05",
                        "prescored" => "prescored@.05",
                        "refined" => "refined@.05",
                        _ => "top@.05",
                    })
                    .or_default() += 1;
            }
        }
        println!(
            "{stem} {:14} n {:5} all {all_best:.3} (first ok rank {}) scored {scored_best:.3} refined {refined_best:.3} top {top:.3} pre {scored_before_best:.3} | {}",
            o.model,
            all.len(),
            first_ok.map(|r| r.to_string()).unwrap_or("-".into()),
            pairs.join(" ")
        );
    }
    println!("TALLY over {n}: {tally:?}");
}
