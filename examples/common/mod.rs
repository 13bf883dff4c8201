//! Shared by the diagnostic examples: one generated scene of a `finepose scenes` folder.
use std::path::Path;

use finepose::Mesh;
use finepose::eval::contract::{GtObject, read_ground_truth};
use finepose::image::decode::{DecodeLimits, Photo, decode_image};

/// Scene `i` of a scenes folder: its stem, its (first) ground-truth object, that object's model and
/// the photo.
#[allow(dead_code)] // not every example reads every field
pub struct SceneCase {
    pub stem: String,
    pub object: GtObject,
    pub mesh: Mesh,
    pub photo: Photo,
}

/// Scene `i` of `dir` (gt/, models/, images/), or `None` when it has no ground truth file; any
/// other failure panics with the path (these are diagnostics).
pub fn load_scene(dir: &Path, i: usize) -> Option<SceneCase> {
    let stem = format!("{i:04}");
    let gt_path = dir.join("gt").join(format!("{stem}.json"));
    let gt_bytes = std::fs::read(&gt_path).ok()?;
    let object = read_ground_truth(&gt_bytes, "gt")
        .unwrap_or_else(|e| panic!("{}: {e}", gt_path.display()))
        .objects
        .into_iter()
        .next()?;
    let model_path = dir.join("models").join(&object.model);
    let bytes =
        std::fs::read(&model_path).unwrap_or_else(|e| panic!("{}: {e}", model_path.display()));
    let mesh = finepose::model::gltf::load_model(&bytes, &|_| None)
        .unwrap_or_else(|e| panic!("{}: {e}", model_path.display()))
        .mesh;
    // finepose's own scenes are PNG, the path-traced domain's JPEG (scripts/pathtraced.sh).
    let png = dir.join("images").join(format!("{stem}.png"));
    let image_path = if png.exists() {
        png
    } else {
        dir.join("images").join(format!("{stem}.jpg"))
    };
    let photo = decode_image(
        &std::fs::read(&image_path).unwrap_or_else(|e| panic!("{}: {e}", image_path.display())),
        &DecodeLimits::default(),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", image_path.display()));
    Some(SceneCase {
        stem,
        object,
        mesh,
        photo,
    })
}

/// A session on `photo` with the focal length `focal_px` (original pixels), stepped through the image
/// stage, so that its `photo_features()` are ready (for experiments on the photo's features).
#[allow(dead_code)] // not every example uses it
pub fn session_with_photo_features(
    mesh: &Mesh,
    photo: Photo,
    focal_px: f64,
) -> finepose::session::Session {
    use finepose::session::{Session, SessionOptions, Stage, Units};
    let mut s = Session::new(
        mesh.clone(),
        photo,
        SessionOptions {
            focal_px: Some(focal_px),
            ..SessionOptions::default()
        },
    )
    .unwrap();
    while s.stage() == Stage::Image {
        s.step(&mut Units(1)).unwrap();
    }
    s
}

/// The command line the scene diagnostics share: `SCENES [N] [known|unknown] [FIRST]` (N default 6,
/// known by default, FIRST default 0).
#[allow(dead_code)] // not every example uses it
pub struct SceneArgs {
    pub dir: std::path::PathBuf,
    pub n: usize,
    pub known: bool,
    pub first: usize,
}

#[allow(dead_code)]
impl SceneArgs {
    pub fn from_env() -> Self {
        let args: Vec<String> = std::env::args().collect();
        let dir = std::path::PathBuf::from(
            args.get(1)
                .expect("usage: SCENES [N] [known|unknown] [FIRST]"),
        );
        let n = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
        let known = args.get(3).map(|s| s == "known").unwrap_or(true);
        let first = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0);
        Self {
            dir,
            n,
            known,
            first,
        }
    }
}
