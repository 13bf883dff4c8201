//! Research: how close a simplified model's renders are to the model's (silhouette IoU, and the
//! share of the model's edge pixels within 1 px of the simplified one's), over 12 views.
//! `cargo run --release --example simplify_check -- MODEL.glb...`
use finepose::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
use finepose::model::gltf::load_model;
use finepose::render::{EdgeOptions, render};

fn main() {
    for path in std::env::args().skip(1) {
        let bytes = std::fs::read(&path).expect("read");
        let mesh = load_model(&bytes, &|_| None).expect("load").mesh;
        let b = mesh.bounds();
        let r = (b.size().norm() * 0.5).max(1e-6);
        let t0 = std::time::Instant::now();
        let chosen = finepose::render::stand_in::stand_in(&mesh);
        println!(
            "{}: stand-in {:?} in {:.0} ms",
            path.rsplit('/').next().unwrap_or(&path),
            chosen.as_ref().map(|(s, c)| (s.triangles().len(), c)),
            t0.elapsed().as_secs_f64() * 1e3
        );
        for e in [0.0005, 0.001, 0.002, 0.004] {
            let s = finepose::model::simplify::simplify(&mesh, e, false).expect("simplify");
            let (mut iou, mut near, mut worst) = (0.0, 0.0, 1.0f64);
            let views = 12;
            for k in 0..views {
                let cam = Camera {
                    intrinsics: Intrinsics::new(800.0, 640, 480).expect("valid"),
                    pose: ModelToCamera::look_at(&Orbit {
                        elevation_deg: [10.0, 25.0, 45.0][k % 3],
                        azimuth_deg: 30.0 * k as f64,
                        roll_deg: 0.0,
                        distance_m: r * 800.0 / 200.0, // the model about 400 px across
                        target: b.centre(),
                    }),
                };
                let (ra, rb) = (render(&mesh, &cam), render(&s, &cam));
                let i = ra.mask().iou(&rb.mask());
                iou += i / views as f64;
                worst = worst.min(i);
                let (ea, eb) = (
                    ra.edge_map(&EdgeOptions::default()),
                    rb.edge_map(&EdgeOptions::default()),
                );
                let pa = ea.pixels();
                let hit = pa
                    .iter()
                    .filter(|p| {
                        (-1i64..=1).any(|dy| {
                            (-1i64..=1).any(|dx| {
                                let (x, y) = (p[0] as i64 + dx, p[1] as i64 + dy);
                                x >= 0 && y >= 0 && eb.is_edge(x as u32, y as u32)
                            })
                        })
                    })
                    .count();
                near += hit as f64 / pa.len().max(1) as f64 / views as f64;
            }
            println!(
                "{}: {} -> {} at {e}: mean IoU {iou:.4} (worst {worst:.4}), model edge px within 1 px {:.1} %",
                path.rsplit('/').next().unwrap_or(&path),
                mesh.triangles().len(),
                s.triangles().len(),
                100.0 * near
            );
        }
    }
}
