//! `finepose scenes`: synthetic scenes with ground truth (see `finepose::eval::scenes`).

use finepose::eval::scenes::{SceneConfig, SceneModel, SceneObject, generate, generate_group};
use std::path::{Path, PathBuf};

/// Arguments of `finepose scenes`.
#[derive(clap::Args)]
pub struct ScenesArgs {
    /// Output folder: images/, gt/, masks/, models/ and scenes.json are written there.
    #[arg(long)]
    out: PathBuf,
    /// Batch seed; scene i is a pure function of (seed, i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of scenes.
    #[arg(long, default_value_t = 16)]
    count: u64,
    /// First scene index (to make scene i alone, or to extend a batch).
    #[arg(long, default_value_t = 0)]
    first: u64,
    /// Models to place (.glb/.gltf), comma-separated; default: the whole catalog.
    #[arg(long, value_delimiter = ',')]
    models: Vec<PathBuf>,
    /// Folder of background photographs (JPEG/PNG).
    #[arg(long)]
    backgrounds: PathBuf,
    /// Share of scenes with an occluder.
    #[arg(long, default_value_t = 1.0 / 3.0)]
    occluded: f64,
    /// No blur, noise or JPEG artefacts.
    #[arg(long)]
    clean: bool,
    /// Image width in pixels.
    #[arg(long, default_value_t = 640)]
    width: u32,
    /// Image height in pixels; the focal-length and object-height ranges scale by height / 480, so a
    /// larger scene keeps the framing of the default one (for timing against image size).
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// The focal length's range in pixels, `MIN,MAX` (at a height of 480; scaled as above).
    /// Default: 500,1200. Close-ups through a wide lens: `--focal 350,450 --object-height 300,420`.
    #[arg(long, value_delimiter = ',')]
    focal: Option<Vec<f64>>,
    /// The object's projected height range in pixels, `MIN,MAX` (at a height of 480). Default: 100,400.
    #[arg(long, value_delimiter = ',')]
    object_height: Option<Vec<f64>>,
    /// Objects per scene: with more than one, that many different models stand apart on one floor
    /// (their boxes at least 8 px apart, none hidden, no occluder: --occluded is not used), and the
    /// ground truth lists each; the masks are their union.
    #[arg(long, default_value_t = 1)]
    objects: usize,
    /// Also write a contact sheet of the first 16 scenes with their ground-truth outlines.
    #[arg(long)]
    sheet: Option<PathBuf>,
}

/// A `MIN,MAX` range argument, checked.
fn range(name: &str, v: &Option<Vec<f64>>, default: (f64, f64)) -> Result<(f64, f64), String> {
    match v.as_deref() {
        None => Ok(default),
        Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi => Ok((lo, hi)),
        Some(x) => Err(format!(
            "--{name} wants MIN,MAX with 0 < MIN <= MAX, got {x:?}"
        )),
    }
}

/// Writes the scenes.
pub fn run(a: ScenesArgs) -> Result<(), String> {
    if a.objects == 0 {
        return Err("--objects must be at least 1".to_owned());
    }
    let base = SceneConfig::default();
    let focal = range("focal", &a.focal, base.focal_px)?;
    let object_height = range("object-height", &a.object_height, base.height_px)?;
    let models: Vec<(String, finepose::Mesh)> = if a.models.is_empty() {
        finepose::model::catalog::catalog()
            .into_iter()
            .map(|m| (format!("{}.glb", m.name), m.mesh))
            .collect()
    } else {
        a.models
            .iter()
            .map(|p| Ok((file_name(p), crate::load_mesh(p)?)))
            .collect::<Result<_, String>>()?
    };
    let backgrounds = read_photos(&a.backgrounds)?;
    for sub in ["images", "gt", "masks", "models"] {
        std::fs::create_dir_all(a.out.join(sub))
            .map_err(|e| format!("cannot create {}: {e}", a.out.join(sub).display()))?;
    }
    for (name, mesh) in &models {
        let path = a.out.join("models").join(name);
        std::fs::write(&path, finepose::model::gltf::write_glb(mesh, name))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let scene_models: Vec<SceneModel<'_>> = models
        .iter()
        .map(|(name, mesh)| SceneModel { name, mesh })
        .collect();
    let k = f64::from(a.height) / f64::from(base.height);
    let config = SceneConfig {
        width: a.width,
        height: a.height,
        focal_px: (focal.0 * k, focal.1 * k),
        height_px: (object_height.0 * k, object_height.1 * k),
        occluded_share: a.occluded,
        degrade: !a.clean,
        ..base
    };
    let mut summary = Vec::new();
    let mut sheet_tiles = Vec::new();
    for i in a.first..a.first + a.count {
        let scene = if a.objects > 1 {
            let g = generate_group(&scene_models, &backgrounds, &config, a.seed, i, a.objects)
                .map_err(|e| format!("scene {i}: {e}"))?;
            Made {
                image: g.image,
                objects: g.objects,
                full_mask: g.mask.clone(),
                visible_mask: g.mask,
                notes: g.notes,
            }
        } else {
            let s = generate(&scene_models, &backgrounds, &config, a.seed, i)
                .map_err(|e| format!("scene {i}: {e}"))?;
            Made {
                image: s.image,
                objects: vec![s.object],
                full_mask: s.full_mask,
                visible_mask: s.visible_mask,
                notes: s.notes,
            }
        };
        let stem = format!("{i:04}");
        let save = |path: PathBuf, r: image::ImageResult<()>| {
            r.map_err(|e| format!("cannot write {}: {e}", path.display()))
        };
        let img_path = a.out.join("images").join(format!("{stem}.png"));
        save(img_path.clone(), scene.image.save(&img_path))?;
        let (w, h) = (scene.image.width(), scene.image.height());
        for (kind, mask) in [("full", &scene.full_mask), ("visible", &scene.visible_mask)] {
            let p = a.out.join("masks").join(format!("{stem}_{kind}.png"));
            let img = image::GrayImage::from_raw(w, h, mask.iter().map(|&v| v * 255).collect())
                .ok_or("mask size mismatch")?;
            save(p.clone(), img.save(&p))?;
        }
        let gt = finepose::eval::contract::GroundTruth {
            image: format!("{stem}.png"),
            width: w,
            height: h,
            objects: scene
                .objects
                .iter()
                .map(|o| finepose::eval::contract::GtObject {
                    model: o.model.clone(),
                    pose: o.pose,
                    focal_px: o.focal_px,
                    bbox: finepose::eval::contract::BBox {
                        x0: o.bbox[0],
                        y0: o.bbox[1],
                        x1: o.bbox[2],
                        y1: o.bbox[3],
                    },
                    visible_fraction: o.visible_fraction,
                })
                .collect(),
        };
        let gt_path = a.out.join("gt").join(format!("{stem}.json"));
        std::fs::write(
            &gt_path,
            finepose::eval::contract::write_ground_truth(&gt).map_err(|e| e.to_string())?,
        )
        .map_err(|e| format!("cannot write {}: {e}", gt_path.display()))?;
        if a.sheet.is_some() && sheet_tiles.len() < 16 {
            let mut tile = scene.image.clone();
            for o in &scene.objects {
                let mesh = &models
                    .iter()
                    .find(|(n, _)| *n == o.model)
                    .ok_or("model lost")?
                    .1;
                let cam = finepose::Camera {
                    intrinsics: finepose::Intrinsics::new(o.focal_px, w, h)
                        .map_err(|e| e.to_string())?,
                    pose: o.pose,
                };
                finepose::render::draw_outline(
                    &mut tile,
                    mesh,
                    &finepose::model::edges::MeshEdges::new(mesh),
                    &cam,
                    crate::overlay::GT_COLOUR,
                    1.5,
                );
            }
            sheet_tiles.push(tile);
        }
        let o = &scene.objects[0];
        let mut row = serde_json::json!({"image": format!("{stem}.png"), "model": o.model, "visible_fraction": o.visible_fraction, "notes": scene.notes});
        if scene.objects.len() > 1 {
            row["models"] = scene.objects.iter().map(|o| o.model.clone()).collect();
        }
        summary.push(row);
        crate::progress(format_args!("scenes: {}/{}", i - a.first + 1, a.count));
    }
    crate::progress_done();
    if let Some(path) = &a.sheet {
        write_sheet(&sheet_tiles, path)?;
    }
    let s = serde_json::json!({"seed": a.seed, "first": a.first, "count": a.count, "backgrounds": a.backgrounds, "scenes": summary});
    let p = a.out.join("scenes.json");
    std::fs::write(&p, serde_json::to_string_pretty(&s).unwrap_or_default())
        .map_err(|e| format!("cannot write {}: {e}", p.display()))
}

/// A scene as written: one object ([`generate`]) or several ([`generate_group`]).
struct Made {
    image: image::RgbImage,
    objects: Vec<SceneObject>,
    full_mask: Vec<u8>,
    visible_mask: Vec<u8>,
    notes: finepose::eval::scenes::SceneNotes,
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// Every JPEG/PNG in a folder, sorted by name, decoded at working size.
pub fn read_photos(dir: &Path) -> Result<Vec<image::RgbImage>, String> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot read the backgrounds folder {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| {
                ["jpg", "jpeg", "png"].contains(&x.to_string_lossy().to_ascii_lowercase().as_str())
            })
        })
        .collect();
    paths.sort();
    let limits = finepose::image::decode::DecodeLimits::default();
    let photos: Vec<image::RgbImage> = paths
        .iter()
        .map(|p| {
            let bytes =
                std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            finepose::image::decode::decode_image(&bytes, &limits)
                .map(|ph| ph.rgb)
                .map_err(|e| format!("{}: {e}", p.display()))
        })
        .collect::<Result<_, String>>()?;
    if photos.is_empty() {
        return Err(format!("no JPEG or PNG photographs in {}", dir.display()));
    }
    Ok(photos)
}

/// A 4-column grid of half-size tiles.
fn write_sheet(tiles: &[image::RgbImage], path: &Path) -> Result<(), String> {
    let Some(first) = tiles.first() else {
        return Ok(());
    };
    let (tw, th) = (first.width() / 2, first.height() / 2);
    let cols = 4u32;
    let rows = (tiles.len() as u32).div_ceil(cols);
    let mut sheet = image::RgbImage::from_pixel(
        cols * (tw + 4),
        rows * (th + 4),
        image::Rgb([255, 255, 255]),
    );
    for (i, t) in tiles.iter().enumerate() {
        let small = image::imageops::resize(t, tw, th, image::imageops::FilterType::Triangle);
        let (x, y) = (
            (i as u32 % cols) * (tw + 4) + 2,
            (i as u32 / cols) * (th + 4) + 2,
        );
        image::imageops::overlay(&mut sheet, &small, x as i64, y as i64);
    }
    sheet
        .save(path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::range;

    #[test]
    fn range_arguments_are_checked() {
        assert_eq!(range("focal", &None, (500.0, 1200.0)), Ok((500.0, 1200.0)));
        assert_eq!(
            range("focal", &Some(vec![350.0, 450.0]), (500.0, 1200.0)),
            Ok((350.0, 450.0))
        );
        for bad in [
            vec![450.0, 350.0],
            vec![0.0, 10.0],
            vec![f64::NAN, 1.0],
            vec![1.0],
            vec![1.0, 2.0, 3.0],
        ] {
            let e = range("focal", &Some(bad.clone()), (500.0, 1200.0)).unwrap_err();
            assert!(e.starts_with("--focal wants MIN,MAX"), "{bad:?}: {e}");
        }
    }
}
