//! LDA patch detectors (docs/METHOD.md, Eq. 3): `β = Σ⁻¹ (Φ − μ)` for each 3D interest point and
//! viewpoint cluster where it is visible (Hariharan, Malik, Ramanan, ECCV 2012).
//!
//! - **Σ** for a template of `w × h` cells is block Toeplitz: block (i, j) between cells
//!   `p_i = (x_i, y_i)` and `p_j` is `Γ(p_j − p_i)` ([`super::background`]), so
//!   `Σ[31 i + a][31 j + b] = Γ(p_j − p_i)[a][b]`, plus `λ I` (the regulariser of Hariharan et al.;
//!   [`LdaOptions::lambda`]). Σ depends only on the template size, so it is factored **once** by
//!   Cholesky (nalgebra) and every template is one pair of triangular solves.
//! - **Φ** is the Felzenszwalb HOG (8-px cells) of the rendered model's edge map around the projected
//!   point, at the cluster's seed pose ([`super::viewpoints`]). Default 3 × 3 cells = 24 × 24 px:
//!   the paper's 20 × 20-px patch rounded up to whole 8-px cells (HOG cells must match the photo's
//!   pyramid, and 8 px is the cell DPM/LDA templates and the shipped statistics use; 2 × 2 cells,
//!   16 px, proved too little context for a corner to be told from any two crossing edges).
//! - **Score** of a window x (Eq. 2's `β_iᵀ Φ(x)`), standardised against the background: under the
//!   background model, `βᵀ(x − μ)` has mean 0 and variance `βᵀ Σ β = βᵀ (Φ − μ)`, so the stored
//!   template is `w = β / s`, `b = −βᵀμ / s` with `s = sqrt(βᵀ(Φ − μ))`, and `wᵀx + b` is in units of
//!   background standard deviations: α of Eq. 2 reads the same for every template, and a template
//!   scores exactly `s` on its own training patch.

use super::SBIN;
use super::background::{BackgroundError, BackgroundStats};
use super::viewpoints::ViewpointCluster;
use super::visibility::visible_in;
use crate::geometry::{Point2, Point3};
use crate::image::gray::GrayF32;
use crate::image::hog::{HOG_DIMS, hog};
use crate::model::interest::InterestPoint;
use crate::model::mesh::Mesh;
use crate::render::{EdgeOptions, Renderer};
use nalgebra::{DMatrix, DVector};

/// How templates are trained. `Default` is the project's setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LdaOptions {
    /// Template side in HOG cells (square templates). Default: 3 (24 px).
    pub cells: u32,
    /// Ridge added to Σ's diagonal (HOG units squared). Default: 0.01.
    pub lambda: f64,
    /// Relative depth tolerance of the visibility test ([`visible_in`]). Default: 0.02.
    pub visibility_tol: f64,
    /// A patch with fewer rendered edge pixels than this makes no template. Default: 6.
    pub min_edge_pixels: usize,
    /// A point's template is dropped when its Φ has at least this cosine similarity with one
    /// already kept for the same point from another cluster (near-identical neighbouring views cost
    /// detection time and add nothing). 1.0 or more keeps all. Default: 0.8 (on scenes over the training photos it cut templates by 3–4× and detection time with them, with the same Fig. 6 recall).
    pub dedupe_cosine: f32,
}

impl Default for LdaOptions {
    fn default() -> Self {
        Self {
            cells: 3,
            lambda: 0.01,
            visibility_tol: 0.02,
            min_edge_pixels: 6,
            dedupe_cosine: 0.8,
        }
    }
}

/// One LDA template: a standardised linear filter over `cells × cells` HOG cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// Index of the 3D interest point (into [`TemplateBank::points`]).
    pub point: usize,
    /// The interest point, model frame (metres).
    pub model_xyz: Point3,
    /// Viewpoint cluster id (into [`TemplateBank::clusters`]).
    pub cluster: usize,
    /// Side in cells.
    pub cells: u32,
    /// `w = β / s`, cell by cell, row by row, 31 values per cell (the [`crate::image::hog::HogMap`] layout).
    pub weights: Vec<f32>,
    /// `b = −βᵀμ / s`.
    pub bias: f32,
    /// Φ, the HOG of the training patch (same layout), for display and tests.
    pub phi: Vec<f32>,
    /// The rendered edge patch it was trained on (`cells·8` px square, 0/1), for display.
    pub patch: Vec<u8>,
    /// Where the point projects in the cluster's image, pixels.
    pub seed_pixel: Point2,
    /// `s = sqrt(βᵀ(Φ − μ))`: the score of the template on its own patch.
    pub self_score: f32,
}

impl Template {
    /// Score of a window whose cells are `x` (same layout as `weights`): `wᵀx + b`.
    pub fn score(&self, x: &[f32]) -> f32 {
        super::correspond::dot(&self.weights, x) + self.bias
    }
}

/// Every template of a model, with the points and clusters they refer to.
#[derive(Debug, Clone)]
pub struct TemplateBank {
    /// The 3D interest points.
    pub points: Vec<InterestPoint>,
    /// The viewpoint clusters.
    pub clusters: Vec<ViewpointCluster>,
    /// Templates, cluster by cluster, point by point.
    pub templates: Vec<Template>,
    /// The options used.
    pub options: LdaOptions,
}

/// Σ for a `w × h`-cell template (module docs), without the ridge.
pub fn assemble_sigma(
    stats: &BackgroundStats,
    w: u32,
    h: u32,
) -> Result<DMatrix<f64>, BackgroundError> {
    let need = w.max(h).saturating_sub(1);
    if need > stats.max_offset || w == 0 || h == 0 {
        return Err(BackgroundError::TemplateTooLarge {
            w,
            h,
            need,
            have: stats.max_offset,
        });
    }
    let cells: Vec<(i32, i32)> = (0..h as i32)
        .flat_map(|y| (0..w as i32).map(move |x| (x, y)))
        .collect();
    let n = cells.len() * HOG_DIMS;
    let mut s = DMatrix::<f64>::zeros(n, n);
    for (i, &(xi, yi)) in cells.iter().enumerate() {
        for (j, &(xj, yj)) in cells.iter().enumerate() {
            let Some(block) = stats.gamma_block(xj - xi, yj - yi) else {
                return Err(BackgroundError::TemplateTooLarge {
                    w,
                    h,
                    need,
                    have: stats.max_offset,
                });
            };
            for (a, row) in block.iter().enumerate() {
                for (b, &v) in row.iter().enumerate() {
                    s[(i * HOG_DIMS + a, j * HOG_DIMS + b)] = v as f64;
                }
            }
        }
    }
    Ok(s)
}

/// Why templates could not be trained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LdaError {
    /// The statistics do not cover the template size.
    #[error(transparent)]
    Background(#[from] BackgroundError),
    /// Σ + λI is not positive definite (λ too small for these statistics).
    #[error("the background covariance plus λ = {0} is not positive definite; use a larger λ")]
    NotPositiveDefinite(f64),
}

/// The factored `Σ + λI` of one template size: solves `β = (Σ + λI)⁻¹ (Φ − μ)`.
#[derive(Debug, Clone)]
pub struct LdaSolver {
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    mean: Vec<f32>,
    cells: usize,
}

impl LdaSolver {
    /// Assembles Σ for `cells × cells` and factors `Σ + λI` once.
    pub fn new(stats: &BackgroundStats, cells: u32, lambda: f64) -> Result<Self, LdaError> {
        let mut s = assemble_sigma(stats, cells, cells)?;
        for i in 0..s.nrows() {
            s[(i, i)] += lambda;
        }
        let chol = s.cholesky().ok_or(LdaError::NotPositiveDefinite(lambda))?;
        Ok(Self {
            chol,
            mean: stats.mean.clone(),
            cells: (cells * cells) as usize,
        })
    }

    /// The standardised template `(w, b, s)` of module docs for a patch feature Φ (`cells² · 31`
    /// values); `None` when Φ has the wrong length or equals the mean.
    pub fn solve(&self, phi: &[f32]) -> Option<(Vec<f32>, f32, f32)> {
        if phi.len() != self.cells * HOG_DIMS {
            return None;
        }
        let centred = DVector::from_iterator(
            phi.len(),
            phi.iter()
                .enumerate()
                .map(|(i, &v)| (v - self.mean[i % HOG_DIMS]) as f64),
        );
        let beta = self.chol.solve(&centred);
        let s2 = beta.dot(&centred);
        if !(s2 > 0.0 && s2.is_finite()) {
            return None;
        }
        let s = s2.sqrt();
        let bmu: f64 = beta
            .iter()
            .enumerate()
            .map(|(i, &b)| b * self.mean[i % HOG_DIMS] as f64)
            .sum();
        Some((
            beta.iter().map(|&b| (b / s) as f32).collect(),
            (-bmu / s) as f32,
            s as f32,
        ))
    }
}

/// The edge patch of side `side` px whose top-left pixel is `(x0, y0)` of a `w × h` edge buffer,
/// zero outside it, as a 0/255 image.
fn crop_padded(edges: &[u8], w: u32, h: u32, x0: i64, y0: i64, side: u32) -> GrayF32 {
    let mut data = vec![0.0f32; (side * side) as usize];
    for y in 0..side as i64 {
        for x in 0..side as i64 {
            let (sx, sy) = (x0 + x, y0 + y);
            if sx >= 0
                && sy >= 0
                && sx < w as i64
                && sy < h as i64
                && edges[(sy * w as i64 + sx) as usize] != 0
            {
                data[(y * side as i64 + x) as usize] = 255.0;
            }
        }
    }
    GrayF32 {
        width: side,
        height: side,
        data,
    }
}

/// Trains every template of a model: renders each cluster once, and for each interest point
/// visible there takes the `cells·8`-px patch centred on its projection (plus the one-cell ring HOG
/// drops), HOGs it and solves for β with one Cholesky factor shared by all.
pub fn train(
    mesh: &Mesh,
    points: &[InterestPoint],
    clusters: &[ViewpointCluster],
    stats: &BackgroundStats,
    options: &LdaOptions,
) -> Result<TemplateBank, LdaError> {
    let solver = LdaSolver::new(stats, options.cells.max(1), options.lambda)?;
    let mut renderer = Renderer::new();
    let mut templates = Vec::new();
    for c in clusters {
        train_cluster(
            mesh,
            points,
            c,
            &solver,
            options,
            &mut renderer,
            &mut templates,
        );
    }
    Ok(TemplateBank {
        points: points.to_vec(),
        clusters: clusters.to_vec(),
        templates,
        options: *options,
    })
}

/// The templates of one cluster (the resumable unit of [`train`]): appended to `templates`, which
/// holds those of the clusters trained before (for the per-point dedupe).
pub fn train_cluster(
    mesh: &Mesh,
    points: &[InterestPoint],
    c: &ViewpointCluster,
    solver: &LdaSolver,
    options: &LdaOptions,
    renderer: &mut Renderer,
    templates: &mut Vec<Template>,
) {
    let cells = options.cells.max(1);
    let side = cells * SBIN;
    let half = side as f64 / 2.0;
    let render = renderer.render(mesh, &c.camera);
    let em = render.edge_map(&EdgeOptions::default());
    let vis = visible_in(points, render, options.visibility_tol);
    for (pi, p) in points.iter().enumerate() {
        if !vis[pi] {
            continue;
        }
        let Some(uv) = c.camera.project(&p.position) else {
            continue;
        };
        let (ox, oy) = ((uv.x - half).round() as i64, (uv.y - half).round() as i64);
        let img = crop_padded(
            &em.data,
            em.width,
            em.height,
            ox - SBIN as i64,
            oy - SBIN as i64,
            side + 2 * SBIN,
        );
        let patch: Vec<u8> = (0..side)
            .flat_map(|y| (0..side).map(move |x| (y, x)))
            .map(|(y, x)| {
                (img.data[((y + SBIN) * (side + 2 * SBIN) + x + SBIN) as usize] > 0.0) as u8
            })
            .collect();
        if patch.iter().map(|&v| v as usize).sum::<usize>() < options.min_edge_pixels {
            continue;
        }
        let Ok(map) = hog(&img, SBIN) else { continue };
        let duplicate = templates.iter().any(|t: &Template| {
            t.point == pi && crate::image::hog::cosine(&t.phi, &map.data) >= options.dedupe_cosine
        });
        if duplicate {
            continue;
        }
        let Some((weights, bias, s)) = solver.solve(&map.data) else {
            continue;
        };
        templates.push(Template {
            point: pi,
            model_xyz: p.position,
            cluster: c.id,
            cells,
            weights,
            bias,
            phi: map.data,
            patch,
            seed_pixel: uv,
            self_score: s,
        });
    }
}

/// Everything at model load: interest points ([`crate::model::interest`], default options),
/// viewpoint clusters and templates.
pub fn train_for_mesh(
    mesh: &Mesh,
    stats: &BackgroundStats,
    views: &super::viewpoints::ViewpointOptions,
    options: &LdaOptions,
) -> Result<TemplateBank, LdaError> {
    let edges = crate::model::edges::MeshEdges::new(mesh);
    let points = crate::model::interest::interest_points(
        mesh,
        &edges,
        &crate::model::interest::InterestOptions::default(),
    );
    let clusters = super::viewpoints::viewpoint_clusters(mesh, views);
    train(mesh, &points, &clusters, stats, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::viewpoints::{ViewpointOptions, viewpoint_clusters};
    use crate::model::edges::MeshEdges;
    use crate::model::interest::{InterestOptions, interest_points};

    #[test]
    fn sigma_from_gamma_is_symmetric_positive_definite_and_block_toeplitz() {
        let stats = BackgroundStats::embedded().unwrap();
        let s = assemble_sigma(&stats, 3, 3).unwrap();
        assert_eq!(s.nrows(), 279);
        assert_eq!(s, s.transpose());
        // Without the ridge Σ is positive semi-definite but singular (HOG's 31 values are linearly
        // dependent: the 9 contrast-insensitive bins are sums of the 18 sensitive ones); with λ it is
        // positive definite, its smallest eigenvalue at least λ.
        let eig = s.clone().symmetric_eigen().eigenvalues;
        let (min, max) = eig
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
        eprintln!(
            "Σ eigenvalues: min {min:e}, max {max:e}, mean diagonal {:e}",
            s.trace() / 279.0
        );
        assert!(min > -1e-6 * max, "smallest eigenvalue {min}");
        let lambda = LdaOptions::default().lambda;
        let mut r = s.clone();
        for i in 0..279 {
            r[(i, i)] += lambda;
        }
        let eig_r = r.clone().symmetric_eigen().eigenvalues;
        assert!(eig_r.iter().all(|&e| e > 0.99 * lambda));
        assert!(r.cholesky().is_some());
        // Block Toeplitz: block (cell 0 → cell 4) = Γ(1, 1) = block (cell 4 → cell 8).
        let g = stats.gamma_block(1, 1).unwrap();
        for a in 0..31 {
            for b in 0..31 {
                assert_eq!(s[(a, 4 * 31 + b)], g[a][b] as f64);
                assert_eq!(s[(4 * 31 + a, 8 * 31 + b)], g[a][b] as f64);
            }
        }
        assert!(assemble_sigma(&stats, 6, 6).is_err());
    }

    #[test]
    fn template_scores_its_own_patch_above_background_patches() {
        let stats = BackgroundStats::embedded().unwrap();
        let mesh = crate::model::catalog::by_name("lack").unwrap().mesh;
        let pts = interest_points(&mesh, &MeshEdges::new(&mesh), &InterestOptions::default());
        let clusters = viewpoint_clusters(
            &mesh,
            &ViewpointOptions::default()
                .azimuth_steps(2)
                .elevations_deg(vec![25.0]),
        );
        let bank = train(&mesh, &pts, &clusters, &stats, &LdaOptions::default()).unwrap();
        assert!(
            bank.templates.len() >= 8,
            "{} templates",
            bank.templates.len()
        );
        // Background windows: every 3×3 window of the HOG of a cluttered synthetic edge image
        // (random rectangles' outlines, the statistics' kind of structure).
        let mut rng = crate::rng::Pcg32::new(11, 3);
        let (w, h) = (320u32, 240u32);
        let mut e = vec![0u8; (w * h) as usize];
        for _ in 0..60 {
            let (x0, y0) = (rng.below(w - 20), rng.below(h - 20));
            let (x1, y1) = (
                (x0 + 4 + rng.below(60)).min(w - 1),
                (y0 + 4 + rng.below(60)).min(h - 1),
            );
            for x in x0..=x1 {
                e[(y0 * w + x) as usize] = 1;
                e[(y1 * w + x) as usize] = 1;
            }
            for y in y0..=y1 {
                e[(y * w + x0) as usize] = 1;
                e[(y * w + x1) as usize] = 1;
            }
        }
        let img = GrayF32 {
            width: w,
            height: h,
            data: e.iter().map(|&v| v as f32 * 255.0).collect(),
        };
        let map = hog(&img, 8).unwrap();
        let n = (map.cells_x as usize, map.cells_y as usize);
        let mut beaten = 0usize;
        for t in &bank.templates {
            // Its own patch scores s exactly (standardisation), and above every background window.
            assert!((t.score(&t.phi) - t.self_score).abs() < 1e-3 * t.self_score.max(1.0));
            let mut best = f32::NEG_INFINITY;
            for cy in 0..n.1 - 2 {
                for cx in 0..n.0 - 2 {
                    let x: Vec<f32> = (0..3)
                        .flat_map(|j| {
                            map.data[((cy + j) * n.0 + cx) * 31..((cy + j) * n.0 + cx + 3) * 31]
                                .to_vec()
                        })
                        .collect();
                    best = best.max(t.score(&x));
                }
            }
            beaten += (t.self_score > best) as usize;
        }
        assert_eq!(
            beaten,
            bank.templates.len(),
            "templates beaten by a background window"
        );
    }
}
