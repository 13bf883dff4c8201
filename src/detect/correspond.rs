//! Detection of the LDA templates over the HOG pyramid of the photo's edge map (docs/METHOD.md, Eq. 2):
//! scored 2D↔3D correspondences.
//!
//! For each template ([`super::lda::Template`]) and pyramid level, the score `wᵀx + b` of every
//! window of `cells × cells` HOG cells; one row of the template against one row of cells is a single
//! contiguous dot product of `cells · 31` floats ([`dot`], written in 8-wide chunks so native and
//! wasm simd128 builds vectorise it). Then per template: local maxima within a level (3 × 3 windows),
//! scores of at least α, greedy non-maximum suppression across levels (a detection suppresses those
//! whose centre lies within [`DetectOptions::nms_fraction`] of the larger window's side), the best
//! [`DetectOptions::keep`] (default 10, the paper's "top 10 per point and view").
//!
//! **α of Eq. 2.** `L = Σ_i H(β_iᵀΦ(x_{c_i}) − α)`: a correspondence is admissible when its
//! standardised score (background standard deviations, [`super::lda`]) exceeds α.
//! Default α = 1.0 (one background standard deviation; were background scores Gaussian, about 16 %
//! of background windows would pass): the threshold only drops windows that look like background,
//! and the top-k cut does the rest. Not tuned.
//!
//! Pixel convention: a window at cell `(cx, cy)` of a level covers level pixels
//! `[(cx + 1)·8, (cx + 1 + cells)·8)` ([`crate::image::hog`]); its centre, moved by the sub-cell
//! offset of the score peak (a parabola through the peak and its two neighbours along each axis,
//! within ±½ cell) and mapped to level-0 pixels by the level's size ratio, is the correspondence's
//! pixel (continuous, [`crate::geometry::camera`]).

use super::lda::TemplateBank;
use crate::geometry::{Point2, Point3};
use crate::image::hog::{HOG_DIMS, HogPyramid};

/// A template hit: a scored detection of one 3D interest point (one template's window).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemplateHit {
    /// 3D interest point id (into [`TemplateBank::points`]).
    pub point: usize,
    /// The interest point, model frame (metres).
    pub model_xyz: Point3,
    /// Viewpoint cluster of the template that fired.
    pub cluster: usize,
    /// The template (into [`TemplateBank::templates`]).
    pub template: usize,
    /// The window centre in level-0 pixels of the working image.
    pub pixel: Point2,
    /// The pyramid level's scale (level pixels per level-0 pixel; the window is `cells·8 / scale` px).
    pub scale: f32,
    /// Standardised LDA score (higher is better; admissible when above α).
    pub score: f32,
}

/// Detection parameters. `Default` is the project's setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    /// Detections kept per template after NMS. Default: 10.
    pub keep: usize,
    /// α of Eq. 2, background standard deviations. Default: 1.0.
    pub alpha: f32,
    /// NMS radius as a fraction of the larger window's side. Default: 0.5.
    pub nms_fraction: f32,
    /// When non-zero, [`Self::keep`] is ignored and each template keeps its best this many on every
    /// pyramid level (NMS within the level). Default: 0.
    pub keep_per_level: usize,
}

impl Default for DetectOptions {
    fn default() -> Self {
        Self {
            keep: 10,
            alpha: 1.0,
            nms_fraction: 0.5,
            keep_per_level: 0,
        }
    }
}

impl DetectOptions {
    /// These options keeping `k` per template. Default: 10.
    #[must_use]
    pub fn keep(mut self, k: usize) -> Self {
        self.keep = k;
        self
    }
    /// These options with another α. Default: 1.0.
    #[must_use]
    pub fn alpha(mut self, a: f32) -> Self {
        self.alpha = a;
        self
    }
}

/// `aᵀb` over the common length, in 8 independent f32 lanes (vectorisable), then the tail.
#[inline]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[4]) + (acc[1] + acc[5]) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Progress of a [`Matcher`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Templates done.
    pub done: usize,
    /// Templates in all.
    pub total: usize,
    /// Whether every template has run.
    pub finished: bool,
}

/// The resumable detector: a cursor over the templates, so a browser can run a slice per frame.
/// Hand it the same bank and pyramid at every [`Matcher::step`].
#[derive(Debug, Clone)]
pub struct Matcher {
    options: DetectOptions,
    next: usize,
    found: Vec<TemplateHit>,
}

/// Multiply-adds one template costs over one pyramid (the unit of [`Matcher::step`]'s budget).
pub fn template_cost(bank: &TemplateBank, pyramid: &HogPyramid) -> u64 {
    let c = bank.options.cells as u64;
    pyramid
        .levels
        .iter()
        .map(|l| {
            (l.map.cells_x as u64).saturating_sub(c - 1)
                * (l.map.cells_y as u64).saturating_sub(c - 1)
                * c
                * c
                * HOG_DIMS as u64
        })
        .sum()
}

impl Matcher {
    /// A matcher at the first template.
    pub fn new(options: DetectOptions) -> Self {
        Self {
            options,
            next: 0,
            found: Vec::new(),
        }
    }

    /// Runs whole templates until about `budget` multiply-adds are spent (at least one template).
    pub fn step(&mut self, bank: &TemplateBank, pyramid: &HogPyramid, budget: u64) -> Progress {
        let cost = template_cost(bank, pyramid).max(1);
        let mut spent = 0u64;
        while self.next < bank.templates.len() && (spent == 0 || spent + cost <= budget) {
            self.found
                .extend(detect_template(bank, self.next, pyramid, &self.options));
            self.next += 1;
            spent += cost;
        }
        self.progress(bank)
    }

    /// How far it has got.
    pub fn progress(&self, bank: &TemplateBank) -> Progress {
        let total = bank.templates.len();
        Progress {
            done: self.next.min(total),
            total,
            finished: self.next >= total,
        }
    }

    /// The correspondences so far, template by template, best first within each.
    pub fn correspondences(&self) -> &[TemplateHit] {
        &self.found
    }

    /// The correspondences, consuming the matcher.
    pub fn into_correspondences(self) -> Vec<TemplateHit> {
        self.found
    }
}

/// Every template over the pyramid at once ([`Matcher`] run to the end).
pub fn detect(
    bank: &TemplateBank,
    pyramid: &HogPyramid,
    options: &DetectOptions,
) -> Vec<TemplateHit> {
    let mut m = Matcher::new(*options);
    m.step(bank, pyramid, u64::MAX);
    m.into_correspondences()
}

/// The score of a `c` × `c`-cell template (`weights`, row by row, and `bias`) at every window of
/// the HOG map `m` (at least `c` cells each way), into `scores` (row-major, `nx − c + 1` across);
/// `before` is scratch. Per row of cells it counts how many cells before each column hold anything:
/// a window's row of `c` cells that are all zero has a dot product of exactly +0.0, which leaves its
/// score as it is, so it is skipped (the photo's edge HOG is empty wherever the photo has no edges).
fn window_scores(
    weights: &[f32],
    bias: f32,
    c: usize,
    m: &crate::image::hog::HogMap,
    scores: &mut Vec<f32>,
    before: &mut Vec<u32>,
) {
    let (nx, ny) = (m.cells_x as usize, m.cells_y as usize);
    let (wx, wy) = (nx + 1 - c, ny + 1 - c);
    let row_len = c * HOG_DIMS;
    scores.clear();
    scores.resize(wx * wy, bias);
    let stride = nx + 1;
    before.clear();
    before.resize(ny * stride, 0);
    for (y, row) in m.data[..nx * ny * HOG_DIMS]
        .chunks_exact(nx * HOG_DIMS)
        .enumerate()
    {
        for (x, cell) in row.chunks_exact(HOG_DIMS).enumerate() {
            let full = u32::from(cell.iter().any(|&v| v != 0.0));
            before[y * stride + x + 1] = before[y * stride + x] + full;
        }
    }
    for j in 0..c {
        let wrow = &weights[j * row_len..(j + 1) * row_len];
        for cy in 0..wy {
            let hrow = &m.data[(cy + j) * nx * HOG_DIMS..(cy + j + 1) * nx * HOG_DIMS];
            let full = &before[(cy + j) * stride..(cy + j + 1) * stride];
            let out = &mut scores[cy * wx..(cy + 1) * wx];
            for (cx, s) in out.iter_mut().enumerate() {
                if full[cx + c] == full[cx] {
                    continue;
                }
                *s += dot(wrow, &hrow[cx * HOG_DIMS..cx * HOG_DIMS + row_len]);
            }
        }
    }
}

/// One template over every level: local maxima ≥ α, NMS, the best `keep`.
pub fn detect_template(
    bank: &TemplateBank,
    index: usize,
    pyramid: &HogPyramid,
    o: &DetectOptions,
) -> Vec<TemplateHit> {
    let Some(t) = bank.templates.get(index) else {
        return Vec::new();
    };
    let Some(base) = pyramid.levels.first() else {
        return Vec::new();
    };
    let c = t.cells as usize;
    let mut cands: Vec<TemplateHit> = Vec::new();
    let mut kept: Vec<TemplateHit> = Vec::new();
    let mut scores: Vec<f32> = Vec::new();
    let mut before: Vec<u32> = Vec::new();
    let per_level = DetectOptions {
        keep: o.keep_per_level,
        ..*o
    };
    for level in &pyramid.levels {
        if o.keep_per_level > 0 && !cands.is_empty() {
            kept.extend(nms(std::mem::take(&mut cands), c as f32 * 8.0, &per_level));
        }
        let m = &level.map;
        let (nx, ny) = (m.cells_x as usize, m.cells_y as usize);
        if nx < c || ny < c || m.data.len() < nx * ny * HOG_DIMS {
            continue;
        }
        let (wx, wy) = (nx - c + 1, ny - c + 1);
        window_scores(&t.weights, t.bias, c, m, &mut scores, &mut before);
        let rx = base.size.0 as f64 / level.size.0 as f64;
        let ry = base.size.1 as f64 / level.size.1 as f64;
        let sbin = m.sbin as f64;
        for cy in 0..wy {
            for cx in 0..wx {
                let s = scores[cy * wx + cx];
                if s.is_nan() || s < o.alpha {
                    continue;
                }
                let is_max = (cy.saturating_sub(1)..(cy + 2).min(wy)).all(|y| {
                    (cx.saturating_sub(1)..(cx + 2).min(wx))
                        .all(|x| scores[y * wx + x] <= s || (x == cx && y == cy))
                });
                if !is_max {
                    continue;
                }
                // Sub-cell peak: a parabola through the score and its two neighbours, per axis.
                let at = |x: usize, y: usize| scores[y * wx + x];
                let sub = |l: Option<f32>, r: Option<f32>| match (l, r) {
                    (Some(l), Some(r)) => {
                        let den = l - 2.0 * s + r;
                        if den < 0.0 {
                            (0.5 * (l - r) / den).clamp(-0.5, 0.5) as f64
                        } else {
                            0.0
                        }
                    }
                    _ => 0.0,
                };
                let dx = sub(
                    (cx > 0).then(|| at(cx - 1, cy)),
                    (cx + 1 < wx).then(|| at(cx + 1, cy)),
                );
                let dy = sub(
                    (cy > 0).then(|| at(cx, cy - 1)),
                    (cy + 1 < wy).then(|| at(cx, cy + 1)),
                );
                let centre = |k: f64, r: f64| ((k + 1.0) * sbin + c as f64 * sbin / 2.0) * r;
                cands.push(TemplateHit {
                    point: t.point,
                    model_xyz: t.model_xyz,
                    cluster: t.cluster,
                    template: index,
                    pixel: Point2::new(centre(cx as f64 + dx, rx), centre(cy as f64 + dy, ry)),
                    scale: level.scale,
                    score: s,
                });
            }
        }
    }
    if o.keep_per_level > 0 {
        kept.extend(nms(cands, c as f32 * 8.0, &per_level));
        return kept;
    }
    nms(cands, c as f32 * 8.0, o)
}

/// Greedy NMS (module docs), best first, at most `o.keep`.
pub fn nms(mut cands: Vec<TemplateHit>, window_px: f32, o: &DetectOptions) -> Vec<TemplateHit> {
    cands.sort_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(a.pixel.x.total_cmp(&b.pixel.x))
            .then(a.pixel.y.total_cmp(&b.pixel.y))
    });
    let mut kept: Vec<TemplateHit> = Vec::new();
    for d in cands {
        if kept.len() >= o.keep {
            break;
        }
        let clash = kept.iter().any(|k| {
            let side = (window_px / k.scale.min(d.scale)) as f64;
            (k.pixel - d.pixel).norm() < o.nms_fraction as f64 * side
        });
        if !clash {
            kept.push(d);
        }
    }
    kept
}

/// The detections of each 3D point over all its templates (clusters), merged by NMS with the
/// template window `window_px` (level-0 side at scale 1) and cut to the best `keep`: entry `i` is
/// point `i`'s ranked list (what Fig. 6 counts "per 3D point").
pub fn per_point(
    found: &[TemplateHit],
    n_points: usize,
    window_px: f32,
    keep: usize,
    nms_fraction: f32,
) -> Vec<Vec<TemplateHit>> {
    let mut by_point: Vec<Vec<TemplateHit>> = vec![Vec::new(); n_points];
    for c in found {
        if let Some(v) = by_point.get_mut(c.point) {
            v.push(*c);
        }
    }
    let o = DetectOptions {
        keep,
        alpha: f32::NEG_INFINITY,
        nms_fraction,
        keep_per_level: 0,
    };
    by_point
        .into_iter()
        .map(|v| nms(v, window_px, &o))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::background::BackgroundStats;
    use crate::detect::lda::{LdaOptions, train_for_mesh};
    use crate::detect::viewpoints::ViewpointOptions;
    use crate::eval::scenes::{SceneConfig, SceneModel, generate};

    /// Skipping the rows of empty cells gives every window the plain correlation's score, to the bit,
    /// on maps where empty cells come alone, in runs and in whole rows.
    #[test]
    fn window_scores_equal_the_plain_correlation() {
        let mut rng = crate::rng::Pcg32::new(9, 4);
        let (mut scores, mut before) = (Vec::new(), Vec::new());
        for (nx, ny, c, empty) in [
            (23, 17, 5, 0.5),
            (12, 30, 7, 0.9),
            (9, 9, 9, 0.2),
            (40, 6, 3, 0.97),
        ] {
            let mut data = vec![0.0f32; nx * ny * HOG_DIMS];
            for (i, cell) in data.chunks_exact_mut(HOG_DIMS).enumerate() {
                // Whole empty rows as well as scattered empty cells.
                if (i / nx) % 4 == 3 || rng.uniform(0.0, 1.0) < empty {
                    continue;
                }
                for v in cell {
                    *v = rng.uniform(0.0, 0.4) as f32;
                }
            }
            let m = crate::image::hog::HogMap {
                cells_x: nx as u32,
                cells_y: ny as u32,
                sbin: 8,
                data,
            };
            let weights: Vec<f32> = (0..c * c * HOG_DIMS)
                .map(|_| rng.uniform(-1.0, 1.0) as f32)
                .collect();
            let bias = -0.37f32;
            window_scores(&weights, bias, c, &m, &mut scores, &mut before);
            let (wx, wy) = (nx + 1 - c, ny + 1 - c);
            let row_len = c * HOG_DIMS;
            let mut skipped = 0;
            for cy in 0..wy {
                for cx in 0..wx {
                    let mut s = bias;
                    for j in 0..c {
                        let at = ((cy + j) * nx + cx) * HOG_DIMS;
                        let h = &m.data[at..at + row_len];
                        skipped += usize::from(h.iter().all(|&v| v == 0.0));
                        s += dot(&weights[j * row_len..(j + 1) * row_len], h);
                    }
                    assert_eq!(
                        scores[cy * wx + cx].to_bits(),
                        s.to_bits(),
                        "window ({cx}, {cy}) of {nx} × {ny}, c {c}"
                    );
                }
            }
            assert!(skipped > 0, "{nx} × {ny}: nothing to skip");
        }
    }

    #[test]
    fn dot_matches_a_plain_sum() {
        let a: Vec<f32> = (0..93).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..93).map(|i| (i as f32 * 0.11).cos()).collect();
        let plain: f64 = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (*x as f64) * (*y as f64))
            .sum();
        assert!((dot(&a, &b) as f64 - plain).abs() < 1e-4);
    }

    /// Four clean scenes (no occluder, blur, noise or JPEG) of LACK over a smooth procedural
    /// background: the share of the model's 3D points whose top 10 detections hold a correct one
    /// (within 10 px of the true projection) is at least 0.3 over the four, with at least 5 such points
    /// in every scene (what RANSAC needs); and the resumable matcher gives what one call gives.
    const SCENES: u64 = 4;
    /// Measured 0.35 (14, 11, 6, 20 of 36 points; the 36 include self-occluded back corners).
    const MIN_RECALL: f64 = 0.3;

    #[test]
    fn render_then_detect_finds_correct_correspondences_on_a_clean_scene() {
        let stats = BackgroundStats::embedded().unwrap();
        let mesh = crate::model::catalog::by_name("lack").unwrap().mesh;
        let mut rng = crate::rng::Pcg32::new(4, 4);
        // A smooth background (a slow gradient and mild noise): the object's edges are the only ones.
        let bg = image::RgbImage::from_fn(640, 480, |x, y| {
            let v = (60 + x / 8 + y / 12) as u8 + rng.below(6) as u8;
            image::Rgb([v, v.saturating_add(20), v.saturating_sub(10)])
        });
        let config = SceneConfig {
            occluded_share: 0.0,
            degrade: false,
            ..SceneConfig::default()
        };
        let models = [SceneModel {
            name: "lack.glb",
            mesh: &mesh,
        }];
        let bank = train_for_mesh(
            &mesh,
            &stats,
            &ViewpointOptions::default(),
            &LdaOptions::default(),
        )
        .unwrap();
        let mut total = (0usize, 0usize);
        for index in 0..SCENES {
            let scene = generate(&models, std::slice::from_ref(&bg), &config, 21, index).unwrap();
            let gray = crate::image::gray::rgb_to_gray(&scene.image).unwrap();
            let pyramid = crate::detect::photo_pyramid(&gray).unwrap();
            let all = detect(&bank, &pyramid, &DetectOptions::default());
            let mut m = Matcher::new(DetectOptions::default());
            let mut steps = 0;
            while !m
                .step(&bank, &pyramid, 40 * template_cost(&bank, &pyramid))
                .finished
            {
                steps += 1;
            }
            assert!(steps >= 2);
            assert_eq!(m.correspondences(), &all[..]);
            let lists = per_point(&all, bank.points.len(), 24.0, 10, 0.5);
            let o = &scene.object;
            let cam = crate::Camera {
                intrinsics: crate::Intrinsics::new(o.focal_px, 640, 480).unwrap(),
                pose: o.pose,
            };
            let mut correct = 0;
            for (p, list) in bank.points.iter().zip(&lists) {
                let t = cam.project(&p.position).unwrap();
                correct += list.iter().any(|c| (c.pixel - t).norm() <= 10.0) as usize;
            }
            eprintln!(
                "scene {index}: {correct} of {} points with a correct detection in their top 10",
                bank.points.len()
            );
            assert!(correct >= 5, "scene {index}: only {correct} points");
            total.0 += correct;
            total.1 += bank.points.len();
        }
        let recall = total.0 as f64 / total.1 as f64;
        eprintln!("clean-scene recall of points: {recall:.2}");
        assert!(recall >= MIN_RECALL, "recall {recall:.2}");
    }
}

#[cfg(test)]
mod location_tests {
    use super::*;
    use crate::detect::background::BackgroundStats;
    use crate::detect::lda::{LdaOptions, train_for_mesh};
    use crate::detect::viewpoints::ViewpointOptions;
    use crate::image::hog::hog_pyramid;
    use crate::render::{EdgeOptions, render};

    /// Each template, run over the pyramid of its own cluster's rendered edge map, peaks at its
    /// point's projection: at least 80 % within 5 px at level 0 (the peak's scale is often not 1: a
    /// corner looks alike at several scales).
    #[test]
    fn templates_peak_at_their_own_point_in_their_own_render() {
        let stats = BackgroundStats::embedded().unwrap();
        let mesh = crate::model::catalog::by_name("micke").unwrap().mesh;
        let views = ViewpointOptions::default()
            .azimuth_steps(2)
            .elevations_deg(vec![25.0]);
        let bank = train_for_mesh(&mesh, &stats, &views, &LdaOptions::default()).unwrap();
        let c = &bank.clusters[0];
        let r = render(&mesh, &c.camera);
        let em = r.edge_map(&EdgeOptions::default());
        let img = crate::image::gray::GrayF32 {
            width: em.width,
            height: em.height,
            data: em.weights().iter().map(|v| v * 255.0).collect(),
        };
        let pyr = hog_pyramid(&img, &crate::detect::pyramid_params()).unwrap();
        let mut errs = Vec::new();
        for (i, t) in bank
            .templates
            .iter()
            .enumerate()
            .filter(|(_, t)| t.cluster == 0)
        {
            let d = detect_template(
                &bank,
                i,
                &pyr,
                &DetectOptions::default().keep(1).alpha(f32::NEG_INFINITY),
            );
            errs.push(((d[0].pixel - t.seed_pixel).norm(), d[0].scale));
        }
        eprintln!("{errs:?}");
        let good = errs.iter().filter(|e| e.0 <= 5.0).count();
        assert!(
            good * 10 >= errs.len() * 8,
            "{good} of {} within 5 px",
            errs.len()
        );
    }
}
