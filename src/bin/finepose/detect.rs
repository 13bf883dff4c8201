//! `finepose detect`: the whole pipeline on one photo or a folder of photos (the same
//! [`finepose::session::Session`] the page steps through, run to the end).

use finepose::eval::contract::{Detections, write_detections};
use finepose::image::decode::{DecodeLimits, decode_image};
use finepose::session::{Session, SessionOptions, Stage, Units};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `finepose detect`.
#[derive(clap::Args)]
pub struct DetectArgs {
    /// The model (.glb/.gltf); repeat for several models.
    #[arg(long, required = true)]
    model: Vec<PathBuf>,
    /// One photo (JPEG/PNG).
    #[arg(long, conflicts_with = "images")]
    image: Option<PathBuf>,
    /// A folder of photos: one detections file per photo in --out (a folder), resumable.
    #[arg(long)]
    images: Option<PathBuf>,
    /// Known focal length in pixels of the photo; when absent, taken from the photo's Exif
    /// (FocalLengthIn35mmFilm, or FocalLength with FocalPlaneXResolution), else estimated.
    #[arg(long)]
    focal: Option<f64>,
    /// Estimate the focal length even when the photo's Exif states one.
    #[arg(long)]
    ignore_exif: bool,
    /// Output: a JSON file (one photo; stdout when absent) or a folder (--images).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the best detection's outline over the photo into this PNG (one photo only).
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Detections reported per model.
    #[arg(long, default_value_t = 5)]
    top: usize,
    /// RNG seed of the candidate search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// For evaluation with known intrinsics: take each image's focal length from the ground truth
    /// file of the same name in this folder (e.g. scenes/gt).
    #[arg(long, conflicts_with = "focal")]
    focal_from_gt: Option<PathBuf>,
    /// Candidates (best by inliers and D) that are screened (refined briefly, then ranked by edge coverage, inliers and size) (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().score_top)]
    score_top: usize,
    /// RANSAC samples per seed group of correspondences (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().iterations_per_seed)]
    iterations: usize,
    /// Of those, the candidates (best by the screening score) that get G(P) (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().full_top)]
    full_top: usize,
    /// Refinement iterations each screened candidate gets before the screening measures it; 0: none (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().screen_iterations)]
    screen_iterations: u32,
    /// Of the screening's iterations, those after the first rendered at half resolution (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().screen_coarse)]
    screen_coarse: u32,
    /// The screening iteration (from 0; at least 2) after which a candidate that cannot reach the best screened so far stops; 0: never (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().screen_probe_at)]
    screen_probe_at: u32,
    /// How far below the bar a candidate's screening score must be at its probe to stop there.
    #[arg(long, default_value_t = SessionOptions::default().screen_probe_margin)]
    screen_probe_margin: f64,
    /// Candidates screened before the first answer is verified (shown while the run goes on; a stopped run keeps it); 0: none.
    #[arg(long, default_value_t = SessionOptions::default().early_after)]
    early_after: usize,
    /// Of the refinement's iterations, those after the first rendered at half resolution (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().refine_coarse)]
    refine_coarse: u32,
    /// End the refinement once the best verified detection has this calibrated confidence (speed/accuracy; above 1: never).
    #[arg(long, default_value_t = finepose::session::STOP_CONFIDENCE)]
    stop_confidence: f64,
    /// Refinements verified before --stop-confidence is asked.
    #[arg(long, default_value_t = SessionOptions::default().stop_after)]
    stop_after: usize,
    /// Render a heavy model itself everywhere instead of through its checked simplified stand-in (slower).
    #[arg(long)]
    no_stand_in: bool,
    /// Candidates refined and verified after NMS (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().refine_top)]
    refine_top: usize,
    /// Refinement iterations per refined candidate (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().refine_iterations)]
    refine_iterations: u32,
    /// Starts refined per candidate, 1 to 3: the candidate, then 6 % farther and nearer (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().refine_starts)]
    refine_starts: usize,
    /// With f known, how many of the refined candidates (best first) get those starts; the rest get one (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().refine_starts_top)]
    refine_starts_top: usize,
    /// Verified detections whose poses are also tried turned about the model's vertical axis (11 turns, 30° apart); 0: none (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().turn_parents)]
    turn_parents: usize,
    /// Turns per such detection (best by the screening score) refined and verified (speed/accuracy).
    #[arg(long, default_value_t = SessionOptions::default().turn_keep)]
    turn_keep: usize,
    /// Process only the i-th of n deterministic slices of --images (e.g. 2/8), for fanning out.
    #[arg(long)]
    shard: Option<String>,
    /// Stop each model's run after this many seconds, keeping the best detections verified so far
    /// (the JSON then says "stopped": true; before anything is verified the run goes on)
    #[arg(long)]
    time_limit: Option<f64>,
    /// Write the kernels' work and the time per stage into this JSON file (one photo only):
    /// {"stage": {"ms": …, "renders": …, "pixels_rasterised": …, …}} (finepose::work).
    #[arg(long, conflicts_with = "images")]
    work: Option<PathBuf>,
}

/// Per stage (the keys of `timings_ms`), the kernels' work.
type StageWork = BTreeMap<String, finepose::work::Work>;

/// One photo, every model: detections sorted best first, with per-stage timings, and the kernels'
/// work per stage.
pub fn detect_one(
    models: &[(String, finepose::Mesh)],
    image: &Path,
    a: &DetectArgs,
) -> Result<(Detections, StageWork), String> {
    let mut work = StageWork::new();
    let bytes = std::fs::read(image)
        .map_err(|e| format!("cannot read the image {}: {e}", image.display()))?;
    let photo = decode_image(&bytes, &DecodeLimits::default())
        .map_err(|e| format!("{}: {e}", image.display()))?;
    let mut all = Detections {
        detections: Vec::new(),
        timings_ms: BTreeMap::new(),
        focal_source: None,
        stopped: false,
    };
    let focal = match &a.focal_from_gt {
        Some(dir) => {
            let p = dir.join(json_name(image));
            let bytes =
                std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let gt = finepose::eval::contract::read_ground_truth(&bytes, &p.display().to_string())
                .map_err(|e| e.to_string())?;
            Some(
                gt.objects
                    .first()
                    .ok_or_else(|| format!("{} has no objects", p.display()))?
                    .focal_px,
            )
        }
        None => a.focal,
    };
    let exif = (focal.is_none() && !a.ignore_exif)
        .then_some(photo.exif_focal)
        .flatten();
    if let Some(e) = &exif {
        eprintln!("{}: focal length {}", image.display(), e.describe());
    }
    let focal = focal.or(exif.map(|e| e.focal_px));
    for (name, mesh) in models {
        let options = SessionOptions {
            model_name: name.clone(),
            focal_px: focal,
            seed: a.seed,
            report_top: a.top.max(1),
            iterations_per_seed: a.iterations.max(1),
            score_top: a.score_top.max(1),
            full_top: a.full_top.max(1),
            screen_iterations: a.screen_iterations,
            screen_coarse: a.screen_coarse,
            screen_probe_at: a.screen_probe_at,
            screen_probe_margin: a.screen_probe_margin,
            early_after: a.early_after,
            refine_coarse: a.refine_coarse,
            stop_confidence: (a.stop_confidence <= 1.0).then_some(a.stop_confidence),
            stop_after: a.stop_after,
            stand_in: !a.no_stand_in,
            refine_top: a.refine_top.max(1),
            refine_iterations: a.refine_iterations.max(1),
            refine_starts: a.refine_starts,
            refine_starts_top: a.refine_starts_top,
            turn_parents: a.turn_parents,
            turn_keep: a.turn_keep,
            ..SessionOptions::default()
        };
        let mut session =
            Session::new(mesh.clone(), photo.clone(), options).map_err(|e| e.to_string())?;
        let mut timings: BTreeMap<Stage, f64> = BTreeMap::new();
        let mut t = Instant::now();
        let mut stage = session.stage();
        let started = Instant::now();
        let limit = a.time_limit.filter(|s| s.is_finite() && *s >= 0.0);
        loop {
            let p = session
                .step(&mut Units(0))
                .map_err(|e| format!("{}: {e}", image.display()))?;
            let now = Instant::now();
            *timings.entry(stage).or_default() += (now - t).as_secs_f64() * 1e3;
            t = now;
            stage = if p.finished { Stage::Done } else { p.stage };
            if p.finished
                || limit.is_some_and(|s| started.elapsed().as_secs_f64() >= s)
                    && session.stop().is_some()
            {
                break;
            }
        }
        let result = session
            .result()
            .ok_or_else(|| format!("{}: the run ended without a result", image.display()))?
            .clone();
        if let Some((triangles, check)) = session.stand_in() {
            eprintln!(
                "{name}: {} triangles, rendered as a stand-in of {triangles} (simplified{} within \
                 {:.2} % of its size; silhouette IoU >= {:.3}, edges within 1 px {:.1} %)",
                mesh.triangles().len(),
                if check.regularized {
                    ", regularised,"
                } else {
                    ""
                },
                100.0 * check.error_rel,
                check.worst_iou,
                100.0 * check.edge_share
            );
        }
        all.detections.extend(result.detections.iter().cloned());
        all.stopped |= result.stopped;
        let key = |s: Stage| {
            if models.len() > 1 {
                format!("{} ({name})", s.name())
            } else {
                s.name().to_owned()
            }
        };
        for (s, ms) in timings {
            *all.timings_ms.entry(key(s)).or_default() += ms;
        }
        for (s, w) in session.work() {
            *work.entry(key(s)).or_default() += w;
        }
    }
    // Best first; with several models, one object region is explained by one model (the better
    // score wins: finepose::detection::CROSS_MODEL_MAX_IOU says when two boxes are one region).
    all.detections = finepose::detection::one_model_per_region(
        std::mem::take(&mut all.detections),
        finepose::detection::CROSS_MODEL_MAX_IOU,
    );
    all.focal_source = Some(
        if exif.is_some() {
            "exif"
        } else if focal.is_some() {
            "given"
        } else {
            "estimated"
        }
        .to_owned(),
    );
    Ok((all, work))
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard must look like i/n (got {s})"))?;
    let (i, n): (usize, usize) = (
        i.parse().map_err(|_| format!("bad shard index in {s}"))?,
        n.parse().map_err(|_| format!("bad shard count in {s}"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("--shard {s}: need 0 ≤ i < n"));
    }
    Ok((i, n))
}

/// Runs the command.
pub fn run(a: DetectArgs) -> Result<(), String> {
    let models: Vec<(String, finepose::Mesh)> = a
        .model
        .iter()
        .map(|p| {
            Ok((
                p.file_name()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                crate::load_mesh(p)?,
            ))
        })
        .collect::<Result<_, String>>()?;
    if let Some(image) = &a.image {
        let (det, work) = detect_one(&models, image, &a)?;
        let json = write_detections(&det).map_err(|e| e.to_string())?;
        if let Some(p) = &a.work {
            let table: serde_json::Map<String, serde_json::Value> = work
                .iter()
                .map(|(stage, w)| {
                    let mut row = serde_json::Map::new();
                    let ms = det.timings_ms.get(stage).copied().unwrap_or(0.0);
                    row.insert("ms".into(), serde_json::json!(ms));
                    for (k, n) in w.named() {
                        row.insert(k.into(), serde_json::json!(n));
                    }
                    (stage.clone(), serde_json::Value::Object(row))
                })
                .collect();
            let text = serde_json::to_string_pretty(&table).map_err(|e| e.to_string())?;
            std::fs::write(p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        }
        match &a.out {
            Some(p) => {
                std::fs::write(p, json).map_err(|e| format!("cannot write {}: {e}", p.display()))?
            }
            None => println!("{json}"),
        }
        if let Some(path) = &a.overlay {
            // The detections are in the upright original's pixels (not the working image's).
            let mut img = crate::read_photo(image)?;
            let (w, h) = img.dimensions();
            if let Some(best) = det.detections.first() {
                let (_, mesh) = models
                    .iter()
                    .find(|(n, _)| *n == best.model)
                    .ok_or("model lost")?;
                let cam = finepose::Camera {
                    intrinsics: finepose::Intrinsics::new(best.focal_px, w, h)
                        .map_err(|e| e.to_string())?,
                    pose: best.pose,
                };
                let line = (w.max(h) as f64 / 320.0).max(1.5);
                finepose::render::draw_outline(
                    &mut img,
                    mesh,
                    &finepose::model::edges::MeshEdges::new(mesh),
                    &cam,
                    crate::overlay::DET_COLOUR,
                    line,
                );
            }
            img.save(path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        return Ok(());
    }
    let dir = a
        .images
        .as_ref()
        .ok_or("give --image FILE or --images DIR")?;
    let out = a.out.as_ref().ok_or("--images needs --out DIR")?;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut images: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot read {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| {
                ["png", "jpg", "jpeg"].contains(&x.to_string_lossy().to_ascii_lowercase().as_str())
            })
        })
        .collect();
    images.sort();
    if let Some(s) = &a.shard {
        let (i, n) = parse_shard(s)?;
        images = images
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % n == i)
            .map(|(_, p)| p)
            .collect();
    }
    let todo: Vec<&PathBuf> = images
        .iter()
        .filter(|p| !out.join(json_name(p)).exists())
        .collect();
    let skipped = images.len() - todo.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let failed = std::sync::atomic::AtomicUsize::new(0);
    let start = Instant::now();
    use rayon::prelude::*;
    todo.par_iter().for_each(|p| {
        match detect_one(&models, p, &a).map(|(det, _)| det) {
            Ok(det) => {
                let target = out.join(json_name(p));
                let tmp = target.with_extension("json.partial");
                if let Err(e) = write_detections(&det)
                    .map_err(std::io::Error::other)
                    .and_then(|j| std::fs::write(&tmp, j))
                    .and_then(|_| std::fs::rename(&tmp, &target))
                {
                    eprintln!("\nfinepose: cannot write {}: {e}", target.display());
                    failed.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
            }
            Err(e) => {
                eprintln!("\nfinepose: {e}");
                failed.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        }
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let el = start.elapsed().as_secs_f64();
        let eta = el / n as f64 * (todo.len() - n) as f64;
        crate::progress(format_args!(
            "detect: {n}/{} images ({skipped} already done), {:.1} s/image, about {eta:.0} s left",
            todo.len(),
            el / n as f64
        ));
    });
    crate::progress_done();
    let f = failed.into_inner();
    if f > 0 {
        Err(format!(
            "{f} of {} images failed (see above); the others were written",
            todo.len()
        ))
    } else {
        Ok(())
    }
}

fn json_name(image: &Path) -> String {
    format!(
        "{}.json",
        image
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    )
}
