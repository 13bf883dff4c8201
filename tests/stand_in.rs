//! A heavy model gets a stand-in and is found as well as the light one: LACK with every triangle
//! split into 64 (5 888 triangles, the look unchanged) on the golden session's scene.
#![cfg(not(target_arch = "wasm32"))]

use finepose::eval::scenes::fixture::{catalog_scene, scene_photo};
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::geometry::Point3;
use finepose::model::mesh::Mesh;
use finepose::session::{Session, SessionOptions, Stage, Units};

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
        let options = SessionOptions {
            model_name: "lack.glb".into(),
            focal_px: Some(scene.object.focal_px),
            ..SessionOptions::default()
        };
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
