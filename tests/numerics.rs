//! Numerics on degenerate and extreme input (issue 11, "Determinism and numerics"): the renderer,
//! the outline and the preview camera never produce NaN or infinity for a focal length of 1e-9 or
//! 1e9 px, an object behind or around the camera, coincident vertices, or an overflowing slider; and
//! the same input gives bit-identical renders run after run.
#![cfg(not(target_arch = "wasm32"))] // native; tests/wasm.rs runs in Node
//!
//! Ground truth is computed another way where it exists: an object behind the camera covers no pixel;
//! a focal length of 1e-9 px shrinks any object below one pixel (at most one pixel covered); at 1e9
//! px a solid box whose centre is placed on the image centre fills the whole image.

use finepose::geometry::Point3;
use finepose::model::catalog::by_name;
use finepose::model::edges::MeshEdges;
use finepose::model::shapes::{PartsBuilder, cuboid};
use finepose::preview::{PreviewView, outline_flat, preview_camera, preview_view_of};
use finepose::render::{NO_FACE, Render, Renderer, fingerprint};
use finepose::{Camera, Intrinsics, Mesh, ModelToCamera};

fn view(focal: f64, distance: f64) -> PreviewView {
    PreviewView {
        azimuth: 30.0,
        elevation: 20.0,
        roll: 0.0,
        distance,
        focal,
        width: 96,
        height: 72,
        x: 48.0,
        y: 36.0,
    }
}

/// Every depth is a positive finite number where a face is drawn, infinity elsewhere; every face id
/// is a triangle of the mesh; every normal and outline coordinate is finite.
fn assert_clean(mesh: &Mesh, render: &Render, outline: &[f32], what: &str) {
    for (&d, &f) in render.depth.iter().zip(&render.face) {
        if f == NO_FACE {
            assert_eq!(
                d,
                f32::INFINITY,
                "{what}: depth {d} where nothing was drawn"
            );
        } else {
            assert!(d.is_finite() && d > 0.0, "{what}: depth {d} at face {f}");
            assert!((f as usize) < mesh.triangles().len(), "{what}: face {f}");
        }
    }
    assert!(
        render.normals().iter().flatten().all(|v| v.is_finite()),
        "{what}: a normal is not finite"
    );
    assert!(
        outline.iter().all(|v| v.is_finite()),
        "{what}: an outline coordinate is not finite"
    );
}

fn render_view(mesh: &Mesh, v: &PreviewView) -> (Render, Vec<f32>) {
    let cam = preview_camera(mesh, v).expect("valid sliders");
    assert!(
        cam.pose
            .translation
            .iter()
            .chain(cam.pose.rotation.iter())
            .all(|x| x.is_finite())
    );
    let edges = MeshEdges::new(mesh);
    let mut r = Renderer::new();
    let outline = outline_flat(mesh, &edges, &mut r, &cam);
    (r.into_render(), outline)
}

#[test]
fn focal_lengths_of_1e_minus_9_and_1e9_give_finite_renders_and_outlines() {
    let mesh = by_name("lack").unwrap().mesh;
    for focal in [1e-9, 1e-3, 1.0, 700.0, 1e6, 1e9] {
        let (render, outline) = render_view(&mesh, &view(focal, 3.0));
        assert_clean(&mesh, &render, &outline, &format!("focal {focal}"));
        if focal == 1e-9 {
            // 0.55 m at 3 m is 1.8e-10 px across: at most the one pixel under the centre.
            assert!(render.covered() <= 1, "{}", render.covered());
        }

        if focal == 700.0 {
            assert!(render.covered() > 100 && !outline.is_empty());
        }
    }
    // A solid box with its centre on the image centre, magnified 1e6 or 1e9 times: every pixel
    // (ground truth: the ray through any pixel hits the box near its centre).
    let mut b = PartsBuilder::new();
    b.part(
        "box",
        [cuboid(
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.4, 0.3, 0.5),
        )],
    );
    let cube = b.build().unwrap();
    for focal in [1e6, 1e9] {
        let (render, outline) = render_view(&cube, &view(focal, 3.0));
        assert_clean(&cube, &render, &outline, &format!("box at focal {focal}"));
        assert_eq!(render.covered(), 96 * 72, "focal {focal}");
        assert!(
            outline.is_empty(),
            "no edge is within the view at focal {focal}"
        );
    }
    // And the sliders read back from such cameras are finite.
    for focal in [1e-9, 1e9] {
        let cam = preview_camera(&mesh, &view(focal, 3.0)).unwrap();
        let v = preview_view_of(&mesh, &cam);
        assert!(
            [
                v.azimuth,
                v.elevation,
                v.roll,
                v.distance,
                v.focal,
                v.x,
                v.y
            ]
            .iter()
            .all(|x| x.is_finite()),
            "{v:?}"
        );
    }
}

#[test]
fn an_object_behind_or_around_the_camera_is_clipped_not_nan() {
    let mesh = by_name("billy").unwrap().mesh;
    // Behind: a negative distance puts the camera past the target, looking away from it.
    let (render, outline) = render_view(&mesh, &view(500.0, -3.0));
    assert_clean(&mesh, &render, &outline, "behind");
    assert_eq!(render.covered(), 0);
    assert!(outline.is_empty());
    // Explicitly behind: t = (0, 0, −5) with R = I.
    let cam = Camera {
        intrinsics: Intrinsics::new(500.0, 64, 48).unwrap(),
        pose: ModelToCamera::new(
            nalgebra::Matrix3::identity(),
            nalgebra::Vector3::new(0.0, 0.0, -5.0),
        )
        .unwrap(),
    };
    let mut r = Renderer::new();
    let outline = outline_flat(&mesh, &MeshEdges::new(&mesh), &mut r, &cam);
    assert_clean(&mesh, r.last(), &outline, "t.z = -5");
    assert_eq!(r.last().covered(), 0);
    // Around: the camera at the bookcase's centre (distance 0) and just off it, inside the box.
    for d in [0.0, 1e-12, 0.05] {
        let (render, outline) = render_view(&mesh, &view(500.0, d));
        assert_clean(&mesh, &render, &outline, &format!("inside, distance {d}"));
    }
    // The sliders read back from a camera sitting on the centre: finite (the centre has no
    // projection; it is put at the principal point).
    let cam = preview_camera(&mesh, &view(500.0, 0.0)).unwrap();
    let v = preview_view_of(&mesh, &cam);
    assert!(
        [v.azimuth, v.elevation, v.roll, v.distance, v.x, v.y]
            .iter()
            .all(|x| x.is_finite()),
        "{v:?}"
    );
    assert_eq!((v.x, v.y, v.distance), (48.0, 36.0, 0.0));
}

#[test]
fn overflowing_sliders_are_an_error_not_a_nan_pose() {
    let mesh = by_name("lack").unwrap().mesh;
    // Finite, but distance · (pixel offset) / focal overflows f64.
    let v = PreviewView {
        x: 1e300,
        ..view(1e-9, 1e300)
    };
    let e = preview_camera(&mesh, &v).unwrap_err();
    assert!(e.to_string().contains("NaN or infinite"), "{e}");
    // Straight up and straight down (the look-at "up" is degenerate there) and wild angles.
    for (el, az, roll) in [
        (90.0, 0.0, 0.0),
        (-90.0, 45.0, 0.0),
        (89.999999, 1e6, -720.0),
        (1e15, -1e15, 1e15),
    ] {
        let (render, outline) = render_view(
            &mesh,
            &PreviewView {
                elevation: el,
                azimuth: az,
                roll,
                ..view(300.0, 3.0)
            },
        );
        assert_clean(
            &mesh,
            &render,
            &outline,
            &format!("elevation {el} azimuth {az} roll {roll}"),
        );
    }
}

#[test]
fn coincident_vertices_and_degenerate_triangles_render_cleanly() {
    // A unit square (two triangles) plus: a triangle with all three corners on one point, one with
    // two coincident corners, a sliver on a line, and a duplicate of the first vertex.
    let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
    let positions = vec![
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(1., 1., 0.),
        p(0., 1., 0.),
        p(0.5, 0.5, 0.),
        p(0.0, 0.0, 0.0),
        p(2., 0., 0.),
    ];
    let triangles = vec![
        [0, 1, 2],
        [0, 2, 3],
        [4, 4, 4],
        [1, 5, 0],
        [0, 1, 6],
        [5, 2, 3],
    ];
    let mesh = Mesh::new(positions, triangles, vec![], vec![]).expect("a mesh with some area");
    let edges = MeshEdges::new(&mesh);
    for (el, az) in [(0.0, 0.0), (30.0, 20.0), (89.0, 0.0), (0.0, 90.0)] {
        let v = PreviewView {
            elevation: el,
            azimuth: az,
            ..view(200.0, 2.0)
        };
        let cam = preview_camera(&mesh, &v).unwrap();
        let mut r = Renderer::new();
        let outline = outline_flat(&mesh, &edges, &mut r, &cam);
        assert_clean(
            &mesh,
            r.last(),
            &outline,
            &format!("degenerate mesh at {el}/{az}"),
        );
        // Degenerate triangles cover nothing: every covered pixel is one of the square's two.
        assert!(
            r.last()
                .face
                .iter()
                .all(|&f| f == NO_FACE || f <= 1 || f == 5),
            "{el}/{az}"
        );
    }
    // Seen exactly edge-on, the square has no area on screen.
    let v = PreviewView {
        elevation: 0.0,
        azimuth: 90.0,
        ..view(200.0, 2.0)
    };
    let (render, outline) = render_view(&mesh, &v);
    assert_clean(&mesh, &render, &outline, "edge-on");
}

#[test]
fn huge_translations_from_the_facade_are_clipped_not_nan() {
    // The facade accepts any finite pose: 1e300 m away, sideways or along the axis.
    let mesh = by_name("micke").unwrap().mesh;
    let edges = MeshEdges::new(&mesh);
    for t in [
        [1e300, 0.0, 1.0],
        [0.0, 0.0, 1e300],
        [1e150, -1e150, 1e150],
        [0.0, 0.0, 1e-300],
    ] {
        for focal in [1e-9, 700.0, 1e9] {
            let pose = ModelToCamera::new(
                nalgebra::Matrix3::identity(),
                nalgebra::Vector3::new(t[0], t[1], t[2]),
            )
            .unwrap();
            let cam = Camera {
                intrinsics: Intrinsics::new(focal, 64, 48).unwrap(),
                pose,
            };
            let mut r = Renderer::new();
            let outline = outline_flat(&mesh, &edges, &mut r, &cam);
            assert_clean(
                &mesh,
                r.last(),
                &outline,
                &format!("t = {t:?}, focal {focal}"),
            );
        }
    }
}

#[test]
fn renders_are_bit_identical_run_after_run() {
    let mesh = by_name("kallax").unwrap().mesh;
    let cam = preview_camera(
        &mesh,
        &PreviewView {
            azimuth: -35.0,
            ..view(400.0, 3.5)
        },
    )
    .unwrap();
    let (mut a, mut b) = (Renderer::new(), Renderer::new());
    let first = fingerprint(a.render(&mesh, &cam));
    // A render of something else in between must not leak into the next one (buffers are reused).
    a.render(&by_name("lack").unwrap().mesh, &cam);
    assert_eq!(fingerprint(a.render(&mesh, &cam)), first);
    assert_eq!(fingerprint(b.render(&mesh, &cam)), first);
    let edges = MeshEdges::new(&mesh);
    assert_eq!(
        outline_flat(&mesh, &edges, &mut a, &cam),
        outline_flat(&mesh, &edges, &mut b, &cam)
    );
}
