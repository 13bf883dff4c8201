//! Diagnostic: the refinement of a session's near-correct candidates, iteration by iteration.
//! Runs scene `I` of a scenes folder to the refinement stage (f known), then refines every scored
//! candidate within symmetric Eq. 9 0.2 of the truth from each of the session's depth starts, and
//! prints the error per iteration, the end's error, termination and its coverage at 1.5 px.
//! `cargo run --release --example refine_scene -- SCENES I [iterations]`
mod common;

use finepose::eval::contract::{BBox, Detection, Detections, write_detections};
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::render::Renderer;
use finepose::score::RefineOptions;
use finepose::score::refine::{Refiner, oriented_coverages};
use finepose::session::{REFINE_DEPTH_STARTS, Session, SessionOptions, Stage, Units};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let i: usize = args[2].parse().unwrap();
    let iterations: u32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10);
    let common::SceneCase {
        stem,
        object: o,
        mesh,
        photo,
    } = common::load_scene(dir, i).unwrap();
    let sym = detect_symmetry(&mesh);
    let err =
        |p: &finepose::ModelToCamera| symmetric_pose_error(mesh.positions(), &sym, p, &o.pose);
    let mut s = Session::new(
        mesh.clone(),
        photo,
        SessionOptions {
            focal_px: Some(o.focal_px),
            ..SessionOptions::default()
        },
    )
    .unwrap();
    while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
        s.step(&mut Units(1)).unwrap();
    }
    let pf = s.photo_features().unwrap();
    let mut r = Renderer::new();
    let options = RefineOptions {
        max_iterations: iterations,
        ..RefineOptions::default()
    };
    // With FP_DUMP=PREFIX, each pose as a detections file PREFIX_TAG.json (for `finepose overlay`).
    let dump = |tag: String, pose: &finepose::ModelToCamera| {
        let Ok(prefix) = std::env::var("FP_DUMP") else {
            return;
        };
        let detection = Detection {
            model: o.model.clone(),
            score: 0.0,
            pose: *pose,
            focal_px: o.focal_px,
            bbox: BBox {
                x0: 0.0,
                y0: 0.0,
                x1: 1.0,
                y1: 1.0,
            },
            confidence: None,
        };
        let file = Detections {
            detections: vec![detection],
            timings_ms: Default::default(),
            focal_source: None,
            stopped: false,
        };
        std::fs::write(
            format!("{prefix}_{tag}.json"),
            write_detections(&file).unwrap(),
        )
        .unwrap();
    };
    for (k, c) in s.scored().iter().enumerate() {
        let e0 = err(&c.proposal.pose);
        if e0 >= 0.2 {
            continue;
        }
        println!(
            "{stem} candidate {k} err {e0:.3} inliers {} preselect {:.2}",
            c.inliers,
            s.preselection_score(c)
        );
        dump(format!("{k}"), &c.proposal.pose);
        for f in REFINE_DEPTH_STARTS {
            let mut from = c.proposal;
            from.pose.translation *= f;
            let mut rf = Refiner::new(&mesh, pf, &from, &options).unwrap();
            let mut trace = vec![format!("{:.3}", err(&from.pose))];
            while !rf.step(&mut r, &mesh, pf).unwrap() {
                trace.push(format!("{:.3}", err(&rf.current().pose)));
            }
            let out = rf.finish(&mut r, &mesh, pf);
            dump(format!("{k}_{f}"), &out.candidate.pose);
            if std::env::var("FP_PATH").is_ok() {
                // The coverage along the straight path from the refined pose to the truth.
                let a = out.candidate.pose;
                let dr = finepose::geometry::log_so3(&(o.pose.rotation * a.rotation.transpose()));
                let line: Vec<String> = (0..=10)
                    .map(|q| {
                        let t = q as f64 / 10.0;
                        let mut p = out.candidate;
                        p.pose.rotation = finepose::geometry::exp_so3(&(dr * t)) * a.rotation;
                        p.pose.translation = a.translation * (1.0 - t) + o.pose.translation * t;
                        let v = oriented_coverages(&mut r, &mesh, pf, &p, &[1.5, 3.0])
                            .unwrap_or_default();
                        format!("{:.2}/{:.2}", v[0], v[1])
                    })
                    .collect();
                println!("    path to truth: {}", line.join(" "));
            }
            if std::env::var("FP_SEARCH").is_ok() {
                let (p, evals) = coverage_search(&mut r, &mesh, pf, &out.candidate);
                let cov =
                    oriented_coverages(&mut r, &mesh, pf, &p, &[1.5, 3.0]).unwrap_or_default();
                println!(
                    "    search: err {:.3} cov {:?} evals {evals}",
                    err(&p.pose),
                    cov
                );
            }
            let cov =
                oriented_coverages(&mut r, &mesh, pf, &out.candidate, &[1.5]).map_or(0.0, |c| c[0]);
            println!(
                "  start x{f:.2}: {} | end {:.3} cov {cov:.2} {:?} cost {:.2}->{:.2}",
                trace.join(" "),
                err(&out.candidate.pose),
                out.termination,
                out.cost_before,
                out.cost_after
            );
        }
    }
}

/// Coordinate search on the oriented coverage (1.5 and 3 px) around `c`: ±steps of the rotation
/// about the model's centre (camera axes; the pose update of the refinement's `apply_step`, which is
/// crate-private), the lateral shift and the depth, halved when none helps.
fn coverage_search(
    r: &mut Renderer,
    mesh: &finepose::Mesh,
    pf: &finepose::score::PhotoFeatures,
    c: &finepose::score::Proposal,
) -> (finepose::score::Proposal, usize) {
    use finepose::geometry::{Vector3, exp_so3};
    let objective = |r: &mut Renderer, c: &finepose::score::Proposal| -> f64 {
        oriented_coverages(r, mesh, pf, c, &[1.5, 3.0]).map_or(0.0, |v| v[0] + 0.5 * v[1])
    };
    let centre_model = mesh.bounds().centre();
    let mut best = *c;
    let mut best_v = objective(r, &best);
    let mut evals = 1;
    let mut rot = 0.02; // rad
    let mut shift = 0.006; // of depth
    for _round in 0..5 {
        let mut improved = true;
        while improved {
            improved = false;
            for d in 0..6 {
                for sign in [1.0, -1.0] {
                    let mut next = best;
                    let centre = best.pose.apply(&centre_model).coords;
                    if d < 3 {
                        let mut w = Vector3::zeros();
                        w[d] = sign * rot;
                        let rr = exp_so3(&w);
                        next.pose.rotation = rr * best.pose.rotation;
                        next.pose.translation = rr * (best.pose.translation - centre) + centre;
                    } else {
                        let mut t = Vector3::zeros();
                        t[d - 3] = sign * shift * centre.z * if d == 5 { 2.0 } else { 1.0 };
                        next.pose.translation = best.pose.translation + t;
                    }
                    let v = objective(r, &next);
                    evals += 1;
                    if v > best_v {
                        best_v = v;
                        best = next;
                        improved = true;
                    }
                }
            }
        }
        rot *= 0.5;
        shift *= 0.5;
    }
    (best, evals)
}
