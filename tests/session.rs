//! The whole pipeline as a session: deterministic, well-formed, and (through a golden file that
//! tests/wasm.rs also reads) identical natively and in wasm.
//! `REGENERATE=1 cargo test --release --test session` rewrites tests/data/truth/session_lack.json.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::eval::contract::{read_detections, write_detections};
use finepose::eval::scenes::fixture::{catalog_scene, scene_photo};
use finepose::session::{Session, SessionOptions, Stage, Units};

/// A session of the LACK catalog scene, not yet stepped.
fn lack_session(known_focal: bool) -> Session {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let photo = scene_photo(&scene);
    let options = SessionOptions {
        model_name: "lack.glb".into(),
        focal_px: known_focal.then_some(scene.object.focal_px),
        ..SessionOptions::default()
    };
    Session::new(mesh, photo, options).expect("session")
}

fn run(known_focal: bool) -> (String, Vec<Stage>) {
    let mut s = lack_session(known_focal);
    // One unit per step (`Units(0)`), so that every stage, even a one-unit one, is seen.
    let mut stages = Vec::new();
    loop {
        let p = s.step(&mut Units(0)).expect("step");
        if stages.last() != Some(&p.stage) {
            stages.push(p.stage);
        }
        assert!(p.done <= p.total, "progress past its total: {p:?}");
        if p.finished {
            break;
        }
    }
    (
        write_detections(s.result().expect("finished")).expect("writable"),
        stages,
    )
}

/// The kernels' work per stage (finepose::work) is a property of the inputs: two runs count the
/// same, and each stage counts the kernels it runs (the photo's features render nothing; the
/// screening renders, rasterises and iterates; the refinement iterates).
#[test]
fn a_sessions_work_is_counted_per_stage_and_deterministic() {
    use finepose::work::Kernel;
    let count = || {
        let mut s = lack_session(true);
        s.run(|_| {}).expect("run");
        s.work().collect::<Vec<_>>()
    };
    let (a, b) = (count(), count());
    assert_eq!(a, b, "the same inputs, the same work");
    let of = |stage: Stage, k: Kernel| {
        a.iter()
            .find(|(s, _)| *s == stage)
            .map_or(0, |(_, w)| w.get(k))
    };
    assert_eq!(of(Stage::Image, Kernel::Renders), 0);
    assert!(
        of(Stage::Image, Kernel::HogCells) > 0 && of(Stage::Image, Kernel::DistanceTransforms) > 0
    );
    let renders = of(Stage::Scoring, Kernel::Renders);
    assert!(renders >= 100, "{renders} renders in the scoring");
    assert!(of(Stage::Scoring, Kernel::Pixels) > 1000 * renders);
    assert!(
        of(Stage::Scoring, Kernel::EdgeMaps) > 0 && of(Stage::Scoring, Kernel::CoverageLookups) > 0
    );
    assert!(
        of(Stage::Scoring, Kernel::LmIterations) > 0
            && of(Stage::Refinement, Kernel::LmIterations) > 0
    );
}

#[test]
fn a_session_is_deterministic_well_formed_and_matches_the_golden_file() {
    let (json, stages) = run(true);
    let (again, _) = run(true);
    assert_eq!(json, again, "same input and seed, same detections");
    // Every stage is visited, in order.
    for s in [
        Stage::Image,
        Stage::Model,
        Stage::Detectors,
        Stage::Correspondences,
        Stage::Candidates,
        Stage::Scoring,
        Stage::Refinement,
        Stage::Done,
    ] {
        assert!(stages.contains(&s), "{s:?} missing from {stages:?}");
    }
    assert!(stages.windows(2).all(|w| w[0] < w[1]), "{stages:?}");
    let det = read_detections(json.as_bytes(), "session").expect("valid detections JSON");
    assert!(!det.detections.is_empty());
    assert!(
        det.detections.windows(2).all(|w| w[0].score >= w[1].score),
        "sorted best first"
    );
    for d in &det.detections {
        assert_eq!(d.model, "lack.glb");
        assert!(
            d.bbox.x0 >= 0.0
                && d.bbox.y0 >= 0.0
                && d.bbox.x1 <= 640.0
                && d.bbox.y1 <= 480.0
                && d.bbox.area() > 0.0
        );
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/truth/session_lack.json"
    );
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::write(path, &json).expect("write golden");
    }
    let golden = std::fs::read_to_string(path).expect("golden file (REGENERATE=1 writes it)");
    assert_eq!(
        golden, json,
        "the pipeline's output changed: if on purpose, REGENERATE=1 cargo test --release --test session"
    );
}

#[test]
fn unknown_focal_runs_and_reports_a_focal_length() {
    let (json, _) = run(false);
    let det = read_detections(json.as_bytes(), "session").expect("valid");
    assert!(
        det.detections
            .iter()
            .all(|d| d.focal_px > 100.0 && d.focal_px < 5000.0)
    );
}

#[test]
fn a_session_started_from_a_nearby_pose_returns_a_correct_pose() {
    // The labelling tool's "refine with the detector": a start 2° and 3 cm off the truth.
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let photo = scene_photo(&scene);
    let truth = scene.object.pose;
    let nudge = finepose::geometry::exp_so3(&finepose::geometry::Vector3::new(0.02, -0.025, 0.01));
    let start = finepose::ModelToCamera {
        rotation: nudge * truth.rotation,
        translation: truth.translation + finepose::geometry::Vector3::new(0.03, -0.02, 0.03),
    };
    let vertices = mesh.positions().to_vec();
    // LACK's top is square: a quarter turn is the same table (the symmetric Eq. 9).
    let sym = finepose::eval::symmetry::detect_symmetry(&mesh);
    let err = |p: &finepose::ModelToCamera| {
        finepose::eval::symmetry::symmetric_pose_error(&vertices, &sym, p, &truth)
    };
    let before = err(&start);
    let options = SessionOptions {
        focal_px: Some(scene.object.focal_px),
        initial: Some((start, scene.object.focal_px)),
        ..SessionOptions::default()
    };
    let mut s = Session::new(mesh, photo, options).expect("session");
    let det = s.run(|_| {}).expect("run");
    for d in &det.detections {
        eprintln!("  detection score {:.3} error {:.4}", d.score, err(&d.pose));
    }
    let top = det.detections.first().expect("a detection");
    let after = err(&top.pose);
    eprintln!(
        "Eq. 9: start {before:.4}, top detection {after:.4}; truth up {:.3}, camera height {:.3}",
        -truth.rotation[(1, 1)],
        -(truth.rotation.transpose() * truth.translation).y
    );
    assert!(before > 0.02, "the start must be off ({before})");
    // The start is always refined and verified; the answer reported first must be a correct pose
    // (0.019 measured; the start's own refinement ended at 0.026, or 0.087 with the scoring's
    // renders culled, before the answer became the best verified pose near the start).
    assert!(
        after < 0.03,
        "top detection from a nearby start: {before:.4} -> {after:.4}"
    );
    // ... and the best verified pose near the start: no other reported pose within the NMS's Eq. 9
    // bound of the start scores higher.
    let near = |p: &finepose::ModelToCamera| {
        finepose::geometry::pose_error::pose_error(&vertices, p, &start) < 0.1
    };
    assert!(near(&top.pose), "the answer is not near the start");
    for d in &det.detections[1..] {
        assert!(
            !near(&d.pose) || d.score <= top.score,
            "a detection near the start scores {:.3} above the answer's {:.3}",
            d.score,
            top.score
        );
    }
}

#[test]
fn stop_keeps_the_best_verified_so_far_and_before_that_changes_nothing() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let session = || {
        let photo = scene_photo(&scene);
        let options = SessionOptions {
            model_name: "lack.glb".into(),
            focal_px: Some(scene.object.focal_px),
            ..SessionOptions::default()
        };
        Session::new(mesh.clone(), photo, options).expect("session")
    };
    let full = {
        let mut s = session();
        s.run(|_| {}).expect("finished").clone()
    };
    assert!(!full.stopped, "a run to the end is not stopped");
    // Stop asked in every unit until something is verified: nothing changes before that.
    let mut s = session();
    let mut asked_before = 0;
    let stopped = loop {
        if let Some(r) = s.stop() {
            break r.clone();
        }
        asked_before += 1;
        let p = s.step(&mut Units(0)).expect("step");
        assert!(!p.finished, "the run ended before Stop could keep anything");
    };
    assert!(
        asked_before > 100,
        "Stop answered before the refinement ({asked_before} units)"
    );
    assert!(
        stopped.stopped && !stopped.detections.is_empty(),
        "{stopped:?}"
    );
    assert!(s.progress().finished, "a stopped session is finished");
    assert_eq!(s.result().map(|r| r.stopped), Some(true));
    // Stopped at the first verified detection: it is one the full run also verified, with a
    // calibrated confidence.
    let top = &stopped.detections[0];
    assert!(top.confidence.is_some_and(|c| (0.0..=1.0).contains(&c)));
    assert!(
        stopped.detections.len() <= full.detections.len(),
        "{} stopped, {} in full",
        stopped.detections.len(),
        full.detections.len()
    );
    // Stop asked and refused in every unit does not change the answer.
    let mut t = session();
    loop {
        let p = t.step(&mut Units(0)).expect("step");
        if p.finished {
            break;
        }
        if t.result().is_none() && t.best_so_far().is_none() {
            assert!(t.stop().is_none());
        }
    }
    assert_eq!(
        write_detections(t.result().expect("finished")).expect("writable"),
        write_detections(&full).expect("writable")
    );
}

#[test]
fn a_clear_answer_ends_the_refinement_early_and_an_unreachable_bar_changes_nothing() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let run = |stop_confidence: Option<f64>| {
        let options = SessionOptions {
            model_name: "lack.glb".into(),
            focal_px: Some(scene.object.focal_px),
            stop_confidence,
            stop_after: 2,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), scene_photo(&scene), options).expect("session");
        let mut refinement_units = 0usize;
        loop {
            let p = s.step(&mut Units(0)).expect("step");
            if p.stage == Stage::Refinement {
                refinement_units += 1;
            }
            if p.finished {
                break;
            }
        }
        (s.result().expect("finished").clone(), refinement_units)
    };
    let (full, full_units) = run(None);
    // A bar no confidence reaches: the same run, unit for unit.
    let (never, never_units) = run(Some(1.5));
    assert_eq!(never_units, full_units);
    assert_eq!(
        write_detections(&never).expect("writable"),
        write_detections(&full).expect("writable")
    );
    // This scene's top is found with confidence (else the test would not test the stop).
    let sym = finepose::eval::symmetry::detect_symmetry(&mesh);
    let err = |p: &finepose::ModelToCamera| {
        finepose::eval::symmetry::symmetric_pose_error(
            mesh.positions(),
            &sym,
            p,
            &scene.object.pose,
        )
    };
    let top = &full.detections[0];
    assert!(
        top.confidence.is_some_and(|c| c >= 0.5) && err(&top.pose) < 0.1,
        "the full run's top: {top:?}"
    );
    // With the bar at 0.5 the run ends after two refinements, most of the refinement skipped,
    // and reports a correct pose that clears the bar.
    let (early, early_units) = run(Some(0.5));
    eprintln!("refinement units: {full_units} in full, {early_units} with the early stop");
    assert!(
        early_units * 3 < full_units,
        "{early_units} refinement units with the stop, {full_units} without"
    );
    let first = early.detections.first().expect("a detection");
    assert!(first.confidence.is_some_and(|c| c >= 0.5), "{first:?}");
    assert!(err(&first.pose) < 0.1, "Eq. 9 {}", err(&first.pose));
    assert!(!early.stopped, "an answer that is clear is not a Stop");
}

/// The screening's probe (`screen_probe_at`): judged at iteration 2 against a bar no candidate
/// misses by a billion, every candidate runs on and the run is the one without a probe, unit for
/// unit; against a bar every candidate misses (a margin of minus a billion), every candidate
/// screened after the first `full_top` stops at its probe, so the screening takes fewer units, and
/// the run still finishes with its top right.
#[test]
fn the_screening_probe_stops_only_candidates_below_its_bar() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let run = |probe_at: u32, margin: f64| {
        let options = SessionOptions {
            model_name: "lack.glb".into(),
            focal_px: Some(scene.object.focal_px),
            screen_probe_at: probe_at,
            screen_probe_margin: margin,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), scene_photo(&scene), options).expect("session");
        let mut units = 0usize;
        loop {
            let p = s.step(&mut Units(0)).expect("step");
            units += 1;
            if p.finished {
                break;
            }
        }
        (s.result().expect("finished").clone(), units)
    };
    let (plain, plain_units) = run(0, 0.0);
    let (lenient, lenient_units) = run(2, 1e9);
    assert_eq!(lenient_units, plain_units);
    assert_eq!(
        write_detections(&lenient).expect("writable"),
        write_detections(&plain).expect("writable")
    );
    let (strict, strict_units) = run(2, -1e9);
    let cut = SessionOptions::default().score_top - SessionOptions::default().full_top;
    assert!(
        strict_units + 2 * cut <= plain_units,
        "{strict_units} units with every probe failing, {plain_units} without"
    );
    let sym = finepose::eval::symmetry::detect_symmetry(&mesh);
    let top = &strict.detections[0];
    let err = finepose::eval::symmetry::symmetric_pose_error(
        mesh.positions(),
        &sym,
        &top.pose,
        &scene.object.pose,
    );
    assert!(err < 0.1, "the strict run's top: Eq. 9 {err}");
}
