//! Draws poses over a scene's photo, with its truth: `pose_figure SCENES INDEX POSES.json OUT.png`,
//! POSES a JSON list of [R column-major (9), t (3)] seen with the truth's focal length (as
//! `collect_verify` writes them). Truth green, poses magenta.
mod common;

use finepose::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use finepose::model::edges::MeshEdges;
use finepose::render::draw::draw_outline;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let index: usize = args[2].parse().expect("scene index");
    let common::SceneCase {
        object: o,
        mesh,
        photo,
        ..
    } = common::load_scene(dir, index).expect("scene");
    let poses: Vec<Vec<f64>> =
        serde_json::from_slice(&std::fs::read(&args[3]).expect("poses")).expect("poses JSON");
    let (w, h) = photo.rgb.dimensions();
    let edges = MeshEdges::new(&mesh);
    let camera = |pose| Camera {
        intrinsics: Intrinsics::new(o.focal_px, w, h).expect("intrinsics"),
        pose,
    };
    let mut img = photo.rgb.clone();
    draw_outline(&mut img, &mesh, &edges, &camera(o.pose), [0, 255, 0], 2.0);
    for p in &poses {
        let rotation = nalgebra::Matrix3::from_column_slice(&p[..9]);
        let translation = nalgebra::Vector3::new(p[9], p[10], p[11]);
        draw_outline(
            &mut img,
            &mesh,
            &edges,
            &camera(ModelToCamera {
                rotation,
                translation,
            }),
            [255, 0, 255],
            1.0,
        );
    }
    img.save(&args[4]).expect("write the figure");
}
