//! Every generated scene's ground truth re-rendered by the rasterizer matches its saved mask, the
//! scene is the same alone or in a batch, and the camera ranges of the issue hold.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::eval::scenes::{SceneConfig, SceneModel, generate, generate_group, mask_bbox};
use finepose::geometry::{Point3, Vector3};
use finepose::model::catalog::{CatalogModel, catalog};
use finepose::{Camera, Intrinsics};

/// The catalog models' file names, as scenes name them.
fn file_names(cat: &[CatalogModel]) -> Vec<String> {
    cat.iter().map(|m| format!("{}.glb", m.name)).collect()
}

/// The catalog as the scene generator takes it, named by `names` ([`file_names`]).
fn scene_models<'a>(cat: &'a [CatalogModel], names: &'a [String]) -> Vec<SceneModel<'a>> {
    cat.iter()
        .zip(names)
        .map(|(m, name)| SceneModel {
            name,
            mesh: &m.mesh,
        })
        .collect()
}

/// Background "photographs" made in code (the real ones are fetched by the test command; this test
/// must not depend on them).
fn backgrounds() -> Vec<image::RgbImage> {
    finepose::eval::scenes::fixture::synthetic_backgrounds()
}

#[test]
fn scenes_match_their_ground_truth_for_every_catalog_model() {
    let cat = catalog();
    let names = file_names(&cat);
    let bgs = backgrounds();
    let config = SceneConfig::default();
    for (i, (m, name)) in cat.iter().zip(&names).enumerate() {
        // One model per batch so every model is covered; several seeds per model.
        let models = [SceneModel {
            name,
            mesh: &m.mesh,
        }];
        for index in 0..3u64 {
            let scene = generate(&models, &bgs, &config, 100 + i as u64, index).expect("scene");
            let o = &scene.object;
            let (w, h) = (scene.image.width(), scene.image.height());
            assert_eq!((w, h), (640, 480));
            // Camera ranges.
            assert!(
                (500.0..=1200.0).contains(&o.focal_px),
                "focal {}",
                o.focal_px
            );
            let cam = Camera {
                intrinsics: Intrinsics::new(o.focal_px, w, h).expect("valid"),
                pose: o.pose,
            };
            let r = finepose::render::render(&m.mesh, &cam);
            let full: Vec<u8> = r.face.iter().map(|&f| u8::from(f != u32::MAX)).collect();
            let inter = full
                .iter()
                .zip(&scene.full_mask)
                .filter(|(a, b)| **a == 1 && **b == 1)
                .count();
            let union = full
                .iter()
                .zip(&scene.full_mask)
                .filter(|(a, b)| **a == 1 || **b == 1)
                .count();
            let iou = inter as f64 / union.max(1) as f64;
            assert!(iou >= 0.98, "{name} scene {index}: IoU {iou}");
            // The object is wholly inside the frame, 100-400 px tall (projected box of the mesh).
            let b = mask_bbox(&full, w as usize).expect("visible");
            assert!(
                b[0] > 0.0 && b[1] > 0.0 && b[2] < w as f64 && b[3] < h as f64,
                "{name}: {b:?} touches the border"
            );
            assert!(
                b[3] - b[1] <= 400.0 + 1.0,
                "{name}: {} px tall",
                b[3] - b[1]
            );
            // Visible mask within the full mask; bbox and visible fraction consistent with it.
            assert!(
                scene
                    .visible_mask
                    .iter()
                    .zip(&scene.full_mask)
                    .all(|(v, f)| v <= f)
            );
            let vis = scene.visible_mask.iter().filter(|&&v| v == 1).count() as f64;
            let all = scene.full_mask.iter().filter(|&&v| v == 1).count() as f64;
            assert!((o.visible_fraction - vis / all).abs() < 1e-12);
            assert_eq!(
                Some([o.bbox[0], o.bbox[1], o.bbox[2], o.bbox[3]]),
                mask_bbox(&scene.visible_mask, w as usize)
            );
            if scene.notes.occluder.is_none() {
                assert_eq!(o.visible_fraction, 1.0);
            }
        }
    }
}

#[test]
fn a_scene_is_the_same_alone_or_in_a_batch_and_seeds_differ() {
    let cat = catalog();
    let names = file_names(&cat);
    let models = scene_models(&cat, &names);
    let bgs = backgrounds();
    let c = SceneConfig::default();
    let batch: Vec<_> = (0..3)
        .map(|i| generate(&models, &bgs, &c, 7, i).expect("scene"))
        .collect();
    let alone = generate(&models, &bgs, &c, 7, 2).expect("scene");
    assert_eq!(alone.image, batch[2].image);
    assert_eq!(alone.object, batch[2].object);
    assert_ne!(batch[0].image, batch[1].image);
    let other_seed = generate(&models, &bgs, &c, 8, 2).expect("scene");
    assert_ne!(other_seed.object.pose, alone.object.pose);
}

#[test]
fn a_third_of_scenes_are_occluded_hiding_10_to_60_percent() {
    let cat = catalog();
    let names = file_names(&cat);
    let models = scene_models(&cat, &names);
    let bgs = backgrounds();
    let c = SceneConfig {
        degrade: false,
        ..SceneConfig::default()
    };
    let scenes: Vec<_> = (0..30)
        .map(|i| generate(&models, &bgs, &c, 3, i).expect("scene"))
        .collect();
    let occluded: Vec<_> = scenes
        .iter()
        .filter(|s| s.notes.occluder.is_some())
        .collect();
    assert!(
        (5..=16).contains(&occluded.len()),
        "{} of 30 occluded",
        occluded.len()
    );
    for s in occluded {
        let hidden = 1.0 - s.object.visible_fraction;
        assert!((0.1..=0.6).contains(&hidden), "hidden {hidden}");
    }
}

#[test]
fn group_scenes_place_each_object_apart_on_one_floor_with_exact_truth() {
    let cat = catalog();
    let names = file_names(&cat);
    let models = scene_models(&cat, &names);
    let bgs = backgrounds();
    let config = SceneConfig::default();
    for index in 0..6u64 {
        let scene = generate_group(&models, &bgs, &config, 31, index, 2).expect("scene");
        let (w, h) = (scene.image.width(), scene.image.height());
        let [a, b] = &scene.objects[..] else {
            panic!("{} objects", scene.objects.len())
        };
        assert_ne!(a.model, b.model, "scene {index}: two different models");
        assert_eq!(a.focal_px, b.focal_px, "one camera");
        // One floor: the same up in the camera, and the second's origin on the first's floor (y = 0).
        let up = |o: &finepose::eval::scenes::SceneObject| o.pose.apply_vector(&Vector3::y());
        assert!((up(a) - up(b)).norm() < 1e-9, "scene {index}: one up");
        let origin_b = a.pose.unapply(&Point3::from(b.pose.translation));
        assert!(origin_b.y.abs() < 1e-9, "scene {index}: {origin_b:?}");
        let mut union = vec![0u8; (w * h) as usize];
        let mut boxes = Vec::new();
        for o in &scene.objects {
            let mesh = &cat[names
                .iter()
                .position(|n| *n == o.model)
                .expect("a catalog model")]
            .mesh;
            let cam = Camera {
                intrinsics: Intrinsics::new(o.focal_px, w, h).expect("valid"),
                pose: o.pose,
            };
            let own: Vec<u8> = finepose::render::render(mesh, &cam)
                .face
                .iter()
                .map(|&f| u8::from(f != u32::MAX))
                .collect();
            let bbox = mask_bbox(&own, w as usize).expect("in sight");
            assert_eq!(
                o.bbox, bbox,
                "scene {index} {}: the box of its pixels",
                o.model
            );
            assert!(
                bbox[0] > 0.0 && bbox[1] > 0.0 && bbox[2] < w as f64 && bbox[3] < h as f64,
                "{}: {bbox:?} touches the border",
                o.model
            );
            assert_eq!(o.visible_fraction, 1.0);
            for (u, v) in union.iter_mut().zip(&own) {
                *u |= v;
            }
            boxes.push(bbox);
        }
        assert_eq!(
            union, scene.mask,
            "scene {index}: the mask is the objects' union"
        );
        // Apart (the generator keeps the projected boxes of the meshes' corners more than 8 px apart,
        // so the boxes of their pixels, within half a pixel of those, more than 7): none hides the other.
        let (p, q) = (boxes[0], boxes[1]);
        let gap = (p[0] - q[2])
            .max(q[0] - p[2])
            .max(p[1] - q[3])
            .max(q[1] - p[3]);
        assert!(
            gap > 7.0,
            "scene {index}: boxes {p:?} and {q:?} {gap} px apart"
        );
        // A pure function of (seed, index).
        let again = generate_group(&models, &bgs, &config, 31, index, 2).expect("scene");
        assert_eq!(again.image, scene.image);
        assert_eq!(again.objects, scene.objects);
    }
}
