//! `finepose train svm`: learn the weights of the global score (Eq. 1) from synthetic scenes.
//!
//! Until RANSAC candidates exist, each scene's candidates are perturbations of its ground-truth pose
//! ([`perturbations`]); a candidate is positive when its symmetry-aware Eq. 9 error is below 0.1
//! (a symmetric model's turned pose looks identical, so it must not be a negative). C is chosen on a
//! held-back quarter of the training scenes (every 4th scene) by the fraction of scenes whose
//! top-scored candidate is correct; the final weights are refit on all training scenes. With
//! `--val DIR` the same ranking figures are measured on validation scenes, and the refinement is
//! measured from starts at Eq. 9 errors of 0.05–0.2.

use finepose::eval::EvalModel;
use finepose::eval::contract::read_ground_truth;
use finepose::eval::dataset::ground_truth_files;
use finepose::eval::symmetry::symmetric_pose_error;
use finepose::geometry::camera::{Intrinsics, ModelToCamera, Orbit};
use finepose::geometry::{Point2, Point3, Vector3, exp_so3};
use finepose::render::Renderer;
use finepose::rng::Pcg32;
use finepose::score::PhotoFeatures;
use finepose::score::features::{FEATURE_NAMES, GlobalScorer, Proposal};
use finepose::score::refine::{RefineOptions, refine_and_keep_better, refine_pose};
use finepose::score::svm::{LinearSvm, SvmParams};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `finepose train svm`.
#[derive(clap::Args)]
pub struct SvmArgs {
    /// Training scenes (made by `finepose scenes` over the training backgrounds).
    #[arg(long)]
    scenes: PathBuf,
    /// Where to write the weights (JSON).
    #[arg(long, default_value = "data/svm.json")]
    out: PathBuf,
    /// Validation scenes (other backgrounds, other seed): ranking and refinement figures.
    #[arg(long)]
    val: Option<PathBuf>,
    /// Seed of the perturbations and of the solver.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Write the figures as JSON here too.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Refinement starts per validation scene.
    #[arg(long, default_value_t = 2)]
    refine_starts: u32,
    /// Also train on the candidates the detector itself proposes (RANSAC, then scored), run with the
    /// true focal length on every scene: the distribution the score must rank at detection time.
    #[arg(long)]
    session_candidates: bool,
}

/// One scene with its photo features and ground truth.
struct LoadedScene {
    photo: PhotoFeatures,
    rgb: image::RgbImage,
    truth: Proposal,
    model: String,
}

/// The candidates of one scene, their features and their errors.
struct SceneRows {
    x: Vec<Vec<f64>>,
    err: Vec<f64>,
}

fn load_scenes(
    dir: &Path,
    models: &mut BTreeMap<String, (finepose::Mesh, EvalModel)>,
    timing: &mut Vec<f64>,
) -> Result<Vec<LoadedScene>, String> {
    let mut out = Vec::new();
    for path in ground_truth_files(dir).map_err(|e| e.to_string())? {
        let bytes =
            std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let gt =
            read_ground_truth(&bytes, &path.display().to_string()).map_err(|e| e.to_string())?;
        let Some(o) = gt.objects.first() else {
            continue;
        };
        if !models.contains_key(&o.model) {
            let mesh = crate::load_mesh(&dir.join("models").join(&o.model))?;
            let em = EvalModel::from_mesh(&mesh, None);
            models.insert(o.model.clone(), (mesh, em));
        }
        let img_path = dir.join("images").join(&gt.image);
        let rgb = crate::read_photo(&img_path)?;
        let t0 = Instant::now();
        let photo = PhotoFeatures::new(&rgb).map_err(|e| format!("{}: {e}", img_path.display()))?;
        timing.push(t0.elapsed().as_secs_f64() * 1e3);
        out.push(LoadedScene {
            photo,
            rgb,
            truth: Proposal {
                pose: o.pose,
                focal_px: o.focal_px,
            },
            model: o.model.clone(),
        });
        crate::progress(format_args!(
            "photo features: {} ({})",
            out.len(),
            dir.display()
        ));
    }
    crate::progress_done();
    Ok(out)
}

/// The pose turned by `angle` radians about `axis` through the camera-frame point `c`, then moved by `dt`.
fn turned(
    pose: &ModelToCamera,
    axis: &Vector3,
    angle: f64,
    c: &Vector3,
    dt: &Vector3,
) -> ModelToCamera {
    let r = finepose::geometry::axis_angle(axis, angle);
    ModelToCamera {
        rotation: r * pose.rotation,
        translation: r * (pose.translation - c) + c + dt,
    }
}

fn random_unit(rng: &mut Pcg32) -> Vector3 {
    loop {
        let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        if v.norm() > 1e-6 {
            return v.normalize();
        }
    }
}

/// 40 candidates around the truth (none equal to it): small, medium and large rotations and
/// translations, focal changes, turns about the vertical axis, wrong depth, image shifts, random poses.
pub fn perturbations(
    truth: &Proposal,
    mesh: &finepose::Mesh,
    w: u32,
    h: u32,
    rng: &mut Pcg32,
) -> Vec<Proposal> {
    let centre_m = mesh.bounds().centre();
    let c = truth.pose.apply(&centre_m).coords;
    let depth = c.z;
    let mut out = Vec::new();
    let jitter = |rng: &mut Pcg32, a: (f64, f64), d: (f64, f64)| {
        let axis = random_unit(rng);
        let angle = rng.uniform(a.0, a.1).to_radians();
        let dt = random_unit(rng) * rng.uniform(d.0, d.1) * depth;
        turned(&truth.pose, &axis, angle, &c, &dt)
    };
    for _ in 0..8 {
        out.push(Proposal {
            pose: jitter(rng, (0.3, 3.0), (0.0, 0.01)),
            focal_px: truth.focal_px,
        });
    }
    for _ in 0..8 {
        out.push(Proposal {
            pose: jitter(rng, (3.0, 10.0), (0.01, 0.04)),
            focal_px: truth.focal_px,
        });
    }
    for _ in 0..6 {
        out.push(Proposal {
            pose: jitter(rng, (10.0, 45.0), (0.02, 0.15)),
            focal_px: truth.focal_px,
        });
    }
    for _ in 0..4 {
        // Focal change with the object moved along its ray so that it keeps its image size.
        let s = rng.uniform(0.7, 1.4);
        let p = jitter(rng, (0.0, 1.0), (0.0, 0.0));
        out.push(Proposal {
            pose: ModelToCamera {
                translation: p.translation + c * (s - 1.0),
                ..p
            },
            focal_px: truth.focal_px * s,
        });
    }
    let up = truth.pose.apply_vector(&Vector3::y());
    for k in 1..=4 {
        let angle = if k < 4 {
            k as f64 * std::f64::consts::FRAC_PI_2
        } else {
            rng.uniform(20.0, 60.0).to_radians()
        };
        let small = jitter(rng, (0.0, 1.0), (0.0, 0.003));
        out.push(Proposal {
            pose: turned(&small, &up, angle, &c, &Vector3::zeros()),
            focal_px: truth.focal_px,
        });
    }
    for s in [0.75, 1.3, rng.uniform(0.85, 1.15)] {
        out.push(Proposal {
            pose: ModelToCamera {
                translation: truth.pose.translation + c * (s - 1.0),
                ..truth.pose
            },
            focal_px: truth.focal_px,
        });
    }
    let k = Intrinsics {
        focal_px: truth.focal_px,
        width: w,
        height: h,
    };
    let anchor = Point3::from(centre_m.coords);
    for _ in 0..3 {
        let Some(px) = k.project(&truth.pose.apply(&anchor)) else {
            continue;
        };
        let shift = random_unit(rng).xy().normalize() * rng.uniform(10.0, 40.0);
        out.push(Proposal {
            pose: truth
                .pose
                .shifted_to_pixel(&k, &anchor, &Point2::from(px.coords + shift)),
            focal_px: truth.focal_px,
        });
    }
    for _ in 0..4 {
        let orbit = Orbit {
            elevation_deg: rng.uniform(5.0, 45.0),
            azimuth_deg: rng.uniform(-180.0, 180.0),
            roll_deg: rng.uniform(-4.0, 4.0),
            distance_m: depth * rng.uniform(0.8, 1.25),
            target: anchor,
        };
        let px = Point2::new(
            rng.uniform(0.2, 0.8) * w as f64,
            rng.uniform(0.2, 0.8) * h as f64,
        );
        out.push(Proposal {
            pose: ModelToCamera::look_at(&orbit).shifted_to_pixel(&k, &anchor, &px),
            focal_px: truth.focal_px,
        });
    }
    out
}

fn rows_of(
    scenes: &[LoadedScene],
    models: &BTreeMap<String, (finepose::Mesh, EvalModel)>,
    seed: u64,
    g_ms: &mut Vec<f64>,
    session: bool,
) -> Result<Vec<SceneRows>, String> {
    let mut scorer = GlobalScorer::new();
    let mut out = Vec::new();
    for (i, s) in scenes.iter().enumerate() {
        let (mesh, em) = models.get(&s.model).ok_or("model lost")?;
        let mut rng = Pcg32::new(seed, i as u64);
        let cands = perturbations(&s.truth, mesh, s.photo.width, s.photo.height, &mut rng);
        let mut rows = SceneRows {
            x: Vec::new(),
            err: Vec::new(),
        };
        for c in &cands {
            let t0 = Instant::now();
            let f = scorer
                .features(mesh, &s.photo, c, 0)
                .map_err(|e| e.to_string())?;
            g_ms.push(t0.elapsed().as_secs_f64() * 1e3);
            rows.x.push(f.to_vec());
            rows.err.push(symmetric_pose_error(
                &em.vertices,
                &em.symmetry,
                &c.pose,
                &s.truth.pose,
            ));
        }
        if session {
            let (w, h) = s.rgb.dimensions();
            let photo = finepose::image::decode::Photo {
                rgb: s.rgb.clone(),
                scale: 1.0,
                original_width: w,
                original_height: h,
                exif_focal: None,
            };
            // The candidates G(P) scores before refinement, as the SVM was trained on: no turns.
            let options = finepose::session::SessionOptions {
                focal_px: Some(s.truth.focal_px),
                seed: seed ^ i as u64,
                turn_parents: 0,
                ..Default::default()
            };
            let mut session = finepose::session::Session::new(mesh.clone(), photo, options)
                .map_err(|e| e.to_string())?;
            session.run(|_| {}).map_err(|e| e.to_string())?;
            for c in session.scored() {
                rows.x.push(c.features.clone());
                rows.err.push(symmetric_pose_error(
                    &em.vertices,
                    &em.symmetry,
                    &c.proposal.pose,
                    &s.truth.pose,
                ));
            }
        }
        out.push(rows);
        crate::progress(format_args!("features: scene {}/{}", i + 1, scenes.len()));
    }
    crate::progress_done();
    Ok(out)
}

/// Fraction of scenes whose top-scored candidate has error below 0.1 and below 0.05, and the
/// median error of the top candidates.
fn ranking(svm: &LinearSvm, sets: &[&SceneRows]) -> (f64, f64, f64) {
    let mut tops = Vec::new();
    for s in sets {
        let best =
            s.x.iter()
                .enumerate()
                .map(|(i, x)| (svm.score(x).unwrap_or(f64::NEG_INFINITY), i))
                .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a });
        tops.push(s.err[best.1]);
    }
    let n = tops.len().max(1) as f64;
    let a = tops.iter().filter(|&&e| e < 0.1).count() as f64 / n;
    let b = tops.iter().filter(|&&e| e < 0.05).count() as f64 / n;
    (a, b, finepose::eval::median(&mut tops))
}

fn fit(sets: &[&SceneRows], c: f64, seed: u64) -> Result<LinearSvm, String> {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for s in sets {
        for (r, &e) in s.x.iter().zip(&s.err) {
            x.push(r.clone());
            y.push(e < 0.1);
        }
    }
    LinearSvm::fit(
        &x,
        &y,
        &FEATURE_NAMES,
        &SvmParams {
            seed,
            ..SvmParams::default().c(c)
        },
    )
    .map_err(|e| e.to_string())
}

pub fn run_svm(a: SvmArgs) -> Result<(), String> {
    let mut models = BTreeMap::new();
    let mut photo_ms = Vec::new();
    let mut g_ms = Vec::new();
    let train = load_scenes(&a.scenes, &mut models, &mut photo_ms)?;
    let rows = rows_of(&train, &models, a.seed, &mut g_ms, a.session_candidates)?;
    let (fit_part, held): (Vec<(usize, &SceneRows)>, Vec<(usize, &SceneRows)>) =
        rows.iter().enumerate().partition(|(i, _)| i % 4 != 3);
    let fit_part: Vec<&SceneRows> = fit_part.into_iter().map(|(_, r)| r).collect();
    let held: Vec<&SceneRows> = held.into_iter().map(|(_, r)| r).collect();
    let mut best = (f64::NEG_INFINITY, f64::INFINITY, 1.0);
    let mut c_table = Vec::new();
    for c in [0.001, 0.01, 0.1, 1.0, 10.0] {
        let svm = fit(&fit_part, c, a.seed)?;
        let (t10, t05, med) = ranking(&svm, &held);
        eprintln!(
            "C = {c}: held-back top-1 < 0.1: {t10:.3}, < 0.05: {t05:.3}, median top-1 error {med:.4}"
        );
        c_table.push(
            serde_json::json!({"C": c, "top1@0.1": t10, "top1@0.05": t05, "median_top1_err": med}),
        );
        if t10 + t05 > best.0 + 1e-12 || ((t10 + t05 - best.0).abs() <= 1e-12 && med < best.1) {
            best = (t10 + t05, med, c);
        }
    }
    let all: Vec<&SceneRows> = rows.iter().collect();
    let mut svm = fit(&all, best.2, a.seed)?;
    let (tr10, tr05, trmed) = ranking(&svm, &all);
    let mut report = serde_json::json!({
        "train_scenes": a.scenes, "seed": a.seed, "C": best.2, "C_search": c_table,
        "train": {"top1@0.1": tr10, "top1@0.05": tr05, "median_top1_err": trmed},
        "candidates_per_scene": rows.first().map_or(0, |r| r.x.len()),
        "photo_features_ms_median": finepose::eval::median(&mut photo_ms.clone()),
        "g_ms_median": finepose::eval::median(&mut g_ms.clone()),
    });
    eprintln!(
        "chosen C = {}; training top-1 < 0.1: {tr10:.3}, < 0.05: {tr05:.3}",
        best.2
    );
    if let Some(val_dir) = &a.val {
        let val = load_scenes(val_dir, &mut models, &mut photo_ms)?;
        let vrows = rows_of(
            &val,
            &models,
            a.seed.wrapping_add(1000),
            &mut g_ms,
            a.session_candidates,
        )?;
        let vsets: Vec<&SceneRows> = vrows.iter().collect();
        let (v10, v05, vmed) = ranking(&svm, &vsets);
        eprintln!(
            "validation: top-1 < 0.1: {v10:.3}, < 0.05: {v05:.3}, median top-1 error {vmed:.4} ({} scenes)",
            val.len()
        );
        // Single-feature baselines for context: the best chamfer alone.
        let mut single = serde_json::Map::new();
        for (k, name) in FEATURE_NAMES.iter().enumerate().take(8) {
            let sign = if name.starts_with("chamfer") {
                -1.0
            } else {
                1.0
            };
            let mut one = svm.clone();
            one.weights = (0..FEATURE_NAMES.len())
                .map(|j| if j == k { sign } else { 0.0 })
                .collect();
            let (s10, s05, _) = ranking(&one, &vsets);
            single.insert(
                name.to_string(),
                serde_json::json!({"top1@0.1": s10, "top1@0.05": s05}),
            );
        }
        // Refinement from starts at 0.05–0.2.
        let (before, after, iter_ms, kept) =
            refine_study(&val, &models, a.seed, a.refine_starts, &svm)?;
        let mut b = before.clone();
        let mut af = after.clone();
        let frac =
            |v: &[f64], t: f64| v.iter().filter(|&&e| e < t).count() as f64 / v.len().max(1) as f64;
        eprintln!(
            "refine: {} starts, median Eq. 9 before {:.4}, after {:.4}; after < 0.05: {:.3}, < 0.02: {:.3}; {:.2} ms per iteration",
            before.len(),
            finepose::eval::median(&mut b),
            finepose::eval::median(&mut af),
            frac(&after, 0.05),
            frac(&after, 0.02),
            iter_ms
        );
        eprintln!(
            "refine, keeping the better of start and result by the SVM score: median after {:.4}, < 0.05: {:.3}",
            finepose::eval::median(&mut kept.clone()),
            frac(&kept, 0.05)
        );
        report["validation"] = serde_json::json!({
            "scenes": val_dir, "top1@0.1": v10, "top1@0.05": v05, "median_top1_err": vmed, "single_feature": single,
            "refine": {"starts": before.len(), "median_before": finepose::eval::median(&mut before.clone()),
                       "median_after": finepose::eval::median(&mut after.clone()), "after<0.05": frac(&after, 0.05),
                       "after<0.02": frac(&after, 0.02), "ms_per_iteration": iter_ms,
                       "kept_better_by_svm": {"median_after": finepose::eval::median(&mut kept.clone()), "after<0.05": frac(&kept, 0.05), "after<0.02": frac(&kept, 0.02)}}
        });
    }
    report["g_ms_median"] = serde_json::json!(finepose::eval::median(&mut g_ms.clone()));
    svm.note = format!(
        "finepose train svm --scenes {} (seed {}); C = {} chosen on every 4th training scene; positives: symmetric Eq. 9 < 0.1 among 40 perturbations of the truth per scene",
        a.scenes.display(),
        a.seed,
        best.2
    );
    std::fs::write(&a.out, svm.to_json() + "\n")
        .map_err(|e| format!("cannot write {}: {e}", a.out.display()))?;
    eprintln!("weights written to {}", a.out.display());
    if let Some(p) = &a.report {
        std::fs::write(p, serde_json::to_string_pretty(&report).unwrap_or_default())
            .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&report).unwrap_or_default()
    );
    Ok(())
}

/// Starts at symmetric Eq. 9 errors in [0.05, 0.2] on each validation scene, refined with known f:
/// (errors before, errors after, ms per iteration).
fn refine_study(
    scenes: &[LoadedScene],
    models: &BTreeMap<String, (finepose::Mesh, EvalModel)>,
    seed: u64,
    per_scene: u32,
    svm: &LinearSvm,
) -> Result<(Vec<f64>, Vec<f64>, f64, Vec<f64>), String> {
    let mut scorer = GlobalScorer::new();
    let mut kept = Vec::new();
    let mut renderer = Renderer::new();
    let (mut before, mut after) = (Vec::new(), Vec::new());
    let (mut total_ms, mut total_it) = (0.0, 0u32);
    for (i, s) in scenes.iter().enumerate() {
        let (mesh, em) = models.get(&s.model).ok_or("model lost")?;
        let mut rng = Pcg32::new(seed ^ 0xabcdef, i as u64);
        let c = s.truth.pose.apply(&mesh.bounds().centre()).coords;
        let mut made = 0;
        for _ in 0..200 {
            if made >= per_scene {
                break;
            }
            let axis = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
            let angle = rng.uniform(2.0, 12.0).to_radians();
            let dt = Vector3::new(rng.normal(), rng.normal(), rng.normal())
                * (rng.uniform(0.0, 0.04) * c.z);
            let pose = turned(&s.truth.pose, &axis, angle, &c, &dt);
            let e0 = symmetric_pose_error(&em.vertices, &em.symmetry, &pose, &s.truth.pose);
            if !(0.05..=0.2).contains(&e0) {
                continue;
            }
            made += 1;
            let start = Proposal {
                pose: ModelToCamera {
                    rotation: exp_so3(&Vector3::zeros()) * pose.rotation,
                    ..pose
                },
                focal_px: s.truth.focal_px,
            };
            let t0 = Instant::now();
            let out = refine_pose(
                &mut renderer,
                mesh,
                &s.photo,
                &start,
                &RefineOptions::default(),
            )
            .map_err(|e| e.to_string())?;
            total_ms += t0.elapsed().as_secs_f64() * 1e3;
            total_it += out.iterations;
            before.push(e0);
            after.push(symmetric_pose_error(
                &em.vertices,
                &em.symmetry,
                &out.candidate.pose,
                &s.truth.pose,
            ));
            let (k, _) = refine_and_keep_better(
                &mut renderer,
                &mut scorer,
                svm,
                mesh,
                &s.photo,
                &start,
                0,
                &RefineOptions::default(),
            )
            .map_err(|e| e.to_string())?;
            kept.push(symmetric_pose_error(
                &em.vertices,
                &em.symmetry,
                &k.candidate.pose,
                &s.truth.pose,
            ));
        }
        crate::progress(format_args!("refine: scene {}/{}", i + 1, scenes.len()));
    }
    crate::progress_done();
    Ok((before, after, total_ms / total_it.max(1) as f64, kept))
}
