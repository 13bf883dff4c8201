//! The global score on hand cases whose answer is known: rendered scenes over a synthetic
//! background (no fetched photos needed), features at the truth against shifted poses, exact
//! values on constructed photos, and the refinement's convergence.

use finepose::eval::metric::pose_error;
use finepose::eval::scenes::{SceneConfig, SceneModel, generate};
use finepose::geometry::camera::ModelToCamera;
use finepose::geometry::{Point2, Vector3, axis_angle};
use finepose::image::canny::EdgeMap;
use finepose::image::distance::distance_transform;
use finepose::image::hog::hog;
use finepose::image::superpixels::Superpixels;
use finepose::render::{EdgeOptions, Renderer, render};
use finepose::rng::Pcg32;
use finepose::score::features::{CHAMFER_INDEX, GlobalScorer, Proposal, window};
use finepose::score::image_side::FINE_SBIN;
use finepose::score::refine::{RefineOptions, refine_pose};
use finepose::score::{LinearSvm, PhotoFeatures};

/// A smooth, low-contrast textured background (so the object's edges dominate but the photo is not flat).
#[allow(
    clippy::approx_constant,
    reason = "6.28 is the range of the random phases; TAU would change every draw and the background"
)]
fn background(seed: u64) -> image::RgbImage {
    let mut rng = Pcg32::new(seed, 3);
    let (w, h) = (640u32, 480u32);
    let phase: Vec<f64> = (0..6).map(|_| rng.uniform(0.0, 6.28)).collect();
    image::RgbImage::from_fn(w, h, |x, y| {
        let (fx, fy) = (x as f64 / 90.0, y as f64 / 70.0);
        let v = 120.0
            + 25.0 * (fx + phase[0]).sin() * (fy + phase[1]).cos()
            + 10.0 * (0.5 * fx - fy + phase[2]).sin();
        image::Rgb([v as u8, (v * 0.95) as u8, (v * 0.9) as u8])
    })
}

fn scene(model: &str, index: u64) -> (finepose::Mesh, finepose::eval::scenes::Scene) {
    let m = finepose::model::catalog::by_name(model).unwrap();
    let config = SceneConfig {
        supersample: 1,
        occluded_share: 0.0,
        degrade: false,
        ..SceneConfig::default()
    };
    let name = format!("{model}.glb");
    let s = generate(
        &[SceneModel {
            name: &name,
            mesh: &m.mesh,
        }],
        &[background(index)],
        &config,
        11,
        index,
    )
    .unwrap();
    (m.mesh, s)
}

fn shifted(mesh: &finepose::Mesh, c: &Proposal, dx: f64, dy: f64) -> Proposal {
    let k = c.camera(640, 480).unwrap().intrinsics;
    let anchor = mesh.bounds().centre();
    let px = k.project(&c.pose.apply(&anchor)).unwrap();
    Proposal {
        pose: c
            .pose
            .shifted_to_pixel(&k, &anchor, &Point2::new(px.x + dx, px.y + dy)),
        focal_px: c.focal_px,
    }
}

#[test]
fn the_truth_beats_a_ten_pixel_shift_feature_by_feature() {
    let svm = LinearSvm::shipped().unwrap();
    for (model, index) in [("lack", 0), ("kallax", 1), ("micke", 2)] {
        let (mesh, s) = scene(model, index);
        let photo = PhotoFeatures::new(&s.image).unwrap();
        let truth = Proposal {
            pose: s.object.pose,
            focal_px: s.object.focal_px,
        };
        let mut g = GlobalScorer::new();
        let ft = g.features(&mesh, &photo, &truth, 0).unwrap();
        for (dx, dy) in [(10.0, 0.0), (0.0, -10.0), (-7.0, 7.0)] {
            let fs = g
                .features(&mesh, &photo, &shifted(&mesh, &truth, dx, dy), 0)
                .unwrap();
            assert!(ft[0] > fs[0], "{model}: hog_cos {} vs {}", ft[0], fs[0]);
            assert!(
                ft[1] > fs[1],
                "{model}: hog_cos_masked {} vs {}",
                ft[1],
                fs[1]
            );
            assert!(ft[2] > fs[2], "{model}: region {} vs {}", ft[2], fs[2]);
            for k in 0..4 {
                assert!(
                    ft[CHAMFER_INDEX + k] < fs[CHAMFER_INDEX + k],
                    "{model}: chamfer {k} {} vs {}",
                    ft[CHAMFER_INDEX + k],
                    fs[CHAMFER_INDEX + k]
                );
            }
            assert!(ft[7] > fs[7], "{model}: texture {} vs {}", ft[7], fs[7]);
            assert!(
                svm.score(&ft).unwrap() > svm.score(&fs).unwrap(),
                "{model}: SVM score"
            );
        }
        // The f_corr slot.
        let f3 = g.features(&mesh, &photo, &truth, 3).unwrap();
        assert_eq!(&f3[8..], &[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    }
}

#[test]
fn identical_edge_maps_have_zero_chamfer_and_one_superpixel_has_region_one() {
    let (mesh, s) = scene("lack", 3);
    let truth = Proposal {
        pose: s.object.pose,
        focal_px: s.object.focal_px,
    };
    let cam = truth.camera(640, 480).unwrap();
    let full = render(&mesh, &cam);
    let base = PhotoFeatures::new(&s.image).unwrap();
    // The photo's edges replaced by the render's own edge map; its superpixels by the render mask.
    let edges = EdgeMap::from_raw(640, 480, full.edge_map(&EdgeOptions::default()).data).unwrap();
    let mask = full.mask();
    let labels: Vec<u32> = mask.data.iter().map(|&m| u32::from(m != 0)).collect();
    let inside = labels.iter().filter(|&&l| l == 1).count() as u32;
    let sp = Superpixels {
        width: 640,
        height: 480,
        labels,
        count: 2,
        sizes: vec![640 * 480 - inside, inside],
    };
    let edge_hog = hog(&edges.to_gray(), FINE_SBIN).unwrap();
    let photo = PhotoFeatures::from_parts(
        base.gray.clone(),
        edges.clone(),
        distance_transform(&edges),
        base.gradients.clone(),
        edge_hog,
        sp,
        base.lbp.clone(),
    )
    .unwrap();
    let f = GlobalScorer::new()
        .features(&mesh, &photo, &truth, 0)
        .unwrap();
    for k in 0..4 {
        assert_eq!(f[CHAMFER_INDEX + k], 0.0, "chamfer {k}");
    }
    assert_eq!(f[2], 1.0, "region");
    assert!(
        f[0] > 0.999,
        "identical edge maps give a HOG cosine of 1 (got {})",
        f[0]
    );
    assert!(window(&mesh, &truth, 640, 480).is_some_and(|w| w[0] % 2 == 0 && w[1] % 2 == 0));
}

#[test]
fn refine_converges_from_a_perturbed_start_on_a_clean_scene() {
    let mut renderer = Renderer::new();
    // Known weak (see the report): kallax (scene 7) and billy (scene 5) drift to Eq. 9 ≈ 0.07–0.19 from such starts.
    // Iterations 1–5 at half resolution must converge as well (the last ones at full resolution).
    for (model, index, focal, coarse) in [
        ("lack", 4, false, 0),
        ("micke", 6, false, 0),
        ("lack", 4, false, 5),
        ("micke", 6, false, 5),
    ] {
        let (mesh, s) = scene(model, index);
        let photo = PhotoFeatures::new(&s.image).unwrap();
        let truth = s.object.pose;
        let c = truth.apply(&mesh.bounds().centre()).coords;
        let r = axis_angle(&Vector3::new(0.3, 1.0, -0.2), 5.0f64.to_radians());
        let dt = Vector3::new(0.008, -0.005, 0.03) * c.z;
        let start = ModelToCamera {
            rotation: r * truth.rotation,
            translation: r * (truth.translation - c) + c + dt,
        };
        let f0 = if focal {
            s.object.focal_px * 1.04
        } else {
            s.object.focal_px
        };
        let e0 = pose_error(mesh.positions(), &start, &truth);
        assert!(e0 > 0.03, "{model}: the start must be off ({e0})");
        let opts = RefineOptions {
            refine_focal: focal,
            coarse_iterations: coarse,
            ..RefineOptions::default()
        };
        let out = refine_pose(
            &mut renderer,
            &mesh,
            &photo,
            &Proposal {
                pose: start,
                focal_px: f0,
            },
            &opts,
        )
        .unwrap();
        let e1 = pose_error(mesh.positions(), &out.candidate.pose, &truth);
        eprintln!(
            "{model} (coarse {coarse}): Eq. 9 {e0:.4} → {e1:.4} {:?} {}",
            out.termination, out.iterations
        );
        assert!(e1 < 0.01, "{model}: Eq. 9 {e0:.4} → {e1:.4} ({out:?})");
        assert!(out.cost_after <= out.cost_before);
    }
}

#[test]
fn quick_refine_moves_a_rough_start_nearer_and_measures_both_ends() {
    use finepose::score::refine::{oriented_coverage_counts, quick_refine};
    static RADII: [f32; 3] = [1.5, 3.0, 5.0];
    let mut renderer = Renderer::new();
    // All iterations at full resolution, and iterations 1–3 at half resolution (the matches and the
    // counts on the full-resolution photo): both must get nearer.
    for (model, index, coarse) in [
        ("lack", 4, 0),
        ("micke", 6, 0),
        ("lack", 4, 3),
        ("micke", 6, 3),
    ] {
        let (mesh, s) = scene(model, index);
        let photo = PhotoFeatures::new(&s.image).unwrap();
        let truth = s.object.pose;
        let c = truth.apply(&mesh.bounds().centre()).coords;
        let r = axis_angle(&Vector3::new(0.3, 1.0, -0.2), 5.0f64.to_radians());
        let start = ModelToCamera {
            rotation: r * truth.rotation,
            translation: r * (truth.translation - c) + c + Vector3::new(0.008, -0.005, 0.03) * c.z,
        };
        let start = Proposal {
            pose: start,
            focal_px: s.object.focal_px,
        };
        let opts = RefineOptions {
            max_iterations: 4,
            coarse_iterations: coarse,
            ..RefineOptions::default()
        };
        let q = quick_refine(&mut renderer, &mesh, &photo, &start, &opts, &RADII).unwrap();
        // The counts are those of a render of each end.
        assert_eq!(
            q.start_counts,
            oriented_coverage_counts(&mut renderer, &mesh, &photo, &start, &RADII),
            "{model}: start counts"
        );
        assert_eq!(
            q.end_counts,
            oriented_coverage_counts(&mut renderer, &mesh, &photo, &q.end, &RADII),
            "{model}: end counts"
        );
        let (e0, e1) = (
            pose_error(mesh.positions(), &start.pose, &truth),
            pose_error(mesh.positions(), &q.end.pose, &truth),
        );
        let cov = |counts: &Option<(Vec<usize>, usize)>| {
            counts
                .as_ref()
                .map_or(0.0, |(h, n)| h[2] as f64 / *n as f64)
        };
        eprintln!(
            "{model} (coarse {coarse}): Eq. 9 {e0:.4} → {e1:.4}, coverage at 5 px {:.2} → {:.2}",
            cov(&q.start_counts),
            cov(&q.end_counts)
        );
        assert!(e1 < 0.6 * e0, "{model}: Eq. 9 {e0:.4} → {e1:.4}");
        assert!(
            cov(&q.end_counts) > cov(&q.start_counts) + 0.1,
            "{model}: coverage at 5 px did not rise"
        );
    }
}

#[test]
fn outline_contrast_separates_an_outline_on_the_object_from_one_across_it() {
    use finepose::render::Mask;
    use finepose::score::contrast::{ColourBins, outline_contrast};
    // A red rectangle on a blue photo; masks over a 200 × 150 window at the photo's origin.
    let photo = image::RgbImage::from_fn(200, 150, |x, y| {
        if (70..130).contains(&x) && (50..90).contains(&y) {
            image::Rgb([200, 40, 30])
        } else {
            image::Rgb([30, 60, 190])
        }
    });
    let rect = |x0: u32, y0: u32| Mask {
        width: 200,
        height: 150,
        data: (0..150u32)
            .flat_map(|y| {
                (0..200u32).map(move |x| {
                    u8::from((x0..x0 + 60).contains(&x) && (y0..y0 + 40).contains(&y))
                })
            })
            .collect(),
    };
    let on = outline_contrast(&photo, &ColourBins::new(&photo), &rect(70, 50), [0, 0]);
    assert!(
        on[0] > 0.99 && on[1] > 0.99,
        "disjoint colours on the two sides: χ² {on:?}"
    );
    assert!(on[2] > 0.95, "a colour step all along the outline: {on:?}");

    // Shifted by half its width, the outline cuts across the rectangle: mixed bands, fewer steps.
    let across = outline_contrast(&photo, &ColourBins::new(&photo), &rect(100, 50), [0, 0]);
    assert!(
        across[0] < 0.7 * on[0] && across[1] < 0.7 * on[1],
        "{across:?} vs {on:?}"
    );
    assert!(across[2] < 0.8 * on[2], "{across:?} vs {on:?}");
    // On the flat background nothing changes; an empty mask gives zeros.
    assert_eq!(
        outline_contrast(&photo, &ColourBins::new(&photo), &rect(5, 100), [0, 0])[..3],
        [0.0, 0.0, 0.0]
    );
    assert_eq!(
        outline_contrast(
            &photo,
            &ColourBins::new(&photo),
            &Mask {
                width: 200,
                height: 150,
                data: vec![0; 200 * 150]
            },
            [0, 0]
        ),
        [0.0; 3]
    );
    // The same mask over a window that starts at the rectangle's corner reads the same pixels.
    let window = Mask {
        width: 100,
        height: 80,
        data: (0..80u32)
            .flat_map(|y| {
                (0..100u32).map(move |x| u8::from((20..80).contains(&x) && (20..60).contains(&y)))
            })
            .collect(),
    };
    let moved = outline_contrast(&photo, &ColourBins::new(&photo), &window, [50, 30]);
    assert!(moved[0] > 0.99 && moved[2] > 0.95, "{moved:?}");
}

#[test]
fn the_true_pose_has_more_outline_contrast_than_a_shifted_one() {
    use finepose::score::contrast::{ColourBins, pose_contrast};
    let mut renderer = Renderer::new();
    for (model, index) in [("lack", 0), ("kallax", 1), ("micke", 2)] {
        let (mesh, s) = scene(model, index);
        let truth = Proposal {
            pose: s.object.pose,
            focal_px: s.object.focal_px,
        };
        let bins = ColourBins::new(&s.image);
        let ct = pose_contrast(&mut renderer, &mesh, &s.image, &bins, &truth);
        for (dx, dy) in [(10.0, 0.0), (0.0, -10.0), (-7.0, 7.0)] {
            let cs = pose_contrast(
                &mut renderer,
                &mesh,
                &s.image,
                &bins,
                &shifted(&mesh, &truth, dx, dy),
            );
            assert!(
                ct[0] > cs[0],
                "{model}: thin-band χ² {} vs {}",
                ct[0],
                cs[0]
            );
            assert!(
                ct[2] > cs[2],
                "{model}: colour steps {} vs {}",
                ct[2],
                cs[2]
            );
        }
    }
}
