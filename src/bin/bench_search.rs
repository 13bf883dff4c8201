//! Solve-time figures for the pose search: µs per P3P, per PnP (known / unknown f), per LM, per
//! RANSAC candidate. A program that prints, not a timed assert. Run: `cargo run --release --bin bench_search`.

use std::time::Instant;

use finepose::geometry::camera::{Intrinsics, ModelToCamera};
use finepose::geometry::lm::{LmOptions, PointMatch, Robust, refine};
use finepose::geometry::p3p::p3p;
use finepose::geometry::pnp::{FocalRange, solve_pnp, solve_pnp_unknown_focal};
use finepose::geometry::{Point2, Point3, Vector3, exp_so3};
use finepose::rng::Pcg32;
use finepose::search::{Correspondence, FocalMode, Search, SearchCamera, SearchConfig};

fn scene(rng: &mut Pcg32, n: usize) -> (ModelToCamera, Vec<PointMatch>) {
    let pose = ModelToCamera {
        rotation: exp_so3(&Vector3::new(rng.normal(), rng.normal(), rng.normal())),
        translation: Vector3::new(
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.3, 0.3),
            rng.uniform(2.5, 6.0),
        ),
    };
    let k = Intrinsics {
        focal_px: 800.0,
        width: 640,
        height: 480,
    };
    let m = (0..n)
        .map(|_| {
            let x = Point3::new(
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
            );
            let p = k.project_unchecked(&pose.apply(&x));
            PointMatch {
                model_xyz: x,
                pixel: Point2::new(p.x + 0.5 * rng.normal(), p.y + 0.5 * rng.normal()),
            }
        })
        .collect();
    (pose, m)
}

fn time<F: FnMut()>(label: &str, reps: usize, mut f: F) {
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    println!(
        "{label:<44} {:>10.2} µs",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64
    );
}

fn main() {
    let mut rng = Pcg32::new(1, 1);
    let k = Intrinsics {
        focal_px: 800.0,
        width: 640,
        height: 480,
    };
    let scenes: Vec<_> = (0..200).map(|_| scene(&mut rng, 30)).collect();
    let mut i = 0;
    let mut next = || {
        i = (i + 1) % scenes.len();
        &scenes[i]
    };
    time("P3P (Lambda Twist), 3 points", 20_000, || {
        let (_, m) = next();
        let w = [m[0].model_xyz, m[1].model_xyz, m[2].model_xyz];
        let b = [k.ray(&m[0].pixel), k.ray(&m[1].pixel), k.ray(&m[2].pixel)];
        std::hint::black_box(p3p(&w, &b));
    });
    time("PnP known f, 6 points (P3P + LM)", 5_000, || {
        let (_, m) = next();
        let _ = std::hint::black_box(solve_pnp(&m[..6], &k, Robust::None));
    });
    let range = FocalRange::for_image(640, 480);
    time("PnP unknown f, 6 points (sweep + LM)", 500, || {
        let (_, m) = next();
        let _ = std::hint::black_box(solve_pnp_unknown_focal(
            &m[..6],
            640,
            480,
            &range,
            Robust::None,
        ));
    });
    time("LM known f, 30 points, Huber", 5_000, || {
        let (pose, m) = next();
        let start = ModelToCamera {
            rotation: exp_so3(&Vector3::new(0.02, -0.01, 0.03)) * pose.rotation,
            translation: pose.translation * 1.02,
        };
        std::hint::black_box(refine(
            m,
            &[],
            &start,
            &k,
            &LmOptions::default().robust(Robust::Huber { scale_px: 2.0 }),
        ));
    });
    time("LM free f, 30 points, Huber", 5_000, || {
        let (pose, m) = next();
        let start = ModelToCamera {
            rotation: exp_so3(&Vector3::new(0.02, -0.01, 0.03)) * pose.rotation,
            translation: pose.translation * 1.02,
        };
        std::hint::black_box(refine(
            m,
            &[],
            &start,
            &k,
            &LmOptions::default()
                .free_focal(true)
                .robust(Robust::Huber { scale_px: 2.0 }),
        ));
    });
    // RANSAC: 30 points × 10 detections each (1 true, 9 clutter), as from top-10 detectors (Fig. 6).
    for (label, focal) in [
        ("known f", FocalMode::Known(800.0)),
        ("unknown f", FocalMode::Unknown(range)),
    ] {
        let mut corr = Vec::new();
        let (_, m) = &scenes[0];
        for (id, pm) in m.iter().enumerate() {
            for d in 0..10 {
                let pixel = if d == 0 {
                    pm.pixel
                } else {
                    Point2::new(rng.uniform(0.0, 640.0), rng.uniform(0.0, 480.0))
                };
                corr.push(Correspondence {
                    point: id,
                    model_xyz: pm.model_xyz,
                    pixel,
                    score: 1.0,
                });
            }
        }
        let camera = SearchCamera {
            width: 640,
            height: 480,
            focal,
        };
        let config = SearchConfig::default()
            .max_candidates(2000)
            .max_iterations(3000)
            .min_inliers(4);
        let mut search = Search::new(
            corr,
            Vec::new(),
            None,
            camera,
            Vec::new(),
            config,
            Pcg32::new(3, 3),
        )
        .expect("valid search");
        let t = Instant::now();
        while !search.step(256) {}
        let s = t.elapsed().as_secs_f64();
        let n = search.candidates().len().max(1);
        println!(
            "RANSAC {label:<9} 300 detections: {} iterations, {} candidates, {:.1} µs per iteration, {:.1} µs per candidate, {:.3} s total",
            search.iterations(),
            search.candidates().len(),
            s * 1e6 / search.iterations().max(1) as f64,
            s * 1e6 / n as f64,
            s
        );
    }
}
