//! Refinement from a nudged true pose, iteration by iteration.
use finepose::eval::metric::pose_error;
use finepose::eval::scenes::fixture::catalog_scene;
use finepose::render::Renderer;
use finepose::score::refine::Refiner;
use finepose::score::{PhotoFeatures, Proposal, RefineOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(|s| s.as_str()).unwrap_or("lack");
    let iters: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let (mesh, scene) = catalog_scene(name, 11, 0).unwrap();
    let pf = PhotoFeatures::new(&scene.image).unwrap();
    let truth = scene.object.pose;
    let nudge = finepose::geometry::exp_so3(&finepose::geometry::Vector3::new(0.02, -0.025, 0.01));
    let start = finepose::ModelToCamera {
        rotation: nudge * truth.rotation,
        translation: truth.translation + finepose::geometry::Vector3::new(0.03, -0.02, 0.03),
    };
    let c = Proposal {
        pose: start,
        focal_px: scene.object.focal_px,
    };
    let mut r = Renderer::new();
    let o = RefineOptions {
        max_iterations: iters,
        ..RefineOptions::default()
    };
    let v = mesh.positions().to_vec();
    let mut rf = Refiner::new(&mesh, &pf, &c, &o).unwrap();
    println!("start err {:.4}", pose_error(&v, &start, &truth));
    loop {
        let done = rf.step(&mut r, &mesh, &pf).unwrap();
        println!(
            "it {} err {:.4}",
            rf.iterations(),
            pose_error(&v, &rf.current().pose, &truth)
        );
        if done {
            break;
        }
    }
    let out = rf.finish(&mut r, &mesh, &pf);
    println!(
        "final err {:.4} cost {:.3}->{:.3} {:?}",
        pose_error(&v, &out.candidate.pose, &truth),
        out.cost_before,
        out.cost_after,
        out.termination
    );
}
