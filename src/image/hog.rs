//! Histograms of oriented gradients in Felzenszwalb's 31-dimensional form, a pyramid of them, and
//! the fine HOG of Eq. 6 with its mask-restricted variant.
//!
//! Source: P. Felzenszwalb, R. Girshick, D. McAllester, D. Ramanan, "Object Detection with
//! Discriminatively Trained Part Based Models", PAMI 2010, Sec. 6, and its `features.cc`
//! (voc-release), which this file follows step for step: central differences, 18 contrast-sensitive
//! orientation bins chosen by dot products with fixed unit vectors (no `atan2`), bilinear spatial
//! voting into `sbin × sbin` cells, four 2×2-cell block normalisations truncated at 0.2.
//! Hand-written: `imageproc::hog` is Dalal–Triggs HOG (unsigned bins, block-major layout), not this
//! 31-dimensional variant.
//!
//! **Feature layout.** A [`HogMap`] of `cells_x × cells_y` cells stores, for cell `(cx, cy)`, the 31
//! values `data[(cy * cells_x + cx) * 31 + k]`:
//! - `k = 0..18`: contrast-sensitive orientations, bin `o` centred on `o · 20°` from +x towards +y
//!   (image y points down), each the sum of its four normalisations / 2;
//! - `k = 18..27`: contrast-insensitive orientations (`o` and `o + 9` merged), `o · 20°` mod 180°;
//! - `k = 27..31`: the four "texture" energies (sum over the 18 bins under normalisation `n1..n4`,
//!   times 0.2357), `n1` the block to the lower right of the cell, `n2` upper right, `n3` lower left,
//!   `n4` upper left.
//!
//! As in `features.cc`, the image is divided into `round(w / sbin) × round(h / sbin)` histogram cells
//! and the outermost ring is dropped, so output cell `(cx, cy)` covers input pixels
//! `[(cx + 1)·sbin, (cx + 2)·sbin) × [(cy + 1)·sbin, (cy + 2)·sbin)`.

use super::gradient::UNIT_20DEG;
use super::gray::{FeatureError, GrayF32};
use crate::geometry::det;

/// Values per HOG cell.
pub const HOG_DIMS: usize = 31;

/// Felzenszwalb's normalisation epsilon (on 0–255 intensities).
const EPS: f32 = 0.0001;

/// A grid of 31-dimensional HOG cells (layout in the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct HogMap {
    /// Cells across.
    pub cells_x: u32,
    /// Cells down.
    pub cells_y: u32,
    /// Cell side in pixels of the image it was computed on.
    pub sbin: u32,
    /// `cells_x * cells_y * 31` values, cell by cell, row by row.
    pub data: Vec<f32>,
}

impl HogMap {
    /// The 31 values of cell `(cx, cy)`, or `None` outside the grid.
    pub fn cell(&self, cx: u32, cy: u32) -> Option<&[f32]> {
        if cx >= self.cells_x || cy >= self.cells_y {
            return None;
        }
        let i = (cy as usize * self.cells_x as usize + cx as usize) * HOG_DIMS;
        self.data.get(i..i + HOG_DIMS)
    }

    /// The top-left corner of cell `(cx, cy)` in pixels of the image it was computed on.
    pub fn cell_origin_px(&self, cx: u32, cy: u32) -> (u32, u32) {
        ((cx + 1) * self.sbin, (cy + 1) * self.sbin)
    }
}

/// A mask over the histogram cells of an image, built from a pixel mask ([`HogCellMask::from_pixels`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HogCellMask {
    /// Histogram cells across (`round(w / sbin)`, before the outer ring is dropped).
    pub blocks_x: u32,
    /// Histogram cells down.
    pub blocks_y: u32,
    /// One flag per histogram cell, row by row.
    pub keep: Vec<bool>,
}

impl HogCellMask {
    /// Keeps each `sbin × sbin` histogram cell whose pixels are at least `min_fraction` inside the
    /// pixel mask (`mask[y * width + x] != 0`; e.g. the rendered object's silhouette).
    pub fn from_pixels(
        mask: &[u8],
        width: u32,
        height: u32,
        sbin: u32,
        min_fraction: f32,
    ) -> Result<Self, FeatureError> {
        super::gray::check_size(width, height)?;
        if mask.len() != width as usize * height as usize {
            return Err(FeatureError::BadLength {
                width,
                height,
                len: mask.len(),
            });
        }
        check_sbin(sbin)?;
        let (bx, by) = blocks(width, height, sbin);
        let (w, s) = (width as usize, sbin as usize);
        let mut keep = vec![false; bx * by];
        for cy in 0..by {
            for cx in 0..bx {
                let (mut inside, mut total) = (0usize, 0usize);
                for y in cy * s..((cy + 1) * s).min(height as usize) {
                    for x in cx * s..((cx + 1) * s).min(w) {
                        total += 1;
                        inside += (mask[y * w + x] != 0) as usize;
                    }
                }
                keep[cy * bx + cx] = total > 0 && inside as f32 >= min_fraction * total as f32;
            }
        }
        Ok(Self {
            blocks_x: bx as u32,
            blocks_y: by as u32,
            keep,
        })
    }
}

fn check_sbin(sbin: u32) -> Result<(), FeatureError> {
    if sbin < 2 {
        return Err(FeatureError::BadParameter {
            name: "sbin",
            value: sbin.to_string(),
            rule: "at least 2 pixels",
        });
    }
    Ok(())
}

/// Histogram cells across and down: `round(w / sbin)`, `round(h / sbin)`.
fn blocks(width: u32, height: u32, sbin: u32) -> (usize, usize) {
    let r = |n: u32| ((n as f64 / sbin as f64) + 0.5).floor() as usize;
    (r(width), r(height))
}

/// Felzenszwalb HOG of `img` with `sbin × sbin`-pixel cells (8 for the detectors, 2 for Eq. 6's
/// fine HOG). Images smaller than 3 cells a side give an empty map (0 cells).
pub fn hog(img: &GrayF32, sbin: u32) -> Result<HogMap, FeatureError> {
    hog_impl(img, sbin, None)
}

/// HOG normalised within a mask only (Eq. 6, second similarity): histogram cells outside `mask`
/// count as empty, so neither their gradients nor their energy enter any normalisation, and their
/// output cells are zero. `mask` must have been built for this image size and `sbin`.
pub fn hog_masked(img: &GrayF32, sbin: u32, mask: &HogCellMask) -> Result<HogMap, FeatureError> {
    let (bx, by) = blocks(img.width, img.height, sbin);
    if mask.blocks_x as usize != bx || mask.blocks_y as usize != by {
        return Err(FeatureError::BadParameter {
            name: "cell mask",
            value: format!("{}×{} cells", mask.blocks_x, mask.blocks_y),
            rule: "built for the same image size and cell size",
        });
    }
    hog_impl(img, sbin, Some(mask))
}

fn hog_impl(img: &GrayF32, sbin: u32, mask: Option<&HogCellMask>) -> Result<HogMap, FeatureError> {
    let mut b = HogBuilder::new(img, sbin)?;
    b.rows(img, usize::MAX)?;
    Ok(b.finish(mask))
}

/// [`hog`] in parts, so that a large image's HOG can be spread over several slices of work: the
/// orientation histograms a band of rows at a time ([`HogBuilder::rows`], rows in the same order
/// as one pass, so the sums are the same to the bit), then the normalisation and the features
/// ([`HogBuilder::finish`]).
#[derive(Debug, Clone)]
pub struct HogBuilder {
    sbin: u32,
    w: usize,
    h: usize,
    bx: usize,
    by: usize,
    ox: usize,
    oy: usize,
    vis_x: usize,
    vis_y: usize,
    /// The next histogram row.
    y: usize,
    /// hist[(cy * bx + cx) * 18 + o]
    hist: Vec<f32>,
    mag: Vec<f32>,
    bin: Vec<u8>,
    /// Bilinear spatial weights along x, the same for every row.
    wx: Vec<(isize, f32)>,
    /// Per image row: [`ROW_UNKNOWN`], [`ROW_ZERO`] (every pixel 0) or [`ROW_NONZERO`]. Edge maps
    /// are mostly empty rows, whose gradients need not be computed.
    zero_rows: Vec<u8>,
    /// Whether rows, pixels and cells without gradient are skipped (always, but for the test that
    /// checks the skipping against the full loops).
    skip_empty: bool,
}

const ROW_UNKNOWN: u8 = 0;
const ROW_ZERO: u8 = 1;
const ROW_NONZERO: u8 = 2;

/// Whether every pixel of row `r` of `img` is 0, remembered in `flags`.
fn zero_row(flags: &mut [u8], img: &GrayF32, r: usize) -> bool {
    let Some(flag) = flags.get_mut(r) else {
        return false;
    };
    if *flag == ROW_UNKNOWN {
        // An OR over the bits in blocks (vectorised), not a short-circuiting `all`.
        let nonzero = img
            .row(r)
            .chunks(16)
            .any(|c| c.iter().fold(0u32, |a, &v| a | (v != 0.0) as u32) != 0);
        *flag = if nonzero { ROW_NONZERO } else { ROW_ZERO };
    }
    *flag == ROW_ZERO
}

impl HogBuilder {
    /// A HOG of `img` (its size; the pixels are read by [`Self::rows`]) with `sbin`-pixel cells.
    pub fn new(img: &GrayF32, sbin: u32) -> Result<Self, FeatureError> {
        check_sbin(sbin)?;
        let (w, h) = (img.w(), img.h());
        let (bx, by) = blocks(img.width, img.height, sbin);
        let (ox, oy) = (bx.saturating_sub(2), by.saturating_sub(2));
        crate::work::add(crate::work::Kernel::HogCells, (ox * oy) as u64);
        let s = sbin as usize;
        let empty = ox == 0 || oy == 0 || w < 3 || h < 3;
        let (vis_x, vis_y) = if empty { (0, 0) } else { (bx * s, by * s) };
        let wx = (0..vis_x)
            .map(|x| {
                let xp = (x as f64 + 0.5) / s as f64 - 0.5;
                let ix = xp.floor();
                (ix as isize, (xp - ix) as f32)
            })
            .collect();
        let hist = if empty {
            Vec::new()
        } else {
            vec![0.0f32; bx * by * 18]
        };
        Ok(Self {
            sbin,
            w,
            h,
            bx,
            by,
            ox,
            oy,
            vis_x,
            vis_y,
            y: 1,
            hist,
            mag: vec![0.0; vis_x],
            bin: vec![0; vis_x],
            wx,
            zero_rows: Vec::new(),
            skip_empty: true,
        })
    }

    /// The histograms of the next `n` rows of `img` (the image [`Self::new`] was given); true when
    /// every row is done.
    pub fn rows(&mut self, img: &GrayF32, n: usize) -> Result<bool, FeatureError> {
        if (img.w(), img.h()) != (self.w, self.h) {
            return Err(FeatureError::BadParameter {
                name: "image",
                value: format!("{} × {}", img.width, img.height),
                rule: "the size the HOG was started with",
            });
        }
        let (s, w, h, bx, by, vis_x) = (
            self.sbin as usize,
            self.w,
            self.h,
            self.bx,
            self.by,
            self.vis_x,
        );
        let (hist, mag, bin, wx) = (&mut self.hist, &mut self.mag, &mut self.bin, &self.wx);
        let skip = self.skip_empty;
        if self.zero_rows.len() != h {
            self.zero_rows = vec![ROW_UNKNOWN; h];
        }
        let zero_rows = &mut self.zero_rows;
        let stop = self.y.saturating_add(n).min(self.vis_y.saturating_sub(1));
        for y in self.y..stop {
            // features.cc clamps the sample position into [1, dim − 2].
            let sy = y.min(h - 2);
            if skip && (sy - 1..=sy + 1).all(|r| zero_row(zero_rows, img, r)) {
                // No gradient anywhere on this row: every vote below would add +0.0.
                continue;
            }
            let (up, mid, down) = (img.row(sy - 1), img.row(sy), img.row(sy + 1));
            for x in 1..vis_x - 1 {
                let sx = x.min(w - 2);
                let dx = mid[sx + 1] - mid[sx - 1];
                let dy = down[sx] - up[sx];
                if skip && dx == 0.0 && dy == 0.0 {
                    mag[x] = 0.0;
                    bin[x] = 0;
                    continue;
                }
                let mut best = 0.0f32;
                let mut best_o = 0u8;
                for (o, &(u, v)) in UNIT_20DEG.iter().enumerate() {
                    let dot = u * dx + v * dy;
                    if dot > best {
                        best = dot;
                        best_o = o as u8;
                    } else if -dot > best {
                        best = -dot;
                        best_o = o as u8 + 9;
                    }
                }
                mag[x] = (dx * dx + dy * dy).sqrt();
                bin[x] = best_o;
            }
            let yp = (y as f64 + 0.5) / s as f64 - 0.5;
            let iy = yp.floor() as isize;
            let vy0 = (yp - yp.floor()) as f32;
            let vy1 = 1.0 - vy0;
            for x in 1..vis_x - 1 {
                let (ix, vx0) = wx[x];
                let vx1 = 1.0 - vx0;
                let (v, o) = (mag[x], bin[x] as usize);
                if skip && v == 0.0 {
                    // wgt · 0 = +0.0 added to a sum that is never −0.0: skipping it is exact.
                    continue;
                }
                let mut add = |cx: isize, cy: isize, wgt: f32| {
                    if cx >= 0 && cy >= 0 && (cx as usize) < bx && (cy as usize) < by {
                        hist[(cy as usize * bx + cx as usize) * 18 + o] += wgt * v;
                    }
                };
                add(ix, iy, vx1 * vy1);
                add(ix + 1, iy, vx0 * vy1);
                add(ix, iy + 1, vx1 * vy0);
                add(ix + 1, iy + 1, vx0 * vy0);
            }
        }
        self.y = stop.max(self.y);
        Ok(self.is_done())
    }

    /// Whether every row has been read.
    pub fn is_done(&self) -> bool {
        self.y + 1 >= self.vis_y
    }

    /// The HOG map (of the rows read; call when [`Self::rows`] returned true), normalised within
    /// `mask` when given ([`hog_masked`]).
    pub fn finish(self, mask: Option<&HogCellMask>) -> HogMap {
        let mut f = self.finisher(mask);
        while !f.rows(usize::MAX) {}
        f.into_map()
    }

    /// [`Self::finish`] in steps ([`HogFinisher::rows`]): the block normalisation of a fine HOG
    /// (2-px cells) takes about 40 ms in wasm for a 640 × 480 photo in one go.
    pub fn finisher(self, mask: Option<&HogCellMask>) -> HogFinisher {
        let (bx, ox, oy, sbin) = (self.bx, self.ox, self.oy, self.sbin);
        let out = HogMap {
            cells_x: ox as u32,
            cells_y: oy as u32,
            sbin,
            data: vec![0.0; ox * oy * HOG_DIMS],
        };
        let mut hist = self.hist;
        let keep = mask.map(|m| m.keep.clone());
        if let Some(keep) = keep.as_ref().filter(|_| !hist.is_empty()) {
            for (c, &k) in keep.iter().enumerate() {
                if !k {
                    hist[c * 18..(c + 1) * 18].fill(0.0);
                }
            }
        }
        // Energy per cell: contrast-insensitive orientations squared.
        let norm: Vec<f32> = hist
            .chunks_exact(18)
            .map(|c| (0..9).map(|o| (c[o] + c[o + 9]) * (c[o] + c[o + 9])).sum())
            .collect();
        HogFinisher {
            bx,
            hist,
            norm,
            keep,
            out,
            cy: 0,
            skip_empty: self.skip_empty,
        }
    }
}

/// The block normalisation of a [`HogBuilder`]'s histograms, a few rows of cells per
/// [`Self::rows`] ([`HogBuilder::finisher`]); the same map as [`HogBuilder::finish`].
#[derive(Debug, Clone)]
pub struct HogFinisher {
    bx: usize,
    hist: Vec<f32>,
    norm: Vec<f32>,
    keep: Option<Vec<bool>>,
    out: HogMap,
    /// The next output row of cells.
    cy: usize,
    /// [`HogBuilder`]'s `skip_empty`.
    skip_empty: bool,
}

impl HogFinisher {
    /// Normalises the next `n` rows of cells; true when every row is done.
    pub fn rows(&mut self, n: usize) -> bool {
        let (bx, ox, oy) = (
            self.bx,
            self.out.cells_x as usize,
            self.out.cells_y as usize,
        );
        if self.hist.is_empty() {
            self.cy = oy;
            return true;
        }
        let (hist, norm, keep) = (&self.hist, &self.norm, self.keep.as_deref());
        let skip = self.skip_empty;
        let block = |cx: usize, cy: usize| -> f32 {
            let i = cy * bx + cx;
            1.0 / (norm[i] + norm[i + 1] + norm[i + bx] + norm[i + bx + 1] + EPS).sqrt()
        };
        let stop = self.cy.saturating_add(n).min(oy);
        for cy in self.cy..stop {
            for cx in 0..ox {
                let c = (cy + 1) * bx + cx + 1;
                let dst =
                    &mut self.out.data[(cy * ox + cx) * HOG_DIMS..(cy * ox + cx + 1) * HOG_DIMS];
                let src = &hist[c * 18..(c + 1) * 18];
                if keep.is_some_and(|k| !k[c]) || (skip && src.iter().all(|&v| v == 0.0)) {
                    // A cell without gradient is 0 in every feature, as the normalisation below
                    // would give (each block's factor is finite: the epsilon).
                    continue;
                }
                let n1 = block(cx + 1, cy + 1);
                let n2 = block(cx + 1, cy);
                let n3 = block(cx, cy + 1);
                let n4 = block(cx, cy);
                let (mut t1, mut t2, mut t3, mut t4) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
                for o in 0..18 {
                    let h1 = truncate_02(src[o] * n1);
                    let h2 = truncate_02(src[o] * n2);
                    let h3 = truncate_02(src[o] * n3);
                    let h4 = truncate_02(src[o] * n4);
                    dst[o] = 0.5 * (h1 + h2 + h3 + h4);
                    t1 += h1;
                    t2 += h2;
                    t3 += h3;
                    t4 += h4;
                }
                for o in 0..9 {
                    let sum = src[o] + src[o + 9];
                    let h1 = truncate_02(sum * n1);
                    let h2 = truncate_02(sum * n2);
                    let h3 = truncate_02(sum * n3);
                    let h4 = truncate_02(sum * n4);
                    dst[18 + o] = 0.5 * (h1 + h2 + h3 + h4);
                }
                dst[27] = 0.2357 * t1;
                dst[28] = 0.2357 * t2;
                dst[29] = 0.2357 * t3;
                dst[30] = 0.2357 * t4;
            }
        }
        self.cy = stop;
        self.cy >= oy
    }

    /// The HOG map (complete once [`Self::rows`] returned true).
    pub fn into_map(self) -> HogMap {
        self.out
    }
}

/// Cosine similarity `aᵀb / (‖a‖‖b‖)` of two feature vectors of the same length (Eq. 6, first
/// term); 0 when either is zero or the lengths differ.
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    if a.len() != b.len() {
        return 0.0;
    }
    let (mut ab, mut aa, mut bb) = (0.0f64, 0.0f64, 0.0f64);
    for (&x, &y) in a.iter().zip(b) {
        ab += (x * y) as f64;
        aa += (x * x) as f64;
        bb += (y * y) as f64;
    }
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        (ab / (aa.sqrt() * bb.sqrt())) as f32
    }
}

/// Parameters of a HOG pyramid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyramidParams {
    /// Cell side in pixels. Default: 8
    pub sbin: u32,
    /// Levels per octave (each level is 2^(−1/levels_per_octave) the size of the previous). Default: 5
    pub levels_per_octave: u32,
    /// Stop when a level would have fewer output cells than this in either direction. Default: 3
    pub min_cells: u32,
}

impl Default for PyramidParams {
    fn default() -> Self {
        Self {
            sbin: 8,
            levels_per_octave: 5,
            min_cells: 3,
        }
    }
}

/// One level of a [`HogPyramid`].
#[derive(Debug, Clone, PartialEq)]
pub struct HogLevel {
    /// Level pixels per input pixel (1 at level 0, then 2^(−i/levels_per_octave)).
    pub scale: f32,
    /// The level image's width and height in pixels.
    pub size: (u32, u32),
    /// The HOG of the resized image.
    pub map: HogMap,
}

/// HOG maps of an image at decreasing sizes. A cell `(cx, cy)` of level `l` covers input pixels
/// starting at `level.map.cell_origin_px(cx, cy) / level.scale`.
#[derive(Debug, Clone, PartialEq)]
pub struct HogPyramid {
    /// Level 0 is the input size; each next level is smaller.
    pub levels: Vec<HogLevel>,
}

/// The HOG pyramid of `img` (in the pipeline: the edge map as an image, [`super::canny::EdgeMap::to_gray`]).
/// Levels are area-resampled ([`GrayF32::resize_area`]); scales use `det::pow`, identical on every target.
pub fn hog_pyramid(img: &GrayF32, params: &PyramidParams) -> Result<HogPyramid, FeatureError> {
    let mut levels = Vec::new();
    while let Some(level) = hog_pyramid_level(img, params, levels.len())? {
        levels.push(level);
    }
    Ok(HogPyramid { levels })
}

/// Level `i` of [`hog_pyramid`], or `None` past the last level (so that a pyramid can be built a
/// level per slice of work).
pub fn hog_pyramid_level(
    img: &GrayF32,
    params: &PyramidParams,
    i: usize,
) -> Result<Option<HogLevel>, FeatureError> {
    check_sbin(params.sbin)?;
    if params.levels_per_octave == 0 {
        return Err(FeatureError::BadParameter {
            name: "levels_per_octave",
            value: "0".into(),
            rule: "at least 1",
        });
    }
    let min = (params.min_cells.max(1) + 2) as f64 * params.sbin as f64;
    let scale = det::pow(2.0, -(i as f64) / params.levels_per_octave as f64);
    let (lw, lh) = (
        (img.width as f64 * scale).round(),
        (img.height as f64 * scale).round(),
    );
    if lw < min || lh < min {
        return Ok(None);
    }
    let (lw, lh) = (lw as u32, lh as u32);
    let map = if i == 0 {
        hog(img, params.sbin)?
    } else {
        hog(&img.resize_area(lw, lh)?, params.sbin)?
    };
    Ok(Some(HogLevel {
        scale: scale as f32,
        size: (lw, lh),
        map,
    }))
}

/// `min(v, 0.2)`, Felzenszwalb's truncation, written as a branch: `f32::min` compiles to an out-of-line
/// `fminf` call on wasm32 (wasm's `f32.min` treats NaN differently), which made HOG 2× slower there.
/// Same result for every input, NaN included (both give 0.2).
#[inline(always)]
fn truncate_02(v: f32) -> f32 {
    if v < 0.2 { v } else { 0.2 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_cell_of_a_horizontal_ramp() {
        // 32×32, I = 3x: every gradient is dx = 6 (central difference), dy = 0 → bin 0, |g| = 6,
        // except that features.cc clamps x to w − 2, where dx is still 6. blocks = 4×4, output 2×2.
        let img = GrayF32::from_raw(
            32,
            32,
            (0..32 * 32).map(|i| 3.0 * (i % 32) as f32).collect(),
        )
        .unwrap();
        let m = hog(&img, 8).unwrap();
        assert_eq!((m.cells_x, m.cells_y), (2, 2));
        // Interior histogram cells (1..3) each receive exactly 64 · 6 = 384 in bin 0 (the bilinear
        // weights of the pixels voting into a cell sum to 64 away from the border).
        // Cell (1,1)'s four blocks all consist of interior-or-border cells; check the structure:
        let c = m.cell(0, 0).unwrap();
        for o in 1..18 {
            assert_eq!(c[o], 0.0, "bin {o}");
        }
        for o in 1..9 {
            assert_eq!(c[18 + o], 0.0);
        }
        // Block (1..3)×(1..3) is all interior: each cell energy 384², n = 1/sqrt(4·384² + eps) ≈ 1/768,
        // and 384/768 = 0.5 truncates to 0.2. n1 is that block for cell (0, 0).
        assert!((c[0] - 0.5 * 4.0 * 0.2).abs() < 1e-6, "{}", c[0]);
        assert!((c[18] - 0.4).abs() < 1e-6);
        assert!((c[27] - 0.2357 * 0.2).abs() < 1e-6);
    }

    #[test]
    fn hand_computed_weights_on_a_tiny_image() {
        // 8×8 with sbin 2: a single bright pixel at (3, 4) gives four gradients of magnitude v around it.
        let mut d = vec![0.0f32; 64];
        d[4 * 8 + 3] = 10.0;
        let img = GrayF32::from_raw(8, 8, d).unwrap();
        let m = hog(&img, 2).unwrap();
        assert_eq!((m.cells_x, m.cells_y), (2, 2));
        // The pixel left of the spot, (2, 4), has dx = +10, dy = 0: bin 0. The one right of it, (4, 4),
        // has dx = −10: bin 9. Above, (3, 3): dy = +10: bin 4 (80° and 100° tie, the lower wins).
        // Below, (3, 5): dy = −10: bin 13 (260° and 280° tie → 260°, bin 13).
        let sum: Vec<f32> = (0..18)
            .map(|o| (0..4).map(|c| m.data[c * 31 + o]).sum())
            .collect();
        for o in [0, 9, 4, 13] {
            assert!(sum[o] > 0.0, "bin {o} empty");
        }
        for o in (0..18).filter(|o| ![0, 9, 4, 13].contains(o)) {
            assert_eq!(sum[o], 0.0, "bin {o}");
        }
    }

    #[test]
    fn mirroring_the_image_mirrors_cells_and_orientation_bins() {
        let mut rng = crate::rng::Pcg32::new(3, 9);
        let (w, h) = (48u32, 40u32);
        let data: Vec<f32> = (0..w * h).map(|_| rng.uniform(0.0, 255.0) as f32).collect();
        let img = GrayF32::from_raw(w, h, data.clone()).unwrap();
        let flipped: Vec<f32> = (0..w * h)
            .map(|i| data[((i / w) * w + (w - 1 - i % w)) as usize])
            .collect();
        let flip = GrayF32::from_raw(w, h, flipped).unwrap();
        let (a, b) = (hog(&img, 8).unwrap(), hog(&flip, 8).unwrap());
        for cy in 0..a.cells_y {
            for cx in 0..a.cells_x {
                let ca = a.cell(cx, cy).unwrap();
                let cb = b.cell(a.cells_x - 1 - cx, cy).unwrap();
                for o in 0..18 {
                    assert!(
                        (ca[o] - cb[(27 - o) % 18]).abs() < 1e-5,
                        "cell ({cx},{cy}) bin {o}"
                    );
                }
                for o in 0..9 {
                    assert!((ca[18 + o] - cb[18 + (9 - o) % 9]).abs() < 1e-5);
                }
                // Texture: left/right blocks swap (n1 ↔ n3, n2 ↔ n4).
                assert!((ca[27] - cb[29]).abs() < 1e-5 && (ca[28] - cb[30]).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn mask_restricts_normalisation() {
        let mut rng = crate::rng::Pcg32::new(5, 1);
        let data: Vec<f32> = (0..32 * 32)
            .map(|_| rng.uniform(0.0, 255.0) as f32)
            .collect();
        let img = GrayF32::from_raw(32, 32, data).unwrap();
        let full = vec![1u8; 32 * 32];
        let mfull = HogCellMask::from_pixels(&full, 32, 32, 4, 0.5).unwrap();
        assert_eq!(hog_masked(&img, 4, &mfull).unwrap(), hog(&img, 4).unwrap());
        // Left half only: right-half output cells are zero, left-half cells far from the cut unchanged.
        let half: Vec<u8> = (0..32 * 32).map(|i| (i % 32 < 16) as u8).collect();
        let mh = HogCellMask::from_pixels(&half, 32, 32, 4, 0.5).unwrap();
        let (a, b) = (hog(&img, 4).unwrap(), hog_masked(&img, 4, &mh).unwrap());
        assert!(b.cell(5, 3).unwrap().iter().all(|&v| v == 0.0));
        assert_eq!(a.cell(0, 3), b.cell(0, 3));
        assert_ne!(a.cell(2, 3), b.cell(2, 3)); // its n1/n2 blocks touch the masked-out cells
        assert!(cosine(&a.data, &a.data) > 0.9999);
    }

    #[test]
    fn the_normalisation_in_steps_equals_it_in_one_go() {
        let mut rng = crate::rng::Pcg32::new(7, 2);
        let (w, h) = (50u32, 38u32);
        let img = GrayF32::from_raw(
            w,
            h,
            (0..w * h).map(|_| rng.uniform(0.0, 255.0) as f32).collect(),
        )
        .unwrap();
        let whole = hog(&img, 2).unwrap();
        let half: Vec<u8> = (0..w * h).map(|i| (i % w < w / 2) as u8).collect();
        let mask = HogCellMask::from_pixels(&half, w, h, 2, 0.5).unwrap();
        for (m, expected) in [
            (None, whole.clone()),
            (Some(&mask), hog_masked(&img, 2, &mask).unwrap()),
        ] {
            let mut b = HogBuilder::new(&img, 2).unwrap();
            while !b.is_done() {
                b.rows(&img, 5).unwrap();
            }
            let mut f = b.finisher(m);
            let mut calls = 1;
            while !f.rows(3) {
                calls += 1;
            }
            assert!(calls > 4, "{calls} calls");
            assert_eq!(f.into_map(), expected);
        }
        assert!(whole.data.iter().any(|&v| v > 0.0));
    }

    /// Skipping the rows, pixels and cells without gradient gives the full loops' map to the bit,
    /// on sparse edge-map-like images (a few lines of 255 on 0) and on a dense one, with and without
    /// a mask, in one go and in steps.
    #[test]
    fn skipping_what_has_no_gradient_changes_no_bit() {
        let mut rng = crate::rng::Pcg32::new(11, 5);
        for case in 0..12 {
            let (w, h) = (40 + 7 * case as u32, 30 + 5 * case as u32);
            let mut px = vec![0.0f32; (w * h) as usize];
            if case == 11 {
                px.iter_mut()
                    .for_each(|v| *v = rng.uniform(0.0, 255.0) as f32);
            }
            for _ in 0..case {
                let (x0, y0) = (rng.uniform(0.0, w as f64), rng.uniform(0.0, h as f64));
                let (dx, dy) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                for k in 0..60 {
                    let (x, y) = (x0 + dx * k as f64, y0 + dy * k as f64);
                    if x >= 0.0 && y >= 0.0 && x < w as f64 && y < h as f64 {
                        px[y as usize * w as usize + x as usize] = 255.0;
                    }
                }
            }
            let img = GrayF32::from_raw(w, h, px).unwrap();
            let inside: Vec<u8> = (0..w * h).map(|i| (i % w > w / 3) as u8).collect();
            let mask = HogCellMask::from_pixels(&inside, w, h, 2, 0.5).unwrap();
            for m in [None, Some(&mask)] {
                let run = |skip: bool, band: usize| {
                    let mut b = HogBuilder::new(&img, 2).unwrap();
                    b.skip_empty = skip;
                    while !b.rows(&img, band).unwrap() {}
                    let mut f = b.finisher(m);
                    while !f.rows(band) {}
                    f.into_map()
                };
                let full = run(false, usize::MAX);
                assert_eq!(run(true, usize::MAX).data, full.data, "case {case}");
                assert_eq!(run(true, 3).data, full.data, "case {case}, in steps");
                assert_eq!(case > 0, full.data.iter().any(|&v| v > 0.0), "case {case}");
            }
        }
    }

    #[test]
    fn pyramid_levels_shrink_by_the_octave_rule() {
        let img = GrayF32::new(160, 120).unwrap();
        let p = hog_pyramid(&img, &PyramidParams::default()).unwrap();
        assert!(p.levels.len() >= 6);
        assert_eq!(p.levels[0].size, (160, 120));
        assert_eq!(p.levels[5].size, (80, 60));
        assert!(
            p.levels
                .iter()
                .all(|l| l.map.cells_x >= 3 && l.map.cells_y >= 3)
        );
    }
}
