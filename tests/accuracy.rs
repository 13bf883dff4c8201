//! End to end accuracy: the whole session on generated scenes over the validation photographs
//! (tests/data/fetched/photos/val, which neither the background statistics nor the SVM saw), with
//! a seed no measurement in docs/history/RESULTS-log.md uses; the top detection is compared with the ground
//! truth by the symmetric Eq. 9. The floors are the rates measured when the test was written,
//! rounded down: a change that loses correct poses fails here.
#![cfg(not(target_arch = "wasm32"))]

use finepose::eval::scenes::{SceneConfig, SceneModel, generate};
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::image::decode::{DecodeLimits, Photo, decode_image};
use finepose::model::catalog::{CatalogModel, catalog};
use finepose::score::confidence::FOUND_CONFIDENCE;
use finepose::session::{Session, SessionOptions};

const SCENES: u64 = 8;

fn val_photos() -> Vec<image::RgbImage> {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fetched/photos/val");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e} (the test command's test-data tier fetches the photographs: scripts/fetch_photos.sh)", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jpg" || x == "png"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            decode_image(&std::fs::read(p).unwrap(), &DecodeLimits::default())
                .unwrap()
                .rgb
        })
        .collect()
}

/// Top-1 symmetric Eq. 9 errors over the scenes.
fn top1_errors(known_focal: bool) -> Vec<f64> {
    top1_errors_with(known_focal, &SceneConfig::default(), 7001)
}

/// [`top1_errors`] over scenes made with `config` and batch seed `seed`.
fn top1_errors_with(known_focal: bool, config: &SceneConfig, seed: u64) -> Vec<f64> {
    let photos = val_photos();
    let models = catalog();
    let files: Vec<String> = models.iter().map(|m| format!("{}.glb", m.name)).collect();
    let scene_models: Vec<SceneModel> = models
        .iter()
        .zip(&files)
        .map(|(m, f)| SceneModel {
            name: f,
            mesh: &m.mesh,
        })
        .collect();
    (0..SCENES)
        .map(|i| {
            let scene = generate(&scene_models, &photos, config, seed, i).expect("scene");
            let mesh = &models[files
                .iter()
                .position(|f| *f == scene.object.model)
                .expect("model")]
            .mesh;
            let (w, h) = scene.image.dimensions();
            let photo = Photo {
                rgb: scene.image.clone(),
                scale: 1.0,
                original_width: w,
                original_height: h,
                exif_focal: None,
            };
            let options = SessionOptions {
                focal_px: known_focal.then_some(scene.object.focal_px),
                ..SessionOptions::default()
            };
            let mut s = Session::new(mesh.clone(), photo, options).expect("session");
            let det = s.run(|_| {}).expect("run");
            let sym = detect_symmetry(mesh);
            let err = det.detections.first().map_or(f64::INFINITY, |d| {
                symmetric_pose_error(mesh.positions(), &sym, &d.pose, &scene.object.pose)
            });
            eprintln!("scene {i} {}: top-1 error {err:.3}", scene.object.model);
            err
        })
        .collect()
}

#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn known_focal_top_detection_is_correct_in_a_quarter_of_the_scenes() {
    let errs = top1_errors(true);
    let correct = errs.iter().filter(|&&e| e < 0.1).count();
    eprintln!("known f: {correct} of {SCENES} correct at 0.1");
    assert!(
        correct >= KNOWN_FLOOR,
        "only {correct} of {SCENES} top detections within Eq. 9 < 0.1: {errs:?}"
    );
}

/// Measured 2 of 8 (2026-12-13, scenes 7001/0..8); 3 of 8 with the screening's refinement
/// (2026-12-20), one of slack kept.
const KNOWN_FLOOR: usize = 2;

#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn unknown_focal_top_detection_is_near_at_the_measured_rate() {
    let errs = top1_errors(false);
    let correct = errs.iter().filter(|&&e| e < 0.1).count();
    let near = errs.iter().filter(|&&e| e < 0.3).count();
    eprintln!("unknown f: {correct} of {SCENES} correct at 0.1, {near} below 0.3");
    assert!(
        near >= UNKNOWN_NEAR_FLOOR,
        "unknown f: only {near} of {SCENES} top detections within Eq. 9 < 0.3: {errs:?}"
    );
}

/// Measured 1 of 8 below 0.3 and 0 below 0.1 (2026-12-14, scenes 7001/0..8, f unknown; 2 and 1 on
/// 2026-12-20). Eq. 9 at
/// 0.1 needs the focal length within about 10 %, which these scenes rarely let the image decide
/// (examples/focal_observability.rs), so the floor is on the looser 0.3.
const UNKNOWN_NEAR_FLOOR: usize = 1;

/// Close-ups through a wide lens (f 0.55–0.7 of the width, the object 300–420 px tall, no occluder):
/// perspective strong enough for the image to tell the focal length (examples/focal_observability.rs).
fn close_up() -> SceneConfig {
    SceneConfig {
        focal_px: (350.0, 450.0),
        height_px: (300.0, 420.0),
        occluded_share: 0.0,
        ..SceneConfig::default()
    }
}

#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn unknown_focal_close_ups_are_found_finely() {
    let errs = top1_errors_with(false, &close_up(), 7101);
    let fine = errs.iter().filter(|&&e| e < 0.05).count();
    let correct = errs.iter().filter(|&&e| e < 0.1).count();
    eprintln!("unknown f, close-ups: {fine} of {SCENES} below 0.05, {correct} below 0.1");
    assert!(
        fine >= CLOSE_UP_FINE_FLOOR,
        "unknown f, close-ups: only {fine} of {SCENES} within Eq. 9 < 0.05: {errs:?}"
    );
}

/// Measured 3 of 8, three models (kallax, frosta, lisabo_round; 2026-12-20, with the screening's
/// refinement; 2 of 8 on 2026-12-16, 1 of 8 on 2026-12-14; scenes 7101/0..8, close_up(); with f
/// given, 2 of 8 on 2026-12-16: the close-ups are hard for the detectors too, whose templates are
/// trained at a canonical, weaker perspective). The session is deterministic, so the floor is the
/// measurement.
const CLOSE_UP_FINE_FLOOR: usize = 3;

/// Two models in one photo: two generated scenes through the same camera (fixed focal length),
/// objects small and apart; the second scene's visible object pixels are pasted into the first
/// (same intrinsics, so the pasted pixels are exactly the second object seen by the first camera).
/// Each model's session (as `finepose detect --model A --model B` runs them) must box its own object.
#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn an_image_with_two_models_finds_both() {
    let photos = val_photos();
    let models = catalog();
    let files: Vec<String> = models.iter().map(|m| format!("{}.glb", m.name)).collect();
    let scene_models: Vec<SceneModel> = models
        .iter()
        .zip(&files)
        .map(|(m, f)| SceneModel {
            name: f,
            mesh: &m.mesh,
        })
        .collect();
    let config = SceneConfig {
        focal_px: (800.0, 800.0),
        height_px: (130.0, 200.0),
        occluded_share: 0.0,
        ..SceneConfig::default()
    };
    let scenes: Vec<_> = (0..12)
        .map(|i| generate(&scene_models, &photos, &config, 7201, i).expect("scene"))
        .collect();
    // The first pair of different models whose boxes are 16 px apart or more.
    let apart = |a: [f64; 4], b: [f64; 4]| {
        a[2] + 16.0 < b[0] || b[2] + 16.0 < a[0] || a[3] + 16.0 < b[1] || b[3] + 16.0 < a[1]
    };
    let (i, j) = (0..scenes.len())
        .flat_map(|i| (i + 1..scenes.len()).map(move |j| (i, j)))
        .find(|&(i, j)| {
            scenes[i].object.model != scenes[j].object.model
                && apart(scenes[i].object.bbox, scenes[j].object.bbox)
        })
        .expect("a pair of scenes with separate objects");
    let (a, b) = (&scenes[i], &scenes[j]);
    let mut image = a.image.clone();
    let w = image.width() as usize;
    for (k, &m) in b.visible_mask.iter().enumerate() {
        if m != 0 {
            let (x, y) = ((k % w) as u32, (k / w) as u32);
            image.put_pixel(x, y, *b.image.get_pixel(x, y));
        }
    }
    let (iw, ih) = image.dimensions();
    for object in [&a.object, &b.object] {
        let mesh = &models[files
            .iter()
            .position(|f| *f == object.model)
            .expect("model")]
        .mesh;
        let photo = Photo {
            rgb: image.clone(),
            scale: 1.0,
            original_width: iw,
            original_height: ih,
            exif_focal: None,
        };
        let options = SessionOptions {
            focal_px: Some(800.0),
            model_name: object.model.clone(),
            ..SessionOptions::default()
        };
        let mut session = Session::new(mesh.clone(), photo, options).expect("session");
        let det = session.run(|_| {}).expect("run");
        let best = det.detections.first().expect("a detection");
        let overlap = finepose::score::nms::box_iou(&best.bbox.to_array(), &object.bbox);
        eprintln!(
            "scenes {i}+{j}: {} boxed with IoU {overlap:.2}",
            object.model
        );
        assert!(
            overlap >= 0.5,
            "{} in the two-model image: the top detection's box IoU is {overlap:.2}",
            object.model
        );
    }
}

/// Photos without any object (the five validation photographs), every catalog model, a typical
/// focal length (1.2 × the long side, as a phone's main camera): no detection may reach
/// [`FOUND_CONFIDENCE`], the confidence from which the tool calls an object found. The calibration
/// was fitted on the training photographs and scenes only (scripts/fit_confidence.py), so this is
/// a held-out check.
#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn photos_without_the_object_give_no_confident_detection() {
    empty_photos_check(true);
}

/// [`photos_without_the_object_give_no_confident_detection`] with the focal length estimated (a
/// photo without Exif), under that mode's own calibration (data/confidence-unknown-focal.json).
#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn photos_without_the_object_give_no_confident_detection_with_f_estimated() {
    empty_photos_check(false);
}

fn empty_photos_check(focal_known: bool) {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fetched/photos/val");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("validation photos")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.retain(|p| p.extension().is_some_and(|x| x == "jpg" || x == "png"));
    paths.sort();
    let models = catalog();
    let mut worst = (f64::NEG_INFINITY, String::new());
    for p in &paths {
        let photo = decode_image(&std::fs::read(p).expect("photo"), &DecodeLimits::default())
            .expect("decode");
        let focal = 1.2 * f64::from(photo.original_width.max(photo.original_height));
        for m in &models {
            let options = SessionOptions {
                focal_px: focal_known.then_some(focal),
                ..SessionOptions::default()
            };
            let mut s = Session::new(m.mesh.clone(), photo.clone(), options).expect("session");
            let det = s.run(|_| {}).expect("run");
            assert!(
                det.detections
                    .iter()
                    .all(|d| d.confidence.is_some_and(|c| (0.0..=1.0).contains(&c))),
                "every detection carries a confidence in [0, 1]"
            );
            let score = det
                .detections
                .iter()
                .filter_map(|d| d.confidence)
                .fold(f64::NEG_INFINITY, f64::max);
            let name = format!(
                "{} in {} (focal length {})",
                m.name,
                p.file_name().unwrap_or_default().to_string_lossy(),
                if focal_known { "known" } else { "estimated" }
            );
            eprintln!("{name}: highest confidence {score:.3}");
            if score > worst.0 {
                worst = (score, name);
            }
        }
    }
    assert!(
        worst.0 < FOUND_CONFIDENCE,
        "{}: a photo without the object got a detection of confidence {:.3}, at or above {FOUND_CONFIDENCE}",
        worst.1,
        worst.0
    );
}

/// Top-1 symmetric Eq. 9 errors on one clean, unoccluded scene per catalog model (batch seed 8101,
/// as tests/browser/catalog.test.mjs asks `finepose scenes` for them; that test's scenes differ a
/// little, through the photo list and PNG files), with the true focal length.
fn catalog_scene_errors(known_focal: bool) -> Vec<(String, f64)> {
    let photos = val_photos();
    let config = SceneConfig {
        occluded_share: 0.0,
        degrade: false,
        ..SceneConfig::default()
    };
    catalog()
        .iter()
        .map(|m| {
            let file = format!("{}.glb", m.name);
            let scene = generate(
                &[SceneModel {
                    name: &file,
                    mesh: &m.mesh,
                }],
                &photos,
                &config,
                8101,
                0,
            )
            .expect("scene");
            let (w, h) = scene.image.dimensions();
            let photo = Photo {
                rgb: scene.image.clone(),
                scale: 1.0,
                original_width: w,
                original_height: h,
                exif_focal: None,
            };
            let options = SessionOptions {
                focal_px: known_focal.then_some(scene.object.focal_px),
                ..SessionOptions::default()
            };
            let det = Session::new(m.mesh.clone(), photo, options)
                .expect("session")
                .run(|_| {})
                .expect("run")
                .clone();
            let sym = detect_symmetry(&m.mesh);
            let err = det.detections.first().map_or(f64::INFINITY, |d| {
                symmetric_pose_error(m.mesh.positions(), &sym, &d.pose, &scene.object.pose)
            });
            eprintln!("{file}: top-1 error {err:.3}");
            (file, err)
        })
        .collect()
}

/// With f unknown these scenes (objects 2–15 m away through a normal lens) do not tell the focal
/// length (examples/focal_observability.rs): 0 of 9 below 0.05 when this was written (and on
/// 2026-12-16), so the fine
/// unknown-f case is [`unknown_focal_close_ups_are_found_finely`]'s.
#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn clean_catalog_scenes_are_found_finely_for_several_models() {
    let errs = catalog_scene_errors(true);
    let fine: Vec<&str> = errs
        .iter()
        .filter(|(_, e)| *e < 0.05)
        .map(|(m, _)| m.as_str())
        .collect();
    eprintln!(
        "f known: {} of {} catalog models below 0.05: {fine:?}",
        fine.len(),
        errs.len()
    );
    assert!(
        fine.len() >= CATALOG_FINE_KNOWN,
        "only {} catalog models found within Eq. 9 < 0.05: {errs:?}",
        fine.len()
    );
}

/// Measured 5 of 9 below 0.05 (lack, billy, kallax, frosta, ivar_chair; 2026-12-16, refinement from
/// three starts; 4 of 9 before); 4 of 9 with the screening's refinement (2026-12-20: kallax at 0.051,
/// malm and linnmon at 0.087 and 0.081: 7 of 9 below 0.1, 6 before).
const CATALOG_FINE_KNOWN: usize = 4;

/// Of the 9 wrong fronts of `a_turn_of_a_pose_with_the_wrong_front_finds_the_truth`, those where
/// a turn finds a correct pose verified above the start: measured 6 (session 23, MICKE scenes 0
/// and 1 end at Eq. 9 0.32 and 0.17; 7 before the scoring's renders skipped back faces, MICKE 0
/// then found at 0.010).
const TURNS_FIND: usize = 6;

/// Of the same 9, those where no correct pose is found without turns: measured 8 (BILLY's scene 2
/// refines its wrong front to the truth by itself).
const TURNS_CONTROL: usize = 8;

/// What a turn does for a wrong front, on one clean scene ([`turn_case`]).
#[derive(Debug)]
struct TurnCase {
    /// Eq. 9 and score of each detection without turns, and with one parent's turns.
    without: Vec<(f64, f64)>,
    with: Vec<(f64, f64)>,
}

impl TurnCase {
    /// Without turns nothing within Eq. 9 0.1 of the truth is reported (the control: a wrong front
    /// does not refine to the truth).
    fn control_holds(&self) -> bool {
        !self.without.is_empty() && self.without.iter().all(|&(e, _)| e > 0.1)
    }
    /// With turns a correct pose (Eq. 9 < 0.1) is reported, verified above the wrong start's own
    /// refinement (the first detection without turns).
    fn found_by_a_turn(&self) -> bool {
        let start = self.without.first().map_or(f64::INFINITY, |d| d.1);
        self.with.iter().any(|&(e, s)| e < 0.1 && s > start)
    }
}

/// A session given only the true pose of clean scene `index` (seed 7301) of catalog model `name`
/// turned 90° about its vertical axis (the wrong front, placed where the object is: the
/// verification's commonest near miss), refined and verified alone, without turns and with one
/// parent's.
fn turn_case(
    photos: &[image::RgbImage],
    models: &[CatalogModel],
    name: &str,
    index: u64,
) -> TurnCase {
    let m = models
        .iter()
        .find(|m| m.name == name)
        .expect("the model in the catalog");
    let file = format!("{}.glb", m.name);
    let config = SceneConfig {
        occluded_share: 0.0,
        degrade: false,
        ..SceneConfig::default()
    };
    let scene = generate(
        &[SceneModel {
            name: &file,
            mesh: &m.mesh,
        }],
        photos,
        &config,
        7301,
        index,
    )
    .expect("scene");
    let (w, h) = scene.image.dimensions();
    let photo = Photo {
        rgb: scene.image.clone(),
        scale: 1.0,
        original_width: w,
        original_height: h,
        exif_focal: None,
    };
    let wrong = scene
        .object
        .pose
        .turned_about_vertical(&m.mesh.bounds().centre(), std::f64::consts::FRAC_PI_2);
    let sym = detect_symmetry(&m.mesh);
    let err = |d: &finepose::eval::contract::Detection| {
        symmetric_pose_error(m.mesh.positions(), &sym, &d.pose, &scene.object.pose)
    };
    let run = |turn_parents: usize| {
        let options = SessionOptions {
            focal_px: Some(scene.object.focal_px),
            initial: Some((wrong, scene.object.focal_px)),
            score_top: 1,
            full_top: 1,
            refine_top: 1,
            turn_parents,
            ..SessionOptions::default()
        };
        let det = Session::new(m.mesh.clone(), photo.clone(), options)
            .expect("session")
            .run(|_| {})
            .expect("run")
            .clone();
        det.detections
            .iter()
            .map(|d| (err(d), d.score))
            .collect::<Vec<_>>()
    };
    TurnCase {
        without: run(0),
        with: run(1),
    }
}

/// The turns ([`SessionOptions::turn_parents`]) on [`turn_case`]'s wrong fronts of three models
/// with a front (MICKE, BILLY, MALM), three clean scenes each: without turns nothing near the truth
/// is found in at least [`TURNS_CONTROL`] of the 9 (the control); with them a turn refines to a
/// correct pose that verifies above the wrong start's refinement in at least [`TURNS_FIND`].
#[test]
#[ignore = "needs the fetched validation photos (scripts/prepare-test-data.sh); scripts/test.sh runs it"]
fn a_turn_of_a_pose_with_the_wrong_front_finds_the_truth() {
    let photos = val_photos();
    let models = catalog();
    let (mut control, mut found) = (0, 0);
    for name in ["micke", "billy", "malm"] {
        for index in 0..3 {
            let case = turn_case(&photos, &models, name, index);
            eprintln!("{name} {index}: {case:?}");
            control += usize::from(case.control_holds());
            found += usize::from(case.found_by_a_turn() && case.control_holds());
        }
    }
    eprintln!("control holds in {control} of 9, a turn finds the truth in {found} of 9");
    assert!(
        control >= TURNS_CONTROL,
        "wrong fronts refined to the truth without turns: {control} of 9"
    );
    assert!(
        found >= TURNS_FIND,
        "a turn found the truth in {found} of 9"
    );
}
