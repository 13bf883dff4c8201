//! Rasterizer tests against ground truth computed another way: analytic projected areas, ray–triangle
//! intersection, the half-plane a floor covers, exact ROI crops, golden images.
//!
//! `REGENERATE=1 cargo test --test render` rewrites tests/data/truth/render_*.png.
//!
//! Length: one test per rasteriser property, each with its own ground truth.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::geometry::{Point2, Point3, Vector3, exp_so3};
use finepose::model::edges::MeshEdges;
use finepose::render::{
    EdgeOptions, OutlineKind, RenderOptions, RenderedEdges, Renderer, outline_segments, render,
};
use finepose::rng::Pcg32;
use finepose::{Camera, Intrinsics, Mesh, ModelToCamera, Orbit};

/// Box faces as corner quads (corner i has x = bit 0, y = bit 1, z = bit 2), counter-clockwise outside.
const QUADS: [[usize; 4]; 6] = [
    [0, 2, 3, 1],
    [4, 5, 7, 6],
    [0, 4, 6, 2],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
];

fn corners(min: [f64; 3], max: [f64; 3]) -> Vec<Point3> {
    (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { min[0] } else { max[0] },
                if i & 2 == 0 { min[1] } else { max[1] },
                if i & 4 == 0 { min[2] } else { max[2] },
            )
        })
        .collect()
}

/// A box with shared corners (8 vertices, 12 triangles).
fn box_mesh(min: [f64; 3], max: [f64; 3]) -> Mesh {
    let tris = QUADS
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]].map(|t| t.map(|i| i as u32)))
        .collect();
    Mesh::new(corners(min, max), tris, vec![], vec![]).unwrap()
}

/// The same box with 4 vertices per face (as exporters write flat-shaded boxes), some faces wound
/// the wrong way.
fn split_box_mesh(min: [f64; 3], max: [f64; 3], flip_some: bool) -> Mesh {
    let c = corners(min, max);
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    for (f, q) in QUADS.iter().enumerate() {
        let b = pos.len() as u32;
        pos.extend(q.iter().map(|&i| c[i]));
        let (t0, t1) = ([b, b + 1, b + 2], [b, b + 2, b + 3]);
        if flip_some && f % 2 == 1 {
            tris.push([t0[0], t0[2], t0[1]]);
            tris.push([t1[0], t1[2], t1[1]]);
        } else {
            tris.push(t0);
            tris.push(t1);
        }
    }
    Mesh::new(pos, tris, vec![], vec![]).unwrap()
}

fn camera(focal: f64, w: u32, h: u32, pose: ModelToCamera) -> Camera {
    Camera {
        intrinsics: Intrinsics::new(focal, w, h).unwrap(),
        pose,
    }
}

fn orbit(e: f64, a: f64, r: f64, d: f64, target: [f64; 3]) -> ModelToCamera {
    ModelToCamera::look_at(&Orbit {
        elevation_deg: e,
        azimuth_deg: a,
        roll_deg: r,
        distance_m: d,
        target: Point3::new(target[0], target[1], target[2]),
    })
}

/// Area of the convex hull of points (monotone chain + shoelace).
fn hull_area(mut p: Vec<[f64; 2]>) -> f64 {
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    let n = h.len();
    (0..n)
        .map(|i| h[i][0] * h[(i + 1) % n][1] - h[(i + 1) % n][0] * h[i][1])
        .sum::<f64>()
        .abs()
        * 0.5
}

#[test]
fn box_mask_area_matches_the_projected_polygon() {
    let (min, max) = ([-0.275, 0.0, -0.275], [0.275, 0.45, 0.275]);
    let mesh = box_mesh(min, max);
    for (i, (e, a, r, d)) in [
        (20.0, 30.0, 0.0, 2.0),
        (45.0, -120.0, 10.0, 1.5),
        (5.0, 80.0, -20.0, 1.2),
        (70.0, 10.0, 3.0, 1.8),
    ]
    .into_iter()
    .enumerate()
    {
        let cam = camera(700.0, 640, 480, orbit(e, a, r, d, [0.0, 0.2, 0.0]));
        let m = render(&mesh, &cam).mask();
        let pts = corners(min, max)
            .iter()
            .map(|c| cam.project(c).unwrap())
            .map(|p| [p.x, p.y])
            .collect();
        let want = hull_area(pts);
        let got = m.area() as f64;
        assert!(
            want > 5_000.0,
            "pose {i}: the box should be large on screen ({want})"
        );
        assert!(
            (got - want).abs() / want < 0.005,
            "pose {i}: mask {got} px vs analytic {want:.1} px"
        );
        // The bbox of the mask is the bbox of the polygon to within a pixel.
        let [x0, y0, x1, y1] = m.bbox().unwrap();
        let us: Vec<f64> = corners(min, max)
            .iter()
            .map(|c| cam.project(c).unwrap().x)
            .collect();
        let umin = us.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!((x0 as f64 - umin).abs() <= 1.0, "{x0} vs {umin}");
        assert!(x1 > x0 && y1 > y0);
    }
}

/// Möller–Trumbore: the ray parameter s of origin + s·dir hitting triangle [a, b, c].
fn ray_hit(dir: &Vector3, [a, b, c]: [Point3; 3]) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-15 {
        return None;
    }
    let t = -a.coords; // origin (0,0,0) − a
    let u = t.dot(&p) / det;
    let q = t.cross(&e1);
    let v = dir.dot(&q) / det;
    let s = e2.dot(&q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && s > 0.0).then_some(s)
}

#[test]
fn depth_is_the_ray_plane_intersection_and_coverage_matches_ray_casting() {
    let mesh = box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25]);
    let cam = camera(
        500.0,
        320,
        240,
        orbit(25.0, 35.0, 5.0, 1.6, [0.0, 0.25, 0.0]),
    );
    let r = render(&mesh, &cam);
    let tris: Vec<[Point3; 3]> = (0..mesh.triangles().len())
        .map(|t| mesh.triangle(t).map(|p| cam.pose.apply(&p)))
        .collect();
    let (mut checked, mut disagree) = (0, 0);
    for y in 0..240 {
        for x in 0..320 {
            let dir = cam.intrinsics.ray(&Intrinsics::pixel_centre(x, y));
            let hit = tris
                .iter()
                .filter_map(|t| ray_hit(&dir, *t))
                .fold(f64::INFINITY, f64::min);
            match (r.depth_at(x, y), hit.is_finite()) {
                (Some(z), true) => {
                    // The visible triangle's own plane, intersected with the ray, gives the depth.
                    let [a, b, c] = tris[r.face_at(x, y).unwrap() as usize];
                    let n = (b - a).cross(&(c - a));
                    let zp = n.dot(&a.coords) / n.dot(&dir);
                    assert!(
                        ((z as f64) - zp).abs() / zp < 1e-6,
                        "({x},{y}): {z} vs {zp}"
                    );
                    // And so does ray casting (the ray has z = 1 per unit s, so s is the depth), except
                    // where the pixel centre is within the 1/256 px vertex snap of a crease, so that
                    // the neighbouring face's plane is used a hair beyond its edge.
                    if ((z as f64) - hit).abs() / hit < 1e-6 {
                        checked += 1;
                    } else {
                        assert!(
                            ((z as f64) - hit).abs() / hit < 1e-4,
                            "({x},{y}): {z} vs {hit}"
                        );
                        disagree += 1;
                    }
                }
                (None, false) => {}
                _ => disagree += 1,
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
    // Ray casting and rasterization may only disagree where a pixel centre is within 1/256 px of the
    // silhouette (vertex snapping): a handful of pixels.
    assert!(disagree <= 8, "{disagree} pixels disagree");
    assert!(
        r.depth
            .iter()
            .zip(&r.face)
            .all(|(d, &f)| (f == u32::MAX) == d.is_infinite())
    );
}

#[test]
fn a_floor_passing_behind_the_camera_is_clipped_not_dropped() {
    // Camera frame = model frame. A 200 m floor at y = +1 (1 m below the camera, y down) from z = −100
    // to z = 100: every triangle crosses the near plane.
    let pos = vec![
        Point3::new(-100.0, 1.0, -100.0),
        Point3::new(100.0, 1.0, -100.0),
        Point3::new(100.0, 1.0, 100.0),
        Point3::new(-100.0, 1.0, 100.0),
    ];
    let mesh = Mesh::new(pos, vec![[0, 1, 2], [0, 2, 3]], vec![], vec![]).unwrap();
    let (f, w, h) = (400.0, 320, 240);
    let cam = camera(f, w, h, ModelToCamera::identity());
    let r = render(&mesh, &cam);
    let mut wrong = 0;
    for y in 0..h {
        for x in 0..w {
            // Ground truth: the ray through the pixel centre meets y = 1 at s = 1/ry, inside the quad
            // when z = s ≤ 100 and |x| = s·|rx| ≤ 100.
            let ray = cam.intrinsics.ray(&Intrinsics::pixel_centre(x, y));
            let hit = ray.y > 0.0 && 1.0 / ray.y <= 100.0 && (ray.x / ray.y).abs() <= 100.0;
            let near_boundary = ray.y > 0.0 && ((1.0 / ray.y - 100.0).abs() < 0.05 * 100.0 * 0.02);
            if hit != r.face_at(x, y).is_some() && !near_boundary {
                wrong += 1;
            }
            if hit {
                let want = 1.0 / ray.y;
                let z = r.depth_at(x, y).map(f64::from).unwrap_or(f64::NAN);
                assert!(
                    near_boundary || (z - want).abs() / want < 1e-6,
                    "({x},{y}) {z} vs {want}"
                );
            }
        }
    }
    assert_eq!(wrong, 0);
    // The floor fills the lower half below the horizon row of z = 100: v > 120 + 400/100 = 124.
    let m = r.mask();
    assert_eq!(m.bbox(), Some([0, 124, w, h]));
    assert_eq!(m.area(), (w * (h - 124)) as usize);

    // Tilted and rolled, the floor still covers exactly a half-plane (the far edge off-screen).
    let pose = ModelToCamera::new(exp_so3(&Vector3::new(0.2, 0.0, 0.3)), Vector3::zeros()).unwrap();
    let cam2 = camera(f, w, h, pose);
    let r2 = render(&mesh, &cam2);
    // Plane y = 1 in the model frame is n·X_cam = 1 with n = R·(0,1,0) in the camera frame.
    let n = pose.rotation * Vector3::y();
    let mut bad = 0;
    for y in 0..h {
        for x in 0..w {
            let ray = cam2.intrinsics.ray(&Intrinsics::pixel_centre(x, y));
            let s = 1.0 / n.dot(&ray);
            let p = pose.unapply(&Point3::from(ray * s));
            let hit = s > 0.0 && p.x.abs() <= 100.0 && p.z.abs() <= 100.0;
            let margin = (n.dot(&ray)).abs() < 2e-3; // pixel centres grazing the horizon
            if hit != r2.face_at(x, y).is_some() && !margin {
                bad += 1;
            }
        }
    }
    assert_eq!(bad, 0);
    let covered = r2.covered();
    assert!(
        covered > 10_000 && covered < (w * h) as usize - 10_000,
        "{covered}"
    );
}

#[test]
fn a_region_of_interest_is_an_exact_crop() {
    let mesh = box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25]);
    let cam = camera(
        600.0,
        320,
        240,
        orbit(30.0, -40.0, 0.0, 1.5, [0.0, 0.25, 0.0]),
    );
    let full = render(&mesh, &cam);
    let mut rr = Renderer::new();
    let roi = [70, 40, 250, 201];
    let part = rr
        .render_with(&mesh, &cam, &RenderOptions::default().roi(roi))
        .clone();
    assert_eq!((part.origin, part.width, part.height), ([70, 40], 180, 161));
    for y in 0..part.height {
        for x in 0..part.width {
            let (i, j) = (
                y as usize * 180 + x as usize,
                (y + 40) as usize * 320 + (x + 70) as usize,
            );
            assert_eq!(part.face[i], full.face[j]);
            assert_eq!(part.depth[i].to_bits(), full.depth[j].to_bits());
        }
    }
    assert_eq!(
        part.image_bbox(),
        full.image_bbox()
            .map(|[a, b, c, d]| [a.max(70), b.max(40), c.min(250), d.min(201)])
    );
    // An ROI off the image gives an empty render, not a panic.
    let empty = rr.render_with(
        &mesh,
        &cam,
        &RenderOptions::default().roi([400, 300, 500, 400]),
    );
    assert_eq!((empty.width, empty.height, empty.covered()), (0, 0, 0));
}

#[test]
fn the_renderer_reuses_buffers_and_repeats_itself_exactly() {
    let big = box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25]);
    let small = box_mesh([-0.1, 0.0, -0.1], [0.1, 0.1, 0.1]);
    let cam = camera(
        600.0,
        200,
        150,
        orbit(30.0, 20.0, 0.0, 1.5, [0.0, 0.25, 0.0]),
    );
    let cam2 = camera(
        300.0,
        120,
        90,
        orbit(10.0, 200.0, 0.0, 1.0, [0.0, 0.05, 0.0]),
    );
    let fresh = render(&big, &cam);
    let mut rr = Renderer::new();
    rr.render(&small, &cam2);
    rr.render(&big, &cam2);
    assert_eq!(rr.render(&big, &cam), &fresh);
    assert_eq!(rr.render(&small, &cam2), &render(&small, &cam2));
}

#[test]
fn wrong_winding_renders_the_same_surface() {
    let cam = camera(
        600.0,
        200,
        150,
        orbit(30.0, 20.0, 0.0, 1.5, [0.0, 0.25, 0.0]),
    );
    let good = render(
        &split_box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25], false),
        &cam,
    );
    let bad = render(
        &split_box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25], true),
        &cam,
    );
    assert_eq!(good.mask(), bad.mask());
    for (a, b) in good.depth.iter().zip(&bad.depth) {
        assert!(a == b || (a - b).abs() <= 1e-6 * a, "{a} vs {b}");
    }
    // Normals face the camera either way.
    let (na, nb) = (good.normals(), bad.normals());
    for (a, b) in na.iter().zip(&nb) {
        assert!(
            (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6 && (a[2] - b[2]).abs() < 1e-6
        );
        assert!(a == &[0.0; 3] || a[2] < 0.0);
    }
    // The edge maps agree too (creases come from camera-facing normals).
    assert_eq!(
        good.edge_map(&EdgeOptions::default()),
        bad.edge_map(&EdgeOptions::default())
    );
}

#[test]
fn normals_are_the_rotated_face_normals() {
    let mesh = box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25]);
    let cam = camera(
        600.0,
        200,
        150,
        orbit(30.0, 20.0, 0.0, 1.5, [0.0, 0.25, 0.0]),
    );
    let r = render(&mesh, &cam);
    let normals = r.normals();
    let mut seen = 0;
    for (i, &f) in r.face.iter().enumerate() {
        if f == u32::MAX {
            assert_eq!(normals[i], [0.0; 3]);
            continue;
        }
        let n = cam
            .pose
            .apply_vector(&mesh.triangle_normal(f as usize))
            .normalize();
        let got = Vector3::new(
            normals[i][0] as f64,
            normals[i][1] as f64,
            normals[i][2] as f64,
        );
        assert!((got - n).norm() < 1e-6, "{got:?} vs {n:?}");
        seen += 1;
    }
    assert!(seen > 1000);
}

#[test]
fn the_box_edge_map_has_its_silhouette_and_creases() {
    let mesh = box_mesh([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25]);
    let cam = camera(
        600.0,
        320,
        240,
        orbit(30.0, 35.0, 0.0, 1.5, [0.0, 0.25, 0.0]),
    );
    let r = render(&mesh, &cam);
    let e = r.edge_map(&EdgeOptions::default());
    let m = r.mask();
    // Silhouette pixels: exactly the covered pixels with an empty 4-neighbour.
    for y in 0..240u32 {
        for x in 0..320u32 {
            let border = m.get(x, y)
                && [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(dx, dy)| {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        nx >= 0 && ny >= 0 && nx < 320 && ny < 240 && !m.get(nx as u32, ny as u32)
                    });
            let i = (y * 320 + x) as usize;
            assert_eq!(
                border,
                e.data[i] & RenderedEdges::SILHOUETTE != 0,
                "({x},{y})"
            );
        }
    }
    // Creases: the three visible internal box edges, about as many pixels as their projected length
    // (a 1-px line of length L has between L/√2 and L pixels marked), and none from the two-triangle
    // splits of the faces (which are flat).
    let crease = e
        .data
        .iter()
        .filter(|&&v| v & RenderedEdges::CREASE != 0)
        .count() as f64;
    let edges = MeshEdges::new(&mesh);
    let segs = outline_segments(&mesh, &edges, &r, 30.0);
    let crease_len: f64 = segs
        .iter()
        .filter(|s| s.kind == OutlineKind::Crease)
        .map(|s| s.length())
        .sum();
    assert!(
        crease > 0.6 * crease_len && crease < 1.1 * crease_len,
        "{crease} px vs {crease_len} px"
    );
    assert_eq!(
        e.data
            .iter()
            .filter(|&&v| v & RenderedEdges::DEPTH != 0)
            .count(),
        0,
        "a convex box has no depth discontinuity"
    );
    // With a 100° crease angle there are no creases at all.
    assert_eq!(
        r.edge_map(&EdgeOptions::default().crease_deg(100.0))
            .data
            .iter()
            .filter(|&&v| v & RenderedEdges::CREASE != 0)
            .count(),
        0
    );
}

#[test]
fn a_box_in_front_of_a_wall_gives_a_depth_discontinuity() {
    // Two boxes: a small one 0.5 m in front of a big one, seen face on.
    let a = box_mesh([-0.1, -0.1, -0.1], [0.1, 0.1, 0.1]);
    let b = box_mesh([-1.0, -1.0, -1.2], [1.0, 1.0, -1.0]);
    let mut pos = a.positions().to_vec();
    pos.extend_from_slice(b.positions());
    let mut tris = a.triangles().to_vec();
    tris.extend(b.triangles().iter().map(|t| t.map(|i| i + 8)));
    let parts = [vec![0; 12], vec![1; 12]].concat();
    let mesh = Mesh::new(pos, tris, parts, vec!["small".into(), "wall".into()]).unwrap();
    let cam = camera(400.0, 200, 200, orbit(0.0, 0.0, 0.0, 2.0, [0.0, 0.0, 0.0]));
    let r = render(&mesh, &cam);
    assert_eq!(r.part_at(&mesh, 100, 100), Some(0));
    assert_eq!(r.part_at(&mesh, 100, 30), Some(1));
    let e = r.edge_map(&EdgeOptions::default());
    // The small box's front face spans u ∈ 100 ± 400·0.1/1.9 = [78.9, 121.1]: its outline pixels are
    // depth edges on the small box's side, never on the wall.
    let depth_px: Vec<[u32; 2]> = e
        .pixels()
        .into_iter()
        .filter(|p| e.data[(p[1] * 200 + p[0]) as usize] & RenderedEdges::DEPTH != 0)
        .collect();
    assert!(depth_px.len() > 100, "{}", depth_px.len());
    for [x, y] in depth_px {
        assert_eq!(r.part_at(&mesh, x, y), Some(0), "({x},{y})");
        assert!((78..=121).contains(&x) && (78..=121).contains(&y));
    }
}

#[test]
fn outline_segments_trace_the_visible_box_edges_only() {
    let (min, max) = ([-0.3, 0.0, -0.2], [0.3, 0.5, 0.25]);
    for mesh in [
        box_mesh(min, max),
        split_box_mesh(min, max, false),
        split_box_mesh(min, max, true),
    ] {
        let edges = MeshEdges::new(&mesh);
        assert_eq!(
            edges.edges.len(),
            18,
            "12 box edges and 6 face diagonals after welding"
        );
        assert_eq!(edges.boundary().count(), 0);
        assert_eq!(edges.creases(30.0).count(), 12);
        assert!(
            edges
                .creases(30.0)
                .all(|e| (e.angle_deg - 90.0).abs() < 1e-9)
        );
        let cam = camera(
            300.0,
            320,
            240,
            orbit(30.0, 35.0, 0.0, 2.0, [0.0, 0.25, 0.0]),
        );
        let r = render(&mesh, &cam);
        assert_eq!(
            r.mask()
                .bbox()
                .map(|b| b[0] > 0 && b[1] > 0 && b[2] < 320 && b[3] < 240),
            Some(true),
            "the box must be in view"
        );
        let segs = outline_segments(&mesh, &edges, &r, 30.0);
        // Ground truth: a box edge is visible iff one of its two faces faces the camera.
        let c = corners(min, max);
        let eye = cam.pose.camera_centre();
        let face_normal = |q: &[usize; 4]| (c[q[1]] - c[q[0]]).cross(&(c[q[2]] - c[q[0]]));
        let mut visible: Vec<(Point2, Point2, bool)> = Vec::new();
        for i in 0..8usize {
            for bit in [1usize, 2, 4] {
                let j = i | bit;
                if j == i {
                    continue;
                }
                let fronts: Vec<bool> = QUADS
                    .iter()
                    .filter(|q| q.contains(&i) && q.contains(&j))
                    .map(|q| face_normal(q).dot(&(c[q[0]] - eye)) < 0.0)
                    .collect();
                assert_eq!(fronts.len(), 2);
                if fronts[0] || fronts[1] {
                    visible.push((
                        cam.project(&c[i]).unwrap(),
                        cam.project(&c[j]).unwrap(),
                        fronts[0] != fronts[1],
                    ));
                }
            }
        }
        assert_eq!(visible.len(), 9);
        let dist = |p: [f64; 2], (a, b, _): &(Point2, Point2, bool)| {
            let (ab, ap) = (b - a, Point2::new(p[0], p[1]) - a);
            let s = (ap.dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            (ap - ab * s).norm()
        };
        for s in &segs {
            let mid = [(s.a[0] + s.b[0]) * 0.5, (s.a[1] + s.b[1]) * 0.5];
            let (k, d) = visible
                .iter()
                .enumerate()
                .map(|(k, v)| (k, dist(mid, v)))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            assert!(
                d < 0.5 && dist(s.a, &visible[k]) < 0.5 && dist(s.b, &visible[k]) < 0.5,
                "{s:?} is off every visible edge"
            );
            assert_eq!(s.kind == OutlineKind::Silhouette, visible[k].2, "{s:?}");
        }
        let want: f64 = visible.iter().map(|(a, b, _)| (b - a).norm()).sum();
        let got: f64 = segs.iter().map(|s| s.length()).sum();
        assert!(
            (got - want).abs() < 0.02 * want,
            "outline length {got} vs {want}"
        );
        assert_eq!(
            segs.iter()
                .filter(|s| s.kind == OutlineKind::Silhouette)
                .count(),
            6
        );
    }
}

/// A small two-part table: a top and four legs.
fn table() -> Mesh {
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    let mut parts = Vec::new();
    let mut add = |min: [f64; 3], max: [f64; 3], part: u32| {
        let b = box_mesh(min, max);
        let o = pos.len() as u32;
        pos.extend_from_slice(b.positions());
        tris.extend(b.triangles().iter().map(|t| t.map(|i| i + o)));
        parts.extend(std::iter::repeat_n(part, 12));
    };
    add([-0.275, 0.40, -0.275], [0.275, 0.45, 0.275], 0);
    for (x, z) in [
        (-0.275, -0.275),
        (0.225, -0.275),
        (-0.275, 0.225),
        (0.225, 0.225),
    ] {
        add([x, 0.0, z], [x + 0.05, 0.40, z + 0.05], 1);
    }
    Mesh::new(pos, tris, parts, vec!["top".into(), "legs".into()]).unwrap()
}

fn golden(name: &str, img: &image::DynamicImage) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/truth")
        .join(name);
    if std::env::var_os("REGENERATE").is_some() {
        img.save(&path).unwrap();
        return;
    }
    let want = image::open(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with REGENERATE=1 to create it)",
            path.display()
        )
    });
    assert_eq!(
        want.to_rgb8().dimensions(),
        img.to_rgb8().dimensions(),
        "{name}"
    );
    assert!(
        want.to_rgb8() == img.to_rgb8(),
        "{name} differs from the golden image (REGENERATE=1 rewrites it)"
    );
}

#[test]
fn golden_images_of_a_small_table() {
    let mesh = table();
    let cam = camera(
        260.0,
        160,
        120,
        orbit(25.0, 30.0, 0.0, 1.6, [0.0, 0.22, 0.0]),
    );
    let r = render(&mesh, &cam);
    let e = r.edge_map(&EdgeOptions::default());
    let (w, h) = (r.width, r.height);
    let parts = image::RgbImage::from_fn(w, h, |x, y| {
        let i = (y * w + x) as usize;
        let base = match r.part_at(&mesh, x, y) {
            None => [0, 0, 0],
            Some(0) => [200, 120, 60],
            Some(_) => [60, 120, 200],
        };
        let f = e.data[i];
        if f & RenderedEdges::SILHOUETTE != 0 {
            image::Rgb([255, 255, 255])
        } else if f & RenderedEdges::DEPTH != 0 {
            image::Rgb([255, 0, 0])
        } else if f & RenderedEdges::CREASE != 0 {
            image::Rgb([255, 255, 0])
        } else {
            image::Rgb(base)
        }
    });
    let normals = r.normals();
    let nimg = image::RgbImage::from_fn(w, h, |x, y| {
        let n = normals[(y * w + x) as usize];
        if n == [0.0; 3] {
            image::Rgb([0, 0, 0])
        } else {
            image::Rgb(n.map(|c| ((1.0 - c) * 127.5).round() as u8))
        }
    });
    let zmin = r.depth.iter().cloned().fold(f32::INFINITY, f32::min);
    let dimg = image::GrayImage::from_fn(w, h, |x, y| {
        let z = r.depth[(y * w + x) as usize];
        if z.is_infinite() {
            image::Luma([0])
        } else {
            image::Luma([(255.0 - (z - zmin) * 400.0).clamp(16.0, 255.0) as u8])
        }
    });
    golden(
        "render_table_parts_edges.png",
        &image::DynamicImage::ImageRgb8(parts),
    );
    golden(
        "render_table_normals.png",
        &image::DynamicImage::ImageRgb8(nimg),
    );
    golden(
        "render_table_depth.png",
        &image::DynamicImage::ImageLuma8(dimg),
    );
}

#[test]
fn random_fans_cover_their_polygon_without_gaps() {
    // Many random convex polygons at z = 1 facing the camera, split into fans around a random inner
    // point: the union must equal the polygon rendered as one fan from another vertex (a different
    // split), pixel for pixel.
    let mut rng = Pcg32::new(7, 3);
    let cam = camera(100.0, 64, 64, ModelToCamera::identity());
    let (mut tried, mut done) = (0, 0);
    for _ in 0..400 {
        let n = 3 + rng.below(6) as usize;
        let (cx, cy, rad) = (
            rng.uniform(-0.2, 0.2),
            rng.uniform(-0.2, 0.2),
            rng.uniform(0.05, 0.4),
        );
        tried += 1;
        let mut angles: Vec<f64> = (0..n)
            .map(|_| rng.uniform(0.0, std::f64::consts::TAU))
            .collect();
        angles.sort_by(f64::total_cmp);
        // Coordinates on a grid of 1/200 m = half a pixel, so that pixel centres often fall on edges.
        let snap = |v: f64| (v * 200.0).round() / 200.0;
        let ring: Vec<Point3> = angles
            .iter()
            .map(|&a| {
                Point3::new(
                    snap(cx + rad * finepose::geometry::det::cos(a)),
                    snap(cy + rad * finepose::geometry::det::sin(a)),
                    1.0,
                )
            })
            .collect();
        // Keep strictly convex rings with their (snapped) centroid strictly inside.
        let (mx, my) = (
            snap(ring.iter().map(|p| p.x).sum::<f64>() / n as f64),
            snap(ring.iter().map(|p| p.y).sum::<f64>() / n as f64),
        );
        let turn = |a: &Point3, b: &Point3, x: f64, y: f64| {
            (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x)
        };
        let convex = (0..n).all(|i| {
            let (a, b, c) = (&ring[i], &ring[(i + 1) % n], &ring[(i + 2) % n]);
            turn(a, b, c.x, c.y) > 1e-9 && turn(a, b, mx, my) > 1e-9
        });
        if !convex {
            continue;
        }
        let mut pos = ring.clone();
        pos.push(Point3::new(mx, my, 1.0));
        let centre = n as u32;
        let fan_centre: Vec<[u32; 3]> = (0..n as u32)
            .map(|i| [centre, i, (i + 1) % n as u32])
            .collect();
        let fan_vertex: Vec<[u32; 3]> = (1..n as u32 - 1).map(|i| [0, i, i + 1]).collect();
        let (Ok(m1), Ok(m2)) = (
            Mesh::new(pos.clone(), fan_centre, vec![], vec![]),
            Mesh::new(pos, fan_vertex, vec![], vec![]),
        ) else {
            continue;
        };
        let (a, b) = (render(&m1, &cam).mask(), render(&m2, &cam).mask());
        assert!(a.area() > 0);
        assert_eq!(a, b);
        done += 1;
    }
    assert!(done > tried / 4, "{done} of {tried} rings were usable");
}
