//! G(P): the global alignment features of one candidate pose (docs/METHOD.md, Eqs. 5–8), from a render
//! of the model at P over a region of interest around the candidate's projected box.
//!
//! **The feature vector** (this is the one place that defines it; [`FEATURE_NAMES`] spells it):
//!
//! | index | name | meaning |
//! |---|---|---|
//! | 0 | `hog_cos` | Eq. 6, first term: cosine of the fine HOG (2-px cells) of the photo's edge map and of the render's edge map over the window |
//! | 1 | `hog_cos_masked` | Eq. 6, second term: the same with the photo's HOG computed by `hog_masked` inside the rendered mask only (cells at least 25 % covered), so it is normalised within the proposal |
//! | 2 | `region` | Eq. 7 (reading of docs/METHOD.md): \|R_P\| / Σ \|R_j\| over superpixels R_j with \|R_P ∩ R_j\| > 0.1 \|R_j\|; 1 when superpixels stay inside the outline |
//! | 3–6 | `chamfer_10`, `_25`, `_50`, `_inf` | Eq. 8: truncated symmetric chamfer in pixels between rendered edges A and photo edges B in the window, τ = 10, 25, 50, ∞ (lower is better) |
//! | 7 | `texture_chi2` | f_texture: χ² distance between uniform-LBP histograms of a 3-px band inside the rendered outline and a 3-px band outside it (higher = the outline separates textures) |
//! | 8–13 | `corr_gt0` … `corr_gt5` | f_corr: entry i is 1 when more than i good correspondences support P, else 0 (the caller's count) |
//!
//! **Window** (the reading of Eq. 8's "B restricted to a window around the proposal"): the box of
//! the candidate's projected bounding-box corners, grown by 15 % of its larger side (at least 12 px)
//! on every side, clipped to the image, its origin moved down to even pixels so that fine-HOG
//! cells of the window line up with those of the whole photo. Both HOG cosines, the chamfer's B
//! term, superpixel counting and the LBP bands are computed inside it. The A term reads the photo's
//! whole-image distance transform (the nearest photo edge may lie outside the window).
//!
//! **Degenerate candidates**: when the model is behind the camera, wholly outside the image, or
//! renders no pixel, the vector is [`GlobalScorer::EMPTY`]-like: cosines, region and texture 0, each
//! chamfer at its cap (τ, and the image diagonal for τ = ∞), so such a pose never looks good.

use super::ScoreError;
use super::image_side::{FINE_SBIN, PhotoFeatures};
use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use crate::image::canny::EdgeMap;
use crate::image::distance::{CHAMFER_TAUS, distance_transform_only};
use crate::image::gray::GrayF32;
use crate::image::hog::{HOG_DIMS, HogCellMask, HogMap, cosine, hog, hog_masked};
use crate::image::lbp::{chi2, silhouette_bands};
use crate::model::mesh::Mesh;
use crate::render::{EdgeOptions, Mask, RenderedEdges, Renderer};

/// Number of f_corr entries.
pub const CORR_BITS: usize = 6;
/// Length of G(P).
pub const FEATURE_DIM: usize = 8 + CORR_BITS;
/// The name of every entry of G(P), in order (table in the module docs).
pub const FEATURE_NAMES: [&str; FEATURE_DIM] = [
    "hog_cos",
    "hog_cos_masked",
    "region",
    "chamfer_10",
    "chamfer_25",
    "chamfer_50",
    "chamfer_inf",
    "texture_chi2",
    "corr_gt0",
    "corr_gt1",
    "corr_gt2",
    "corr_gt3",
    "corr_gt4",
    "corr_gt5",
];
/// Index of the first chamfer entry.
pub const CHAMFER_INDEX: usize = 3;
/// Index of the first f_corr entry.
pub const CORR_INDEX: usize = 8;
/// Width in pixels of the LBP bands along the outline. Default: 3.
pub const BAND_PX: f32 = 3.0;
/// Fraction of a superpixel the proposal must cover for it to count in Eq. 7.
pub const REGION_OVERLAP: f64 = 0.1;
/// Fraction of a HOG cell the mask must cover for the cell to count in Eq. 6's second term.
pub const HOG_MASK_FRACTION: f32 = 0.25;

/// A proposal (a candidate pose to score): the pose of the model and the focal length it is seen
/// with. Not [`crate::search::Candidate`], the search's pose with its support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proposal {
    /// Model-to-camera pose ([`crate::geometry::camera`]).
    pub pose: ModelToCamera,
    /// Focal length in pixels.
    pub focal_px: f64,
}

impl Proposal {
    /// The camera of this candidate for an image of `width × height` pixels.
    pub fn camera(&self, width: u32, height: u32) -> Result<Camera, ScoreError> {
        let intrinsics = Intrinsics::new(self.focal_px, width, height)
            .map_err(|_| ScoreError::BadFocal(self.focal_px))?;
        Ok(Camera {
            intrinsics,
            pose: self.pose,
        })
    }

    /// The box `[x0, y0, x1, y1]` (pixels, unclipped) of the projected corners of the mesh's bounding
    /// box, or `None` when a corner is not in front of the camera.
    pub fn projected_box(&self, mesh: &Mesh, width: u32, height: u32) -> Option<[f64; 4]> {
        let cam = self.camera(width, height).ok()?;
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for c in mesh.bounds().corners() {
            let p = cam.project(&c)?;
            b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
        b.iter().all(|v| v.is_finite()).then_some(b)
    }
}

/// The window (module docs) for a candidate: `[x0, y0, x1, y1)` in image pixels, `x0`, `y0` even;
/// `None` when it would be empty. When a box corner is behind the camera the window is the image.
pub fn window(mesh: &Mesh, candidate: &Proposal, width: u32, height: u32) -> Option<[u32; 4]> {
    let [x0, y0, x1, y1] = match candidate.projected_box(mesh, width, height) {
        Some(b) => {
            let m = (0.15 * (b[2] - b[0]).max(b[3] - b[1])).max(12.0);
            [b[0] - m, b[1] - m, b[2] + m, b[3] + m]
        }
        None => [0.0, 0.0, width as f64, height as f64],
    };
    let clamp = |v: f64, hi: u32| v.floor().clamp(0.0, hi as f64) as u32;
    let (x0, y0) = (clamp(x0, width) & !1, clamp(y0, height) & !1);
    let (x1, y1) = (clamp(x1.ceil(), width), clamp(y1.ceil(), height));
    (x1 > x0 + 2 && y1 > y0 + 2).then_some([x0, y0, x1, y1])
}

/// Computes G(P) for candidates, keeping its buffers (renderer, masks) between calls.
#[derive(Debug, Clone)]
pub struct GlobalScorer {
    renderer: Renderer,
    edge_options: EdgeOptions,
    render_edges: RenderedEdges,
    mask: Mask,
    region_counts: Vec<u32>,
    /// A G(P) in progress ([`Self::begin`], [`Self::resume`]) and its render's HOG.
    pending: Option<Pending>,
    render_hog: Option<HogMap>,
}

/// The state of a G(P) between its parts: the render, its mask and edge map are the scorer's.
#[derive(Debug, Clone, Copy)]
struct Pending {
    out: [f64; FEATURE_DIM],
    /// The next part: 0 the chamfer (Eq. 8), 1 and 2 the HOG cosines (Eq. 6), 3 region and texture.
    part: u8,
    origin: [u32; 2],
    size: (u32, u32),
    area: usize,
}

impl Default for GlobalScorer {
    fn default() -> Self {
        Self {
            renderer: Renderer::new(),
            edge_options: EdgeOptions::default(),
            render_edges: RenderedEdges {
                width: 0,
                height: 0,
                data: Vec::new(),
            },
            mask: Mask {
                width: 0,
                height: 0,
                data: Vec::new(),
            },
            region_counts: Vec::new(),
            pending: None,
            render_hog: None,
        }
    }
}

impl GlobalScorer {
    /// A scorer with the render edge options of [`EdgeOptions::default`] (silhouette, creases over
    /// 30°, depth discontinuities).
    pub fn new() -> Self {
        Self::default()
    }

    /// The vector of a degenerate candidate for an image of `width × height` (module docs).
    pub fn empty_features(width: u32, height: u32) -> [f64; FEATURE_DIM] {
        let mut f = [0.0; FEATURE_DIM];
        let diag = ((width as f64).powi(2) + (height as f64).powi(2)).sqrt();
        for (k, tau) in CHAMFER_TAUS.iter().enumerate() {
            f[CHAMFER_INDEX + k] = 2.0 * (*tau as f64).min(diag);
        }
        f
    }

    /// The f_corr entries for `good` correspondences: entry i is 1 when `good > i`.
    pub fn corr_bits(good: u32) -> [f64; CORR_BITS] {
        std::array::from_fn(|i| f64::from(u8::from(good as usize > i)))
    }

    /// The render behind the last [`Self::features`] call if it was made at `candidate`'s camera for
    /// a `width × height` photo (over the candidate's window), so that other measures of the same
    /// pose need not render it again; `None` otherwise.
    pub fn render_at(
        &self,
        candidate: &Proposal,
        width: u32,
        height: u32,
    ) -> Option<&crate::render::Render> {
        let render = self.renderer.last();
        (candidate.camera(width, height).ok()? == render.camera).then_some(render)
    }

    /// G(P) of `candidate` against `photo` (layout in the module docs), `good_correspondences`
    /// being the number of good correspondences supporting it (0 when unknown). The same as
    /// [`Self::begin`] then [`Self::resume`] until it gives the vector.
    pub fn features(
        &mut self,
        mesh: &Mesh,
        photo: &PhotoFeatures,
        candidate: &Proposal,
        good_correspondences: u32,
    ) -> Result<[f64; FEATURE_DIM], ScoreError> {
        if let Some(out) = self.begin(mesh, photo, candidate, good_correspondences)? {
            return Ok(out);
        }
        loop {
            if let Some(out) = self.resume(photo)? {
                return Ok(out);
            }
        }
    }

    /// Starts G(P) of `candidate` in parts, so that a caller with a frame budget can spread it over
    /// several slices: renders the candidate over its window (its mask and edge map); the vector
    /// when nothing more is needed (nothing renders), else `None` and [`Self::resume`] does the rest,
    /// a part per call: the chamfer (Eq. 8), the render's HOG and its cosine with the photo's, the
    /// masked HOG and its cosine (Eq. 6), region and texture (Eq. 7,
    /// f_texture). Between the calls the scorer must not be used for another candidate.
    pub fn begin(
        &mut self,
        mesh: &Mesh,
        photo: &PhotoFeatures,
        candidate: &Proposal,
        good_correspondences: u32,
    ) -> Result<Option<[f64; FEATURE_DIM]>, ScoreError> {
        self.pending = None;
        let (w, h) = (photo.width, photo.height);
        let mut out = Self::empty_features(w, h);
        out[CORR_INDEX..].copy_from_slice(&Self::corr_bits(good_correspondences));
        let cam = candidate.camera(w, h)?;
        let Some(roi) = window(mesh, candidate, w, h) else {
            return Ok(Some(out));
        };
        let render = self
            .renderer
            .render_with(mesh, &cam, &super::window_render(roi));
        render.mask_into(&mut self.mask);
        let area = self.mask.area();
        if area == 0 {
            return Ok(Some(out));
        }
        render.edge_map_into(&self.edge_options, &mut self.render_edges);
        self.pending = Some(Pending {
            out,
            part: 0,
            origin: render.origin,
            size: (render.width, render.height),
            area,
        });
        Ok(None)
    }

    /// The next part of the G(P) that [`Self::begin`] started; the vector after the last part.
    /// Without one in progress, an error.
    pub fn resume(
        &mut self,
        photo: &PhotoFeatures,
    ) -> Result<Option<[f64; FEATURE_DIM]>, ScoreError> {
        let Some(mut pending) = self.pending.take() else {
            return Err(ScoreError::Inconsistent(
                "G(P) resumed without a candidate in progress".into(),
            ));
        };
        let [ox, oy] = pending.origin;
        let (rw, rh) = pending.size;
        let full_w = photo.width as usize;
        let out = &mut pending.out;
        match pending.part {
            0 => {
                // Eq. 8: the truncated symmetric chamfer.
                let a: Vec<(u32, u32)> = self
                    .render_edges
                    .pixels()
                    .into_iter()
                    .map(|[x, y]| (x, y))
                    .collect();
                let render_px = EdgeMap::from_raw(rw, rh, self.render_edges.data.clone())?;
                let dt_render = distance_transform_only(&render_px);
                let mut b: Vec<(u32, u32)> = Vec::new();
                photo
                    .edges
                    .edges_in([ox, oy, ox + rw, oy + rh], |x, y| b.push((x - ox, y - oy)));
                for (k, &tau) in CHAMFER_TAUS.iter().enumerate() {
                    let cap = out[CHAMFER_INDEX + k] * 0.5;
                    let ab = if a.is_empty() {
                        cap
                    } else {
                        a.iter()
                            .map(|&(x, y)| {
                                (photo.distance.dist(x + ox, y + oy).min(tau) as f64).min(cap)
                            })
                            .sum::<f64>()
                            / a.len() as f64
                    };
                    let ba = if b.is_empty() {
                        0.0
                    } else {
                        b.iter()
                            .map(|&(x, y)| (dt_render.dist(x, y).min(tau) as f64).min(cap))
                            .sum::<f64>()
                            / b.len() as f64
                    };
                    out[CHAMFER_INDEX + k] = ab + ba;
                }
            }
            1 => {
                let render_px = EdgeMap::from_raw(rw, rh, self.render_edges.data.clone())?;
                // Eq. 6: fine HOG of both edge maps over the window.
                let render_hog = hog(&render_px.to_gray(), FINE_SBIN)?;
                let (cx0, cy0) = (ox / FINE_SBIN, oy / FINE_SBIN);
                let mut photo_window = vec![0.0f32; render_hog.data.len()];
                for cy in 0..render_hog.cells_y {
                    for cx in 0..render_hog.cells_x {
                        if let Some(src) = photo.edge_hog.cell(cx + cx0, cy + cy0) {
                            let i = (cy * render_hog.cells_x + cx) as usize * HOG_DIMS;
                            if let Some(dst) = photo_window.get_mut(i..i + HOG_DIMS) {
                                dst.copy_from_slice(src);
                            }
                        }
                    }
                }
                out[0] = cosine(&photo_window, &render_hog.data) as f64;
                self.render_hog = Some(render_hog);
            }
            2 => {
                let render_hog = self.render_hog.take().ok_or_else(|| {
                    ScoreError::Inconsistent("G(P): the render's HOG is missing".into())
                })?;
                let mut crop = Vec::with_capacity(rw as usize * rh as usize);
                for y in oy..oy + rh {
                    let row = y as usize * full_w;
                    crop.extend(
                        photo.edges.data[row + ox as usize..row + (ox + rw) as usize]
                            .iter()
                            .map(|&v| v as f32 * 255.0),
                    );
                }
                let crop = GrayF32::from_raw(rw, rh, crop)?;
                let cell_mask = HogCellMask::from_pixels(
                    &self.mask.data,
                    rw,
                    rh,
                    FINE_SBIN,
                    HOG_MASK_FRACTION,
                )?;
                let masked = hog_masked(&crop, FINE_SBIN, &cell_mask)?;
                out[1] = cosine(&masked.data, &render_hog.data) as f64;
            }
            _ => {
                let area = pending.area;
                // Eq. 7: superpixels substantially touched by the proposal.
                let sp = &photo.superpixels;
                self.region_counts.clear();
                self.region_counts.resize(sp.count as usize, 0);
                let mut touched = Vec::new();
                for y in 0..rh {
                    for x in 0..rw {
                        if self.mask.data[(y * rw + x) as usize] == 0 {
                            continue;
                        }
                        let l = sp.labels[(y + oy) as usize * full_w + (x + ox) as usize] as usize;
                        if let Some(c) = self.region_counts.get_mut(l) {
                            if *c == 0 {
                                touched.push(l);
                            }
                            *c += 1;
                        }
                    }
                }
                let total: f64 = touched
                    .iter()
                    .filter_map(|&l| {
                        let size = *sp.sizes.get(l)? as f64;
                        (self.region_counts[l] as f64 > REGION_OVERLAP * size).then_some(size)
                    })
                    .sum();
                out[2] = if total > 0.0 {
                    area as f64 / total
                } else {
                    0.0
                };

                // f_texture: LBP histograms in thin bands inside and outside the outline.
                let (band_in, band_out) = silhouette_bands(&self.mask.data, rw, rh, BAND_PX)?;
                let bins = photo.lbp.method.bins(photo.lbp.p);
                let (mut hin, mut hout) = (vec![0.0f32; bins], vec![0.0f32; bins]);
                for y in 0..rh {
                    for x in 0..rw {
                        let i = (y * rw + x) as usize;
                        let code = photo.lbp.codes[(y + oy) as usize * full_w + (x + ox) as usize]
                            as usize;
                        if band_in[i] != 0 {
                            if let Some(v) = hin.get_mut(code) {
                                *v += 1.0;
                            }
                        } else if band_out[i] != 0 {
                            if let Some(v) = hout.get_mut(code) {
                                *v += 1.0;
                            }
                        }
                    }
                }
                let normalise = |hist: &mut Vec<f32>| {
                    let s: f32 = hist.iter().sum();
                    if s > 0.0 {
                        hist.iter_mut().for_each(|v| *v /= s);
                    }
                };
                normalise(&mut hin);
                normalise(&mut hout);
                out[7] = chi2(&hin, &hout) as f64;
                return Ok(Some(*out));
            }
        }
        pending.part += 1;
        self.pending = Some(pending);
        Ok(None)
    }
}
