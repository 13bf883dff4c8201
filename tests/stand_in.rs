//! A heavy model gets a stand-in and is found as well as the light one: LACK with every triangle
//! split into 64 (5 888 triangles, the look unchanged) on the golden session's scene.
#![cfg(not(target_arch = "wasm32"))]

use finepose::eval::scenes::fixture::{catalog_scene, scene_photo};
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::geometry::Point3;
use finepose::model::mesh::Mesh;
use finepose::session::{Session, SessionOptions, Stage, Units};

/// The session options of the test scene: LACK, its focal length given.
fn lack_options(focal_px: f64) -> SessionOptions {
    SessionOptions {
        model_name: "lack.glb".into(),
        focal_px: Some(focal_px),
        ..SessionOptions::default()
    }
}

/// `mesh` with each triangle split into four at its edges' midpoints, `levels` times (flat: the
/// surface is unchanged; vertices repeated per triangle, as flat-shaded exports write them).
fn subdivided(mesh: &Mesh, levels: u32) -> Mesh {
    let mut tris: Vec<([Point3; 3], u32)> = (0..mesh.triangles().len())
        .map(|t| (mesh.triangle(t), mesh.triangle_parts()[t]))
        .collect();
    for _ in 0..levels {
        tris = tris
            .into_iter()
            .flat_map(|([a, b, c], p)| {
                let mid = |u: Point3, v: Point3| Point3::from((u.coords + v.coords) * 0.5);
                let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]].map(|t| (t, p))
            })
            .collect();
    }
    let positions = tris.iter().flat_map(|(t, _)| *t).collect();
    let triangles = (0..tris.len() as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    let parts = tris.iter().map(|(_, p)| *p).collect();
    Mesh::new(positions, triangles, parts, mesh.part_names().to_vec()).expect("valid")
}

#[test]
fn a_subdivided_model_is_rendered_through_a_stand_in_and_found_at_the_same_pose() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let heavy = subdivided(&mesh, 3);
    assert_eq!(heavy.triangles().len(), 64 * mesh.triangles().len());
    let run = |m: Mesh| {
        let photo = scene_photo(&scene);
        let options = lack_options(scene.object.focal_px);
        let mut s = Session::new(m, photo, options).expect("session");
        s.run(|_| {}).expect("finished");
        let top = s.result().expect("result").detections[0].pose;
        (top, s.stand_in().map(|(n, c)| (n, c.clone())))
    };
    let (light_top, light_stand_in) = run(mesh.clone());
    assert!(light_stand_in.is_none(), "92 triangles render as they are");
    let (heavy_top, stand_in) = run(heavy.clone());
    let (triangles, check) = stand_in.expect("a stand-in for 5 888 triangles");
    assert!(
        triangles <= 2 * mesh.triangles().len(),
        "the flat splits simplify away: {triangles} triangles ({check:?})"
    );
    assert!(check.passes(), "{check:?}");
    let truth = &scene.object.pose;
    let symmetry = detect_symmetry(&mesh);
    let error = |a, b| symmetric_pose_error(mesh.positions(), &symmetry, a, b);
    let e_light = error(&light_top, truth);
    let e_heavy = error(&heavy_top, truth);
    assert!(
        e_light < 0.1,
        "the light model's top is right (Eq. 9 {e_light})"
    );
    assert!(
        e_heavy < 0.1,
        "the heavy model's top is right too (Eq. 9 {e_heavy})"
    );
    assert!(
        error(&heavy_top, &light_top) < 0.05,
        "and at about the same pose (light {e_light}, heavy {e_heavy})"
    );
}

#[test]
fn without_the_stand_in_option_a_heavy_model_is_rendered_as_it_is() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let heavy = subdivided(&mesh, 3);
    let after_model_stage = |stand_in: bool| {
        let options = SessionOptions {
            focal_px: Some(scene.object.focal_px),
            stand_in,
            ..SessionOptions::default()
        };
        let mut s = Session::new(heavy.clone(), scene_photo(&scene), options).expect("session");
        while s.stage() <= Stage::Model {
            s.step(&mut Units(0)).expect("step");
        }
        s.stand_in().map(|(n, _)| n)
    };
    assert!(after_model_stage(true).is_some_and(|n| n < heavy.triangles().len()));
    assert_eq!(after_model_stage(false), None);
}

/// A heavy model's first answer is verified on the model itself during the screening, which renders
/// the stand-in: it scores as the model's verification of its pose does, and the finished run
/// reports what a run without a first answer reports.
#[test]
fn a_heavy_models_first_answer_is_the_models_own() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let heavy = subdivided(&mesh, 3);
    let session = |early_after: usize| {
        let options = SessionOptions {
            early_after,
            ..lack_options(scene.object.focal_px)
        };
        Session::new(heavy.clone(), scene_photo(&scene), options).expect("session")
    };
    let mut s = session(finepose::session::EARLY_AFTER);
    while s.early_answer().is_none() && s.stage() != Stage::Done {
        s.step(&mut Units(1)).expect("step");
    }
    assert_eq!(s.stage(), Stage::Scoring, "during the screening");
    assert!(s.stand_in().is_some(), "the screening renders a stand-in");
    let early = s.early_answer().expect("a first answer").clone();
    let symmetry = detect_symmetry(&mesh);
    let error = symmetric_pose_error(
        mesh.positions(),
        &symmetry,
        &early.proposal.pose,
        &scene.object.pose,
    );
    assert!(error < 0.1, "the first answer is right (Eq. 9 {error})");
    let with = s.run(|_| {}).expect("run").clone();
    // Scored again at the end, on the model, the first answer's pose gets its score.
    let again = s
        .score_pose(early.proposal.pose, early.proposal.focal_px)
        .expect("scored");
    assert!(
        (again.candidate.score - early.score).abs() < 1e-9,
        "G(P)'s SVM score on the model: {} then {}",
        early.score,
        again.candidate.score
    );
    let mut plain = session(0);
    let without = plain.run(|_| {}).expect("run").clone();
    assert_eq!(with.detections, without.detections);
}

/// A heavy model is refined on its stand-in and verified on itself: the reported top's terms are
/// those the model's own render gives at its pose (`score_pose` of a session that renders the
/// model everywhere), not the stand-in's.
#[test]
fn a_heavy_models_detections_are_verified_on_the_model() {
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let heavy = subdivided(&mesh, 3);
    let finished = |stand_in: bool| {
        let options = SessionOptions {
            stand_in,
            ..lack_options(scene.object.focal_px)
        };
        let mut s = Session::new(heavy.clone(), scene_photo(&scene), options).expect("session");
        s.run(|_| {}).expect("finished");
        s
    };
    let s = finished(true);
    assert!(s.stand_in().is_some(), "a stand-in");
    let top = s.reported(0).expect("a detection").clone();
    assert!(top.refined, "the top is a verified refinement");
    let x = s.verification_features(&top).expect("features");
    let mut model = finished(false);
    assert!(model.stand_in().is_none());
    let at = model
        .score_pose(top.proposal.pose, top.proposal.focal_px)
        .expect("scored");
    // Every term but the inliers' (counted at the pose there, by RANSAC here).
    for (i, (a, b)) in at.features.iter().zip(&x).enumerate() {
        if i != 11 && i != 12 {
            assert_eq!(a, b, "term {i}: {a} on the model, {b} in the detection");
        }
    }
}
