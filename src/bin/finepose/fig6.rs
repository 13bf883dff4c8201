//! `finepose fig6`: the paper's Fig. 6 on synthetic scenes — recall of scenes with at least m
//! correct correspondences against the number of detections kept per 3D point, for the LDA
//! detectors and for Harris corners ranked by response.

use finepose::detect::correspond::{detect, per_point};
use finepose::detect::harris::harris_corners;
use finepose::detect::lda::train_for_mesh;
use finepose::detect::{
    BackgroundStats, DetectOptions, LdaOptions, ViewpointOptions, photo_pyramid,
};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `finepose fig6`.
#[derive(clap::Args)]
pub struct Fig6Args {
    /// A folder written by `finepose scenes` (images/, gt/, models/).
    #[arg(long)]
    scenes: PathBuf,
    /// Output folder: fig6.md, fig6.svg, fig6.json.
    #[arg(long)]
    out: PathBuf,
    /// A detection is correct within this many pixels of the true projection of its 3D point.
    #[arg(long, default_value_t = 10.0)]
    radius: f64,
    /// Viewpoint elevations, degrees (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = vec![10.0, 25.0, 40.0])]
    elevations: Vec<f64>,
    /// Azimuths per elevation.
    #[arg(long, default_value_t = 8)]
    azimuths: u32,
    /// Template dedupe cosine (1 = keep all).
    #[arg(long, default_value_t = LdaOptions::default().dedupe_cosine)]
    dedupe: f32,
    /// LDA ridge λ.
    #[arg(long, default_value_t = LdaOptions::default().lambda)]
    lambda: f64,
    /// Projected model diameter of the templates' views, pixels.
    #[arg(long, default_value_t = ViewpointOptions::default().diameter_px)]
    diameter: f64,
    /// Use at most this many scenes (0 = all).
    #[arg(long, default_value_t = 0)]
    limit: usize,
}

const KS: [usize; 11] = [1, 2, 3, 5, 10, 20, 30, 50, 100, 150, 200];
const MS: [usize; 3] = [1, 3, 5];
const MAX_K: usize = 200;

/// Per scene: for each 3D point, the rank (0-based) of the first correct detection, or None.
struct SceneResult {
    lda: Vec<Option<usize>>,
    harris: Vec<Option<usize>>,
    occluded: bool,
}

fn count_correct(ranks: &[Option<usize>], k: usize) -> usize {
    ranks.iter().filter(|r| r.is_some_and(|r| r < k)).count()
}

/// Runs `finepose fig6`.
pub fn run(a: Fig6Args) -> Result<(), String> {
    let stats = BackgroundStats::embedded().map_err(|e| e.to_string())?;
    let mut gt_files = finepose::eval::dataset::ground_truth_files(&a.scenes.join("gt"))
        .map_err(|e| e.to_string())?;
    if a.limit > 0 {
        gt_files.truncate(a.limit);
    }
    let mut banks = BTreeMap::new();
    let mut train_ms = Vec::new();
    let mut detect_ms = Vec::new();
    let mut results = Vec::new();
    let mut models_seen = BTreeMap::<String, usize>::new();
    let opts = DetectOptions::default().keep(MAX_K);
    for path in &gt_files {
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let gt = finepose::eval::contract::read_ground_truth(&bytes, &path.display().to_string())
            .map_err(|e| e.to_string())?;
        let Some(obj) = gt.objects.first() else {
            continue;
        };
        if !banks.contains_key(&obj.model) {
            let mesh = crate::load_mesh(&a.scenes.join("models").join(&obj.model))?;
            let t0 = Instant::now();
            let views = ViewpointOptions {
                elevations_deg: a.elevations.clone(),
                azimuth_steps: a.azimuths,
                diameter_px: a.diameter,
                ..ViewpointOptions::default()
            };
            let lda = LdaOptions {
                dedupe_cosine: a.dedupe,
                lambda: a.lambda,
                ..LdaOptions::default()
            };
            let bank = train_for_mesh(&mesh, &stats, &views, &lda).map_err(|e| e.to_string())?;
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            eprintln!(
                "fig6: {}: {} points, {} clusters, {} templates trained in {ms:.0} ms",
                obj.model,
                bank.points.len(),
                bank.clusters.len(),
                bank.templates.len()
            );
            train_ms.push((obj.model.clone(), ms, bank.templates.len()));
            banks.insert(obj.model.clone(), bank);
        }
        let bank = &banks[&obj.model];
        *models_seen.entry(obj.model.clone()).or_default() += 1;
        let img_path = a.scenes.join("images").join(&gt.image);
        let rgb = crate::read_photo(&img_path)?;
        let gray = finepose::image::gray::rgb_to_gray(&rgb).map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        let pyramid = photo_pyramid(&gray).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        let found = detect(bank, &pyramid, &opts);
        let t2 = Instant::now();
        let lists = per_point(
            &found,
            bank.points.len(),
            (bank.options.cells * 8) as f32,
            MAX_K,
            opts.nms_fraction,
        );
        detect_ms.push(((t1 - t0).as_secs_f64() * 1e3, (t2 - t1).as_secs_f64() * 1e3));
        let cam = finepose::Camera {
            intrinsics: finepose::Intrinsics::new(obj.focal_px, gt.width, gt.height)
                .map_err(|e| e.to_string())?,
            pose: obj.pose,
        };
        let truth: Vec<Option<finepose::geometry::Point2>> = bank
            .points
            .iter()
            .map(|p| cam.project(&p.position))
            .collect();
        let first = |dets: &[finepose::geometry::Point2],
                     t: &Option<finepose::geometry::Point2>| {
            let t = (*t)?;
            dets.iter().position(|d| (d - t).norm() <= a.radius)
        };
        let lda: Vec<Option<usize>> = lists
            .iter()
            .zip(&truth)
            .map(|(l, t)| first(&l.iter().map(|c| c.pixel).collect::<Vec<_>>(), t))
            .collect();
        let corners: Vec<finepose::geometry::Point2> = harris_corners(&gray, MAX_K)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|c| c.0)
            .collect();
        let harris: Vec<Option<usize>> = truth.iter().map(|t| first(&corners, t)).collect();
        eprintln!(
            "fig6: {} {}: LDA correct@10 {}, Harris correct@10 {} (of {} points); pyramid {:.0} ms, detection {:.0} ms",
            gt.image,
            obj.model,
            count_correct(&lda, 10),
            count_correct(&harris, 10),
            truth.len(),
            detect_ms.last().map_or(0.0, |d| d.0),
            detect_ms.last().map_or(0.0, |d| d.1)
        );
        results.push(SceneResult {
            lda,
            harris,
            occluded: obj.visible_fraction < 0.95,
        });
    }
    if results.is_empty() {
        return Err("no scenes found".into());
    }
    write_outputs(&a, &results, &train_ms, &detect_ms, &models_seen)
}

/// recall[m][k]: fraction of scenes with ≥ m correct among the top k per point.
fn recall(results: &[&SceneResult], lda: bool) -> Vec<Vec<f64>> {
    MS.iter()
        .map(|&m| {
            KS.iter()
                .map(|&k| {
                    let n = results
                        .iter()
                        .filter(|r| count_correct(if lda { &r.lda } else { &r.harris }, k) >= m)
                        .count();
                    n as f64 / results.len().max(1) as f64
                })
                .collect()
        })
        .collect()
}

fn table(title: &str, results: &[&SceneResult]) -> String {
    let mut s = format!(
        "### {title} ({} scenes)\n\n| method | ≥ m correct | ",
        results.len()
    );
    for k in KS {
        let _ = write!(s, "k={k} | ");
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(KS.len()));
    s.push('\n');
    for (name, lda) in [("LDA", true), ("Harris", false)] {
        for (mi, m) in MS.iter().enumerate() {
            let r = recall(results, lda);
            let _ = write!(s, "| {name} | {m} | ");
            for v in &r[mi] {
                let _ = write!(s, "{:.2} | ", v);
            }
            s.push('\n');
        }
    }
    s
}

/// Smallest k at which recall of ≥ m correct reaches `level`, as text.
fn k_at(results: &[&SceneResult], lda: bool, m: usize, level: f64) -> String {
    let r = recall(results, lda);
    let mi = MS.iter().position(|&x| x == m).unwrap_or(0);
    KS.iter()
        .zip(&r[mi])
        .find(|(_, v)| **v >= level)
        .map_or(format!("> {MAX_K}"), |(k, _)| k.to_string())
}

fn svg(results: &[&SceneResult]) -> String {
    let (w, h, l, b, t, rgt) = (640.0, 400.0, 60.0, 50.0, 20.0, 150.0);
    let (pw, ph) = (w - l - rgt, h - t - b);
    let x = |k: usize| l + pw * ((k as f64).ln() / (MAX_K as f64).ln());
    let y = |v: f64| t + ph * (1.0 - v);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let _ = writeln!(
        s,
        "<rect x=\"{l}\" y=\"{t}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#444\"/>"
    );
    for k in [1usize, 2, 5, 10, 20, 50, 100, 200] {
        let _ = writeln!(
            s,
            "<line x1=\"{0:.1}\" x2=\"{0:.1}\" y1=\"{t}\" y2=\"{1}\" stroke=\"#ddd\"/><text x=\"{0:.1}\" y=\"{2}\" text-anchor=\"middle\">{k}</text>",
            x(k),
            t + ph,
            t + ph + 16.0
        );
    }
    for i in 0..=5 {
        let v = i as f64 / 5.0;
        let _ = writeln!(
            s,
            "<line x1=\"{l}\" x2=\"{0}\" y1=\"{1:.1}\" y2=\"{1:.1}\" stroke=\"#ddd\"/><text x=\"{2}\" y=\"{3:.1}\" text-anchor=\"end\">{v:.1}</text>",
            l + pw,
            y(v),
            l - 6.0,
            y(v) + 4.0
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">detections kept per 3D point (log scale)</text>",
        l + pw / 2.0,
        h - 12.0
    );
    let _ = writeln!(
        s,
        "<text x=\"16\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {})\">recall of scenes</text>",
        t + ph / 2.0,
        t + ph / 2.0
    );
    let colours = ["#1b9e77", "#d95f02", "#7570b3"];
    let mut ly = t + 10.0;
    for (lda, dash, name) in [(true, "", "LDA"), (false, "6,4", "Harris")] {
        let r = recall(results, lda);
        for (mi, m) in MS.iter().enumerate() {
            let pts: Vec<String> = KS
                .iter()
                .zip(&r[mi])
                .map(|(&k, &v)| format!("{:.1},{:.1}", x(k), y(v)))
                .collect();
            let _ = writeln!(
                s,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" stroke-dasharray=\"{dash}\"/>",
                pts.join(" "),
                colours[mi]
            );
            let _ = writeln!(
                s,
                "<line x1=\"{0}\" x2=\"{1}\" y1=\"{ly}\" y2=\"{ly}\" stroke=\"{2}\" stroke-width=\"2\" stroke-dasharray=\"{dash}\"/><text x=\"{3}\" y=\"{4}\">{name} ≥ {m}</text>",
                l + pw + 10.0,
                l + pw + 40.0,
                colours[mi],
                l + pw + 46.0,
                ly + 4.0
            );
            ly += 18.0;
        }
    }
    s.push_str("</svg>\n");
    s
}

fn write_outputs(
    a: &Fig6Args,
    results: &[SceneResult],
    train_ms: &[(String, f64, usize)],
    detect_ms: &[(f64, f64)],
    models: &BTreeMap<String, usize>,
) -> Result<(), String> {
    std::fs::create_dir_all(&a.out)
        .map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    let all: Vec<&SceneResult> = results.iter().collect();
    let clear: Vec<&SceneResult> = results.iter().filter(|r| !r.occluded).collect();
    let occ: Vec<&SceneResult> = results.iter().filter(|r| r.occluded).collect();
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let mut md = String::from(
        "# Fig. 6: correct correspondences recalled against detections kept per 3D point\n\n",
    );
    let _ = writeln!(
        md,
        "Scenes: `{}` ({} scenes; models and counts: {}). A detection is correct within r = {} px of the true projection of its 3D point. Recall is the fraction of scenes with at least m distinct 3D points having a correct detection among their top k. LDA: each point's detections from all its viewpoint-cluster templates, merged by NMS, best score first. Harris: the image's Harris corners ranked by response (the same list serves every point).\n",
        a.scenes.display(),
        results.len(),
        models
            .iter()
            .map(|(m, n)| format!("{m} ×{n}"))
            .collect::<Vec<_>>()
            .join(", "),
        a.radius
    );
    let _ = writeln!(
        md,
        "k for 5 correct in 90 % of scenes: LDA {}, Harris {} (paper: LDA 10, Harris about 100). For 5 correct in 50 %: LDA {}, Harris {}.\n",
        k_at(&all, true, 5, 0.9),
        k_at(&all, false, 5, 0.9),
        k_at(&all, true, 5, 0.5),
        k_at(&all, false, 5, 0.5)
    );
    md.push_str(&table("All scenes", &all));
    md.push('\n');
    md.push_str(&table(
        "Unoccluded scenes (visible fraction ≥ 0.95)",
        &clear,
    ));
    md.push('\n');
    md.push_str(&table("Occluded scenes (visible fraction < 0.95)", &occ));
    let _ = writeln!(md, "\n## Timings (native release, one thread)\n");
    for (m, ms, n) in train_ms {
        let _ = writeln!(md, "- training {m}: {n} templates in {ms:.0} ms");
    }
    let _ = writeln!(
        md,
        "- median per scene: edge map + HOG pyramid {:.0} ms, all templates over the pyramid {:.0} ms",
        med(detect_ms.iter().map(|d| d.0).collect()),
        med(detect_ms.iter().map(|d| d.1).collect())
    );
    let write = |name: &str, body: &str| {
        let p = a.out.join(name);
        std::fs::write(&p, body).map_err(|e| format!("cannot write {}: {e}", p.display()))
    };
    write("fig6.md", &md)?;
    write("fig6.svg", &svg(&all))?;
    let json = serde_json::json!({"k": KS, "m": MS, "radius_px": a.radius, "scenes": results.len(),
        "lda": recall(&all, true), "harris": recall(&all, false)});
    write(
        "fig6.json",
        &serde_json::to_string_pretty(&json).unwrap_or_default(),
    )?;
    print!("{md}");
    Ok(())
}
