//! The photo's edge map with and without surround inhibition (docs/texture.jpg):
//! `edges_figure SCENES INDEX OUT.png` writes the photo, OpenCV-style Canny
//! (`CannyParams::default`) and the pipeline's Canny (`CannyParams::inhibited`) side by side.
mod common;

use finepose::image::canny::{CannyParams, EdgeMap, canny_auto};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let index: usize = args[2].parse().expect("scene index");
    let common::SceneCase { photo, .. } = common::load_scene(dir, index).expect("scene");
    let gray = finepose::image::gray::rgb_to_gray(&photo.rgb).expect("grey");
    let picture = |e: &EdgeMap| {
        image::RgbImage::from_fn(e.width, e.height, |x, y| {
            image::Rgb(if e.is_edge(x, y) { [255; 3] } else { [0; 3] })
        })
    };
    let plain = canny_auto(&gray, &CannyParams::default()).expect("canny").0;
    let inhibited = canny_auto(&gray, &CannyParams::inhibited())
        .expect("canny")
        .0;
    let (w, h) = photo.rgb.dimensions();
    let mut sheet = image::RgbImage::from_pixel(3 * w + 16, h, image::Rgb([255; 3]));
    image::imageops::replace(&mut sheet, &photo.rgb, 0, 0);
    image::imageops::replace(&mut sheet, &picture(&plain), i64::from(w) + 8, 0);
    image::imageops::replace(&mut sheet, &picture(&inhibited), 2 * i64::from(w) + 16, 0);
    sheet.save(&args[3]).expect("write the figure");
    println!(
        "edge pixels: plain {}, inhibited {}",
        plain.count(),
        inhibited.count()
    );
}
