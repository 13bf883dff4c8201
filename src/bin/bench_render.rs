//! Render-time benchmark: milliseconds per render at 640 × 480 for meshes of 12 to ~100k triangles,
//! median of N runs with one reused [`Renderer`], plus the edge map and outline costs.
//!
//! `cargo run --release --bin bench_render [-- RUNS]` (default 50 runs). A program that prints
//! figures, not a timed test.
//!
//! `cargo run --release --bin bench_render -- --json [RUNS]` instead renders every catalog model
//! from the benchmark views of [`finepose::bench::RenderBench`] (the work the wasm bench of
//! `scripts/bench/render.mjs` times) and prints one JSON object: per model, the render, edge-map
//! and outline milliseconds of every run (after one untimed pass, RUNS passes over the views; default 5).

use std::time::Instant;

use finepose::geometry::{Point3, Vector3};
use finepose::model::edges::MeshEdges;
use finepose::render::{EdgeOptions, Renderer, outline_segments};
use finepose::{Camera, Intrinsics, Mesh, ModelToCamera, Orbit};

/// An axis-aligned box as 12 triangles, appended to `pos`/`tris`.
fn add_box(pos: &mut Vec<Point3>, tris: &mut Vec<[u32; 3]>, min: [f64; 3], max: [f64; 3]) {
    let o = pos.len() as u32;
    for i in 0..8 {
        pos.push(Point3::new(
            if i & 1 == 0 { min[0] } else { max[0] },
            if i & 2 == 0 { min[1] } else { max[1] },
            if i & 4 == 0 { min[2] } else { max[2] },
        ));
    }
    for q in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
    ] {
        tris.push([o + q[0], o + q[1], o + q[2]]);
        tris.push([o + q[0], o + q[2], o + q[3]]);
    }
}

/// A box, or a grid of n × n shelves-like boxes inside a 0.8 × 2 × 0.3 m volume.
fn boxes(n: usize) -> Mesh {
    let (mut pos, mut tris) = (Vec::new(), Vec::new());
    if n == 1 {
        add_box(
            &mut pos,
            &mut tris,
            [-0.275, 0.0, -0.275],
            [0.275, 0.45, 0.275],
        );
    } else {
        let (w, h) = (0.8 / n as f64, 2.0 / n as f64);
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (-0.4 + i as f64 * w, j as f64 * h);
                add_box(
                    &mut pos,
                    &mut tris,
                    [x, y, -0.15],
                    [x + w * 0.9, y + h * 0.9, 0.15],
                );
            }
        }
    }
    Mesh::new(pos, tris, vec![], vec![]).expect("a valid mesh")
}

/// An icosphere of radius 0.4 m centred 0.4 m up, subdivided `levels` times (20·4^levels triangles).
fn icosphere(levels: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pos: Vec<Vector3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vector3::new(p[0], p[1], p[2]).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::BTreeMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut midpoint = |a: u32, b: u32, pos: &mut Vec<Vector3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                pos.len() as u32 - 1
            })
        };
        for [a, b, c] in tris {
            let (ab, bc, ca) = (
                midpoint(a, b, &mut pos),
                midpoint(b, c, &mut pos),
                midpoint(c, a, &mut pos),
            );
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    let pos = pos
        .iter()
        .map(|p| Point3::new(p.x * 0.4, p.y * 0.4 + 0.4, p.z * 0.4))
        .collect();
    Mesh::new(pos, tris, vec![], vec![]).expect("a valid mesh")
}

/// (median, minimum): on a loaded machine the minimum is the better estimate of the uncontended time.
fn median(mut v: Vec<f64>) -> String {
    v.sort_by(f64::total_cmp);
    format!("{:.3} ({:.3})", v[v.len() / 2], v[0])
}

/// The `--json` mode: catalog models at the shared benchmark views.
fn catalog_json(passes: usize) {
    let mut models = Vec::new();
    for m in finepose::model::catalog::catalog() {
        let mut b = match finepose::bench::RenderBench::new(m.mesh) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("{}: {e}", m.name);
                std::process::exit(1);
            }
        };
        let (mut tr, mut te, mut to) = (Vec::new(), Vec::new(), Vec::new());
        // One untimed pass: the first touch of the renderer's buffers allocates.
        for v in 0..b.views() {
            std::hint::black_box((b.render(v), b.edge_map(), b.outline()));
        }
        let mut covered = 0;
        for _ in 0..passes {
            for v in 0..b.views() {
                let t0 = Instant::now();
                covered += std::hint::black_box(b.render(v));
                tr.push(t0.elapsed().as_secs_f64() * 1e3);
                let t1 = Instant::now();
                std::hint::black_box(b.edge_map());
                te.push(t1.elapsed().as_secs_f64() * 1e3);
                let t2 = Instant::now();
                std::hint::black_box(b.outline());
                to.push(t2.elapsed().as_secs_f64() * 1e3);
            }
        }
        models.push(serde_json::json!({
            "name": m.name, "title": m.title, "triangles": b.triangles(), "views": b.views(),
            "covered": covered, "render_ms": tr, "edge_map_ms": te, "outline_ms": to,
        }));
    }
    let out = serde_json::json!({
        "width": finepose::bench::RENDER_WIDTH, "height": finepose::bench::RENDER_HEIGHT,
        "focal_px": finepose::bench::RENDER_FOCAL_PX, "passes": passes, "models": models,
    });
    println!("{out}");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--json") {
        let passes = args
            .get(1)
            .and_then(|a| a.parse().ok())
            .unwrap_or(5usize)
            .max(1);
        return catalog_json(passes);
    }
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50)
        .max(1);
    let meshes = [
        ("box", boxes(1)),
        ("9×9 boxes", boxes(9)),
        ("icosphere 4", icosphere(4)),
        ("icosphere 5", icosphere(5)),
        ("29×29 boxes", boxes(29)),
        ("icosphere 6", icosphere(6)),
        ("icosphere 7", icosphere(7)),
    ];
    let k = Intrinsics::new(600.0, 640, 480).expect("valid intrinsics");
    println!(
        "640 × 480, ms per call: median (minimum) of {runs} runs; poses orbit the model at 2.5 m"
    );
    println!(
        "{:<14} {:>9} {:>9} {:>17} {:>17} {:>17}",
        "mesh", "triangles", "covered", "render", "edge map", "outline"
    );
    let mut renderer = Renderer::new();
    for (name, mesh) in &meshes {
        let edges = MeshEdges::new(mesh);
        let (mut tr, mut te, mut to) = (Vec::new(), Vec::new(), Vec::new());
        let mut covered = 0;
        for i in 0..runs {
            let pose = ModelToCamera::look_at(&Orbit {
                elevation_deg: 20.0 + (i % 5) as f64 * 5.0,
                azimuth_deg: (i * 37 % 360) as f64,
                roll_deg: 0.0,
                distance_m: 2.5,
                target: Point3::new(0.0, 0.5, 0.0),
            });
            let cam = Camera {
                intrinsics: k,
                pose,
            };
            let t0 = Instant::now();
            let r = renderer.render(mesh, &cam);
            tr.push(t0.elapsed().as_secs_f64() * 1e3);
            covered = r.covered();
            let t1 = Instant::now();
            let e = r.edge_map(&EdgeOptions::default());
            te.push(t1.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(&e);
            let t2 = Instant::now();
            let s = outline_segments(mesh, &edges, r, 30.0);
            to.push(t2.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(&s);
        }
        println!(
            "{:<14} {:>9} {:>9} {:>17} {:>17} {:>17}",
            name,
            mesh.triangles().len(),
            covered,
            median(tr),
            median(te),
            median(to)
        );
    }
}
