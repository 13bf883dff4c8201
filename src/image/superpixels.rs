//! Graph-based superpixels: P. Felzenszwalb and D. Huttenlocher, "Efficient Graph-Based Image
//! Segmentation", IJCV 59(2), 2004 — the regions R_j of Eq. 7.
//!
//! Follows scikit-image's `segmentation.felzenszwalb(image, scale, sigma, min_size)`: intensities
//! on [0, 1] (8-bit values / 255, as `img_as_float`), Gaussian smoothing per channel with SciPy's
//! conventions ([`super::gaussian`]), an 8-connected grid graph whose edge weight is the Euclidean
//! colour difference, edges merged in increasing weight while the weight is below both regions'
//! `Int(C) + (scale / 255) / |C|` (scikit-image divides `scale` by 255 internally), then regions smaller than `min_size` merged along the remaining edges in
//! the same order. Labels are numbered in raster order of each region's first pixel (the order
//! scikit-image's `np.unique` gives). Edges of equal weight are taken in a fixed order (by weight,
//! then position) where scikit-image's unstable sort may order them differently; on the four test
//! photographs the labels still agree pixel for pixel. Written here because `imageproc` has no superpixels.

use image::RgbImage;

use super::gaussian::gaussian_blur;
use super::gray::{FeatureError, GrayF32};

/// Parameters of the segmentation (scikit-image's names and meaning).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuperpixelParams {
    /// 255 × the paper's k on [0, 1] intensities: larger gives larger regions. Default: 100
    pub scale: f32,
    /// Gaussian σ in pixels before building the graph. Default: 0.8
    pub sigma: f32,
    /// Regions smaller than this many pixels are merged into a neighbour. Default: 50
    pub min_size: u32,
}

impl Default for SuperpixelParams {
    fn default() -> Self {
        Self { scale: 100.0, sigma: 0.8, min_size: 50 }
    }
}

/// A segmentation: one label per pixel, row-major, labels `0..count`.
#[derive(Debug, Clone, PartialEq)]
pub struct Superpixels {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Label per pixel, `0..count`, numbered in raster order of first appearance.
    pub labels: Vec<u32>,
    /// Number of regions.
    pub count: u32,
    /// Pixels per region (`sizes[label]`).
    pub sizes: Vec<u32>,
}

/// Superpixels of an RGB photo (channels as 8-bit / 255).
pub fn felzenszwalb_rgb(img: &RgbImage, params: &SuperpixelParams) -> Result<Superpixels, FeatureError> {
    let mut s = Segmenter::rgb(img, params)?;
    loop {
        if let Some(out) = s.step()? {
            return Ok(out);
        }
    }
}

/// Superpixels of a grey image on the 0–255 scale (divided by 255 first, as for 8-bit input).
pub fn felzenszwalb_gray(img: &GrayF32, params: &SuperpixelParams) -> Result<Superpixels, FeatureError> {
    let g = GrayF32::from_raw(img.width, img.height, img.data.iter().map(|v| v / 255.0).collect())?;
    let mut s = Segmenter::new(vec![g], params)?;
    loop {
        if let Some(out) = s.step()? {
            return Ok(out);
        }
    }
}

/// Union–find whose root is the smallest index of its set (as scikit-image's `join_trees`).
struct Forest {
    parent: Vec<u32>,
}

impl Forest {
    #[inline]
    fn find(&mut self, mut n: u32) -> u32 {
        while self.parent[n as usize] != n {
            let p = self.parent[n as usize];
            self.parent[n as usize] = self.parent[p as usize]; // path halving
            n = p;
        }
        n
    }
    /// Joins two roots; returns the new root (the smaller).
    #[inline]
    fn join(&mut self, a: u32, b: u32) -> u32 {
        let (r, o) = if a < b { (a, b) } else { (b, a) };
        self.parent[o as usize] = r;
        r
    }
}

/// The segmentation in resumable steps ([`Segmenter::step`]), so that a browser spends one
/// bounded slice per frame: smoothing; the graph; four passes of a stable radix sort of the edge
/// weights (one byte each; written here, not a comparison sort, because each pass is a short,
/// splittable O(n) loop and stability gives the same order as sorting by (weight, position));
/// the merges and labels.
#[derive(Debug, Clone)]
pub struct Segmenter {
    params: SuperpixelParams,
    chans: Vec<GrayF32>,
    stage: u8,
    width: usize,
    height: usize,
    /// Edge weights (non-negative f32 bit patterns, which order like the values) and end points.
    weights: Vec<u32>,
    ends: Vec<(u32, u32)>,
    order: Vec<u32>,
    scratch: Vec<u32>,
}

impl Segmenter {
    /// A segmentation of an RGB photo.
    pub fn rgb(img: &RgbImage, params: &SuperpixelParams) -> Result<Self, FeatureError> {
        let (w, h) = img.dimensions();
        let raw = img.as_raw();
        let chans = (0..3)
            .map(|c| GrayF32::from_raw(w, h, raw.iter().skip(c).step_by(3).map(|&v| v as f32 / 255.0).collect()))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(chans, params)
    }

    /// A segmentation of channels on [0, 1].
    pub fn new(chans: Vec<GrayF32>, params: &SuperpixelParams) -> Result<Self, FeatureError> {
        if !(params.scale >= 0.0 && params.scale.is_finite()) {
            return Err(FeatureError::BadParameter { name: "scale", value: params.scale.to_string(), rule: "finite and ≥ 0" });
        }
        Ok(Self { params: *params, chans, stage: 0, width: 0, height: 0, weights: Vec::new(), ends: Vec::new(), order: Vec::new(), scratch: Vec::new() })
    }

    /// Steps in all (for progress).
    pub const STEPS: u8 = 7;

    /// Steps done.
    pub fn done(&self) -> u8 {
        self.stage
    }

    /// One step; the superpixels after the last.
    pub fn step(&mut self) -> Result<Option<Superpixels>, FeatureError> {
        let stage = self.stage;
        self.stage = self.stage.saturating_add(1);
        match stage {
            0 => {
                let sigma = self.params.sigma;
                self.chans = self.chans.iter().map(|c| gaussian_blur(c, sigma)).collect::<Result<Vec<_>, _>>()?;
                Ok(None)
            }
            1 => {
                self.graph();
                Ok(None)
            }
            2..=5 => {
                self.radix_pass(u32::from(stage - 2) * 8);
                Ok(None)
            }
            _ => Ok(Some(self.merge())),
        }
    }

    /// The 8-connected graph: right, down, down-right, up-right edges (scikit-image's order).
    fn graph(&mut self) {
        let Some(first) = self.chans.first() else { return };
        let (w, h) = (first.w(), first.h());
        (self.width, self.height) = (w, h);
        let n = w * h;
        let smooth = &self.chans;
        let cost = |a: usize, b: usize| -> f32 {
            let mut s = 0.0f32;
            for c in smooth {
                let d = c.data[a] - c.data[b];
                s += d * d;
            }
            s.sqrt()
        };
        let mut weights = Vec::with_capacity(4 * n);
        let mut ends = Vec::with_capacity(4 * n);
        let mut push = |a: usize, b: usize| {
            weights.push(cost(a, b).to_bits());
            ends.push((a as u32, b as u32));
        };
        for y in 0..h {
            for x in 0..w.saturating_sub(1) {
                push(y * w + x + 1, y * w + x);
            }
        }
        for y in 1..h {
            for x in 0..w {
                push(y * w + x, (y - 1) * w + x);
            }
        }
        for y in 1..h {
            for x in 1..w {
                push(y * w + x, (y - 1) * w + x - 1);
            }
        }
        for y in 0..h.saturating_sub(1) {
            for x in 1..w {
                push(y * w + x, (y + 1) * w + x - 1);
            }
        }
        self.order = (0..weights.len() as u32).collect();
        self.scratch = vec![0; weights.len()];
        self.weights = weights;
        self.ends = ends;
    }

    /// One stable counting-sort pass of `order` by the weight byte at `shift`.
    fn radix_pass(&mut self, shift: u32) {
        let mut count = [0usize; 257];
        for &i in &self.order {
            count[((self.weights[i as usize] >> shift) & 0xff) as usize + 1] += 1;
        }
        for k in 0..256 {
            count[k + 1] += count[k];
        }
        for &i in &self.order {
            let byte = ((self.weights[i as usize] >> shift) & 0xff) as usize;
            self.scratch[count[byte]] = i;
            count[byte] += 1;
        }
        std::mem::swap(&mut self.order, &mut self.scratch);
    }

    /// The merges in increasing weight, the small-region merges, the labels.
    fn merge(&mut self) -> Superpixels {
        let (w, h) = (self.width, self.height);
        let n = w * h;
        // scikit-image divides `scale` by 255 inside its Cython kernel (checked against it).
        let k = self.params.scale / 255.0;
        let mut f = Forest { parent: (0..n as u32).collect() };
        let mut size = vec![1u32; n];
        let mut inner = vec![0.0f32; n];
        for &e in &self.order {
            let c = f32::from_bits(self.weights[e as usize]);
            let (a, b) = self.ends[e as usize];
            let (ra, rb) = (f.find(a), f.find(b));
            if ra == rb {
                continue;
            }
            let ta = inner[ra as usize] + k / size[ra as usize] as f32;
            let tb = inner[rb as usize] + k / size[rb as usize] as f32;
            if c < ta.min(tb) {
                let r = f.join(ra, rb);
                size[r as usize] = size[ra as usize] + size[rb as usize];
                inner[r as usize] = c;
            }
        }
        for &e in &self.order {
            let (a, b) = self.ends[e as usize];
            let (ra, rb) = (f.find(a), f.find(b));
            if ra != rb && (size[ra as usize] < self.params.min_size || size[rb as usize] < self.params.min_size) {
                let r = f.join(ra, rb);
                size[r as usize] = size[ra as usize] + size[rb as usize];
            }
        }
        let mut label_of_root = vec![u32::MAX; n];
        let mut labels = vec![0u32; n];
        let mut sizes = Vec::new();
        for i in 0..n {
            let r = f.find(i as u32) as usize;
            if label_of_root[r] == u32::MAX {
                label_of_root[r] = sizes.len() as u32;
                sizes.push(0);
            }
            let l = label_of_root[r];
            labels[i] = l;
            sizes[l as usize] += 1;
        }
        Superpixels { width: w as u32, height: h as u32, labels, count: sizes.len() as u32, sizes }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_flat_halves_give_two_regions() {
        let (w, h) = (20u32, 10u32);
        let img = GrayF32::from_raw(w, h, (0..w * h).map(|i| if i % w < 8 { 20.0 } else { 220.0 }).collect()).unwrap();
        let s = felzenszwalb_gray(&img, &SuperpixelParams { scale: 255.0, sigma: 0.0, min_size: 5 }).unwrap();
        assert_eq!(s.count, 2);
        assert_eq!(s.sizes, vec![80, 120]);
        assert_eq!(s.labels[7], 0);
        assert_eq!(s.labels[8], 1);
    }

    #[test]
    fn min_size_merges_small_regions() {
        // A 2×2 bright square in a flat field: its own region unless min_size > 4.
        let (w, h) = (12u32, 12u32);
        let img = GrayF32::from_raw(w, h, (0..w * h).map(|i| {
            let (x, y) = (i % w, i / w);
            if (5..7).contains(&x) && (5..7).contains(&y) { 250.0 } else { 0.0 }
        }).collect()).unwrap();
        let p = SuperpixelParams { scale: 127.5, sigma: 0.0, min_size: 1 };
        assert_eq!(felzenszwalb_gray(&img, &p).unwrap().count, 2);
        assert_eq!(felzenszwalb_gray(&img, &SuperpixelParams { min_size: 5, ..p }).unwrap().count, 1);
    }
}
