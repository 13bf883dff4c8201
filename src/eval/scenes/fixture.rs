//! A scene made entirely in code (no photographs on disk), shared by the native and the wasm tests
//! of the whole pipeline so that both run the very same input.

use super::{Scene, SceneConfig, SceneModel, generate};
use crate::model::catalog::by_name;

/// Background "photographs" made in code: gradients with stripes and blobs.
pub fn synthetic_backgrounds() -> Vec<image::RgbImage> {
    (0..3u32)
        .map(|k| {
            image::RgbImage::from_fn(320 + 40 * k, 240 + 30 * k, |x, y| {
                let s = ((x / (7 + k)) + (y / (11 + k))) % 2;
                let blob = ((x as i64 - 150).pow(2) + (y as i64 - 100).pow(2) < 2500) as u32;
                image::Rgb([
                    (x * 255 / 400) as u8,
                    (y * 255 / 300) as u8,
                    (60 + 120 * s + 20 * k + 50 * blob).min(255) as u8,
                ])
            })
        })
        .collect()
}

/// `scene`'s picture as a session's photo: the working size is the original, no Exif.
pub fn scene_photo(scene: &Scene) -> crate::image::decode::Photo {
    let (w, h) = scene.image.dimensions();
    crate::image::decode::Photo {
        rgb: scene.image.clone(),
        scale: 1.0,
        original_width: w,
        original_height: h,
        exif_focal: None,
    }
}

/// Clean scene `index` of catalog model `name` (no blur, noise, JPEG or occluder), or `None` when
/// the model is not in the catalog.
pub fn catalog_scene(
    name: &str,
    seed: u64,
    index: u64,
) -> Option<(crate::model::mesh::Mesh, Scene)> {
    let m = by_name(name)?;
    let file = format!("{name}.glb");
    let config = SceneConfig {
        degrade: false,
        occluded_share: 0.0,
        ..SceneConfig::default()
    };
    let scene = generate(
        &[SceneModel {
            name: &file,
            mesh: &m.mesh,
        }],
        &synthetic_backgrounds(),
        &config,
        seed,
        index,
    )
    .ok()?;
    Some((m.mesh, scene))
}
