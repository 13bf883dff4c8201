//! The figure of the turns (docs/turns.jpg, from the PNG this writes): on one generated scene, left, the session's top
//! without turns (magenta) and its eleven turns about the model's vertical axis as they start
//! (yellow); right, the top with the turns (magenta) and the truth (green).
//! `cargo run --release --example turns_figure -- SCENES INDEX OUT.png` (f known)
mod common;

use finepose::geometry::camera::{Camera, Intrinsics};
use finepose::model::edges::MeshEdges;
use finepose::render::draw::draw_outline;
use finepose::session::{Session, SessionOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let index: usize = args[2].parse().expect("scene index");
    let common::SceneCase {
        stem,
        object: o,
        mesh,
        photo,
    } = common::load_scene(dir, index).expect("scene");
    let top = |turn_parents: usize| {
        let options = SessionOptions {
            focal_px: Some(o.focal_px),
            turn_parents,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo.clone(), options).expect("session");
        s.run(|_| {})
            .expect("run")
            .detections
            .first()
            .expect("a detection")
            .clone()
    };
    let (before, after) = (top(0), top(SessionOptions::default().turn_parents));
    let (w, h) = photo.rgb.dimensions();
    let edges = MeshEdges::new(&mesh);
    let camera = |pose, f| Camera {
        intrinsics: Intrinsics::new(f, w, h).expect("intrinsics"),
        pose,
    };
    let mut left = photo.rgb.clone();
    let centre = mesh.bounds().centre();
    for k in 1..12 {
        let turned = before
            .pose
            .turned_about_vertical(&centre, std::f64::consts::TAU * k as f64 / 12.0);
        draw_outline(
            &mut left,
            &mesh,
            &edges,
            &camera(turned, before.focal_px),
            [255, 220, 0],
            1.0,
        );
    }
    draw_outline(
        &mut left,
        &mesh,
        &edges,
        &camera(before.pose, before.focal_px),
        [255, 0, 255],
        2.0,
    );
    let mut right = photo.rgb.clone();
    draw_outline(
        &mut right,
        &mesh,
        &edges,
        &camera(o.pose, o.focal_px),
        [0, 255, 0],
        3.0,
    );
    draw_outline(
        &mut right,
        &mesh,
        &edges,
        &camera(after.pose, after.focal_px),
        [255, 0, 255],
        1.5,
    );
    let mut sheet = image::RgbImage::new(2 * w + 8, h);
    image::imageops::replace(&mut sheet, &left, 0, 0);
    image::imageops::replace(&mut sheet, &right, i64::from(w) + 8, 0);
    sheet.save(&args[3]).expect("write the figure");
    println!(
        "{stem} {}: top without turns: score {:.2}; with turns: score {:.2}",
        o.model, before.score, after.score
    );
}
