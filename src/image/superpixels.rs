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
        Self {
            scale: 100.0,
            sigma: 0.8,
            min_size: 50,
        }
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
pub fn felzenszwalb_rgb(
    img: &RgbImage,
    params: &SuperpixelParams,
) -> Result<Superpixels, FeatureError> {
    let mut s = Segmenter::rgb(img, params)?;
    loop {
        if let Some(out) = s.step()? {
            return Ok(out);
        }
    }
}

/// Superpixels of a grey image on the 0–255 scale (divided by 255 first, as for 8-bit input).
pub fn felzenszwalb_gray(
    img: &GrayF32,
    params: &SuperpixelParams,
) -> Result<Superpixels, FeatureError> {
    let g = GrayF32::from_raw(
        img.width,
        img.height,
        img.data.iter().map(|v| v / 255.0).collect(),
    )?;
    let mut s = Segmenter::new(vec![g], params)?;
    loop {
        if let Some(out) = s.step()? {
            return Ok(out);
        }
    }
}

/// Union–find by size with path halving. scikit-image's `join_trees` makes the smallest index the
/// root; nothing here reads which element is the root (the merges read a set's size and inner
/// weight, stored at whichever root it has, and the labels follow each set's first pixel), so the
/// sets, and the superpixels, are the same, and the trees stay shallow: the finds were two thirds
/// of the segmentation's time with the smallest-index roots.
#[derive(Debug, Clone)]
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
    /// Joins two roots, the smaller set under the larger (`size`, per root); returns the new root.
    #[inline]
    fn join(&mut self, a: u32, b: u32, size: &[u32]) -> u32 {
        let (r, o) = if size[a as usize] >= size[b as usize] {
            (a, b)
        } else {
            (b, a)
        };
        self.parent[o as usize] = r;
        r
    }
}

/// The segmentation in resumable steps ([`Segmenter::step`]), so that a browser spends one
/// bounded slice per frame: smoothing (one channel per step); the graph (one direction per step); four passes of a stable
/// radix sort of the edge weights (one byte each; written here, not a comparison sort, because each
/// pass is a short, splittable O(n) loop and stability gives the same order as sorting by (weight,
/// position)), each pass counted and scattered [`EDGE_CHUNK`] edges per step; the merges, then the
/// small-region merges, [`EDGE_CHUNK`] edges per step; the labels, [`EDGE_CHUNK`] pixels per step.
/// Every chunk continues exactly where the last stopped, so the result does not depend on the
/// chunking. For a 640 × 480 photo each step takes under about 15 ms in wasm on a loaded machine
/// (the longest 35 ms in `scripts/bench/units.mjs` on the bundled photo; 40 ms with twice this chunk).
#[derive(Debug, Clone)]
pub struct Segmenter {
    params: SuperpixelParams,
    chans: Vec<GrayF32>,
    phase: Phase,
    steps: u32,
    width: usize,
    height: usize,
    /// Edge weights (non-negative f32 bit patterns, which order like the values) and end points.
    weights: Vec<u32>,
    ends: Vec<(u32, u32)>,
    order: Vec<u32>,
    scratch: Vec<u32>,
    /// `weights[order[i]]`, permuted with `order` by each radix pass, so that the passes read their
    /// keys in sequence instead of gathering them (the same order results).
    keys: Vec<u32>,
    scratch_keys: Vec<u32>,
    /// The radix pass's bucket counts (prefix sums once counted).
    count: [usize; 257],
    forest: Forest,
    size: Vec<u32>,
    inner: Vec<f32>,
    label_of_root: Vec<u32>,
    labels: Vec<u32>,
    sizes: Vec<u32>,
}

/// Edges (or pixels) per [`Segmenter::step`] of the chunked phases.
pub const EDGE_CHUNK: usize = 1 << 16;

/// Where a [`Segmenter`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Blur(usize),
    /// Direction k of the graph.
    Graph(usize),
    /// Radix pass `pass` (byte `pass`, lowest first), counting from edge `at`.
    Count {
        pass: u32,
        at: usize,
    },
    /// Radix pass `pass`, scattering from edge `at`.
    Scatter {
        pass: u32,
        at: usize,
    },
    Merge(usize),
    MinSize(usize),
    Labels(usize),
    Done,
}

impl Segmenter {
    /// A segmentation of an RGB photo.
    pub fn rgb(img: &RgbImage, params: &SuperpixelParams) -> Result<Self, FeatureError> {
        let (w, h) = img.dimensions();
        let raw = img.as_raw();
        let chans = (0..3)
            .map(|c| {
                GrayF32::from_raw(
                    w,
                    h,
                    raw.iter()
                        .skip(c)
                        .step_by(3)
                        .map(|&v| v as f32 / 255.0)
                        .collect(),
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(chans, params)
    }

    /// A segmentation of channels on [0, 1].
    pub fn new(chans: Vec<GrayF32>, params: &SuperpixelParams) -> Result<Self, FeatureError> {
        if !(params.scale >= 0.0 && params.scale.is_finite()) {
            return Err(FeatureError::BadParameter {
                name: "scale",
                value: params.scale.to_string(),
                rule: "finite and ≥ 0",
            });
        }
        Ok(Self {
            params: *params,
            chans,
            phase: Phase::Blur(0),
            steps: 0,
            width: 0,
            height: 0,
            weights: Vec::new(),
            ends: Vec::new(),
            order: Vec::new(),
            scratch: Vec::new(),
            keys: Vec::new(),
            scratch_keys: Vec::new(),
            count: [0; 257],
            forest: Forest { parent: Vec::new() },
            size: Vec::new(),
            inner: Vec::new(),
            label_of_root: Vec::new(),
            labels: Vec::new(),
            sizes: Vec::new(),
        })
    }

    /// Steps done.
    pub fn done(&self) -> u32 {
        self.steps
    }

    /// One step; the superpixels after the last.
    pub fn step(&mut self) -> Result<Option<Superpixels>, FeatureError> {
        self.steps += 1;
        let edges = self.order.len();
        self.phase = match self.phase {
            Phase::Blur(c) => {
                if let Some(ch) = self.chans.get(c) {
                    let smooth = gaussian_blur(ch, self.params.sigma)?;
                    self.chans[c] = smooth;
                }
                if c + 1 < self.chans.len() {
                    Phase::Blur(c + 1)
                } else {
                    Phase::Graph(0)
                }
            }
            Phase::Graph(k) => {
                self.graph(k);
                if k < 3 {
                    Phase::Graph(k + 1)
                } else {
                    self.count = [0; 257];
                    Phase::Count { pass: 0, at: 0 }
                }
            }
            Phase::Count { pass, at } => {
                let shift = pass * 8;
                let stop = (at + EDGE_CHUNK).min(edges);
                for &key in &self.keys[at..stop] {
                    self.count[((key >> shift) & 0xff) as usize + 1] += 1;
                }
                if stop < edges {
                    Phase::Count { pass, at: stop }
                } else {
                    for k in 0..256 {
                        self.count[k + 1] += self.count[k];
                    }
                    Phase::Scatter { pass, at: 0 }
                }
            }
            Phase::Scatter { pass, at } => {
                let shift = pass * 8;
                let stop = (at + EDGE_CHUNK).min(edges);
                for (&i, &key) in self.order[at..stop].iter().zip(&self.keys[at..stop]) {
                    let byte = ((key >> shift) & 0xff) as usize;
                    let to = self.count[byte];
                    self.scratch[to] = i;
                    self.scratch_keys[to] = key;
                    self.count[byte] += 1;
                }
                if stop < edges {
                    Phase::Scatter { pass, at: stop }
                } else {
                    std::mem::swap(&mut self.order, &mut self.scratch);
                    std::mem::swap(&mut self.keys, &mut self.scratch_keys);
                    self.count = [0; 257];
                    if pass < 3 {
                        Phase::Count {
                            pass: pass + 1,
                            at: 0,
                        }
                    } else {
                        let n = self.width * self.height;
                        self.forest = Forest {
                            parent: (0..n as u32).collect(),
                        };
                        self.size = vec![1u32; n];
                        self.inner = vec![0.0f32; n];
                        self.scratch = Vec::new();
                        self.keys = Vec::new();
                        self.scratch_keys = Vec::new();
                        Phase::Merge(0)
                    }
                }
            }
            Phase::Merge(at) => {
                let stop = (at + EDGE_CHUNK).min(edges);
                self.merge(at, stop);
                if stop < edges {
                    Phase::Merge(stop)
                } else {
                    Phase::MinSize(0)
                }
            }
            Phase::MinSize(at) => {
                let stop = (at + EDGE_CHUNK).min(edges);
                self.merge_small(at, stop);
                if stop < edges {
                    Phase::MinSize(stop)
                } else {
                    let n = self.width * self.height;
                    self.label_of_root = vec![u32::MAX; n];
                    self.labels = vec![0u32; n];
                    Phase::Labels(0)
                }
            }
            Phase::Labels(at) => {
                let n = self.width * self.height;
                let stop = (at + EDGE_CHUNK).min(n);
                self.label(at, stop);
                if stop < n {
                    Phase::Labels(stop)
                } else {
                    Phase::Done
                }
            }
            Phase::Done => Phase::Done,
        };
        if self.phase != Phase::Done {
            return Ok(None);
        }
        let sizes = std::mem::take(&mut self.sizes);
        Ok(Some(Superpixels {
            width: self.width as u32,
            height: self.height as u32,
            labels: std::mem::take(&mut self.labels),
            count: sizes.len() as u32,
            sizes,
        }))
    }

    /// Direction `k` (0 right, 1 down, 2 up-left, 3 down-left; scikit-image's order) of the
    /// 8-connected grid graph of the smoothed channels.
    fn graph(&mut self, k: usize) {
        let Some(first) = self.chans.first() else {
            return;
        };
        let (w, h) = (first.w(), first.h());
        (self.width, self.height) = (w, h);
        let n = w * h;
        if k == 0 {
            self.weights = Vec::with_capacity(4 * n);
            self.ends = Vec::with_capacity(4 * n);
        }
        let smooth = &self.chans;
        let cost = |a: usize, b: usize| -> f32 {
            let mut s = 0.0f32;
            for c in smooth {
                let d = c.data[a] - c.data[b];
                s += d * d;
            }
            s.sqrt()
        };
        let (weights, ends) = (&mut self.weights, &mut self.ends);
        let mut push = |a: usize, b: usize| {
            weights.push(cost(a, b).to_bits());
            ends.push((a as u32, b as u32));
        };
        match k {
            0 => {
                for y in 0..h {
                    for x in 0..w.saturating_sub(1) {
                        push(y * w + x + 1, y * w + x);
                    }
                }
            }
            1 => {
                for y in 1..h {
                    for x in 0..w {
                        push(y * w + x, (y - 1) * w + x);
                    }
                }
            }
            2 => {
                for y in 1..h {
                    for x in 1..w {
                        push(y * w + x, (y - 1) * w + x - 1);
                    }
                }
            }
            _ => {
                for y in 0..h.saturating_sub(1) {
                    for x in 1..w {
                        push(y * w + x, (y + 1) * w + x - 1);
                    }
                }
                self.order = (0..self.weights.len() as u32).collect();
                self.scratch = vec![0; self.weights.len()];
                self.keys = self.weights.clone();
                self.scratch_keys = vec![0; self.weights.len()];
                // The smoothed channels are not needed any more.
                self.chans = Vec::new();
            }
        }
    }

    /// The merges of the sorted edges `order[at..stop]`: an edge joins two regions when its weight
    /// is below both regions' `Int(C) + k / |C|`.
    fn merge(&mut self, at: usize, stop: usize) {
        // scikit-image divides `scale` by 255 inside its Cython kernel (checked against it).
        let k = self.params.scale / 255.0;
        let (f, size, inner) = (&mut self.forest, &mut self.size, &mut self.inner);
        for &e in &self.order[at..stop] {
            let c = f32::from_bits(self.weights[e as usize]);
            let (a, b) = self.ends[e as usize];
            let (ra, rb) = (f.find(a), f.find(b));
            if ra == rb {
                continue;
            }
            let ta = inner[ra as usize] + k / size[ra as usize] as f32;
            let tb = inner[rb as usize] + k / size[rb as usize] as f32;
            if c < ta.min(tb) {
                let r = f.join(ra, rb, size);
                size[r as usize] = size[ra as usize] + size[rb as usize];
                inner[r as usize] = c;
            }
        }
    }

    /// Regions smaller than `min_size` merged along the sorted edges `order[at..stop]`.
    fn merge_small(&mut self, at: usize, stop: usize) {
        let (f, size) = (&mut self.forest, &mut self.size);
        for &e in &self.order[at..stop] {
            let (a, b) = self.ends[e as usize];
            let (ra, rb) = (f.find(a), f.find(b));
            if ra != rb
                && (size[ra as usize] < self.params.min_size
                    || size[rb as usize] < self.params.min_size)
            {
                let r = f.join(ra, rb, size);
                size[r as usize] = size[ra as usize] + size[rb as usize];
            }
        }
    }

    /// Labels of pixels `at..stop`, in raster order of each region's first pixel.
    fn label(&mut self, at: usize, stop: usize) {
        for i in at..stop {
            let r = self.forest.find(i as u32) as usize;
            if self.label_of_root[r] == u32::MAX {
                self.label_of_root[r] = self.sizes.len() as u32;
                self.sizes.push(0);
            }
            let l = self.label_of_root[r];
            self.labels[i] = l;
            self.sizes[l as usize] += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_flat_halves_give_two_regions() {
        let (w, h) = (20u32, 10u32);
        let img = GrayF32::from_raw(
            w,
            h,
            (0..w * h)
                .map(|i| if i % w < 8 { 20.0 } else { 220.0 })
                .collect(),
        )
        .unwrap();
        let s = felzenszwalb_gray(
            &img,
            &SuperpixelParams {
                scale: 255.0,
                sigma: 0.0,
                min_size: 5,
            },
        )
        .unwrap();
        assert_eq!(s.count, 2);
        assert_eq!(s.sizes, vec![80, 120]);
        assert_eq!(s.labels[7], 0);
        assert_eq!(s.labels[8], 1);
    }

    #[test]
    fn min_size_merges_small_regions() {
        // A 2×2 bright square in a flat field: its own region unless min_size > 4.
        let (w, h) = (12u32, 12u32);
        let img = GrayF32::from_raw(
            w,
            h,
            (0..w * h)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    if (5..7).contains(&x) && (5..7).contains(&y) {
                        250.0
                    } else {
                        0.0
                    }
                })
                .collect(),
        )
        .unwrap();
        let p = SuperpixelParams {
            scale: 127.5,
            sigma: 0.0,
            min_size: 1,
        };
        assert_eq!(felzenszwalb_gray(&img, &p).unwrap().count, 2);
        assert_eq!(
            felzenszwalb_gray(&img, &SuperpixelParams { min_size: 5, ..p })
                .unwrap()
                .count,
            1
        );
    }

    /// The segmentation as written the plain way: the edges sorted by (weight, position), a
    /// union–find whose root is its set's smallest index (scikit-image's), no chunks.
    fn reference(img: &GrayF32, scale: f32, min_size: u32) -> Vec<u32> {
        let (w, h) = (img.w(), img.h());
        let v = |i: usize| img.data[i] / 255.0;
        let mut edges: Vec<(f32, usize, usize)> = Vec::new();
        // Each direction's pixels (x, y) and its neighbour's offset: right, down, up-left, down-left
        // (the graph's order).
        let dirs: [(std::ops::Range<usize>, std::ops::Range<usize>, [isize; 2]); 4] = [
            (0..w - 1, 0..h, [1, 0]),
            (0..w, 1..h, [0, -1]),
            (1..w, 1..h, [-1, -1]),
            (1..w, 0..h - 1, [-1, 1]),
        ];
        for (k, (xs, ys, [dx, dy])) in dirs.into_iter().enumerate() {
            for y in ys {
                for x in xs.clone() {
                    let (p, q) = (
                        y * w + x,
                        (y as isize + dy) as usize * w + (x as isize + dx) as usize,
                    );
                    // The graph's first direction starts its edges at the right-hand pixel.
                    let (a, b) = if k == 0 { (q, p) } else { (p, q) };
                    edges.push(((v(a) - v(b)).abs(), a, b));
                }
            }
        }
        let mut order: Vec<usize> = (0..edges.len()).collect();
        order.sort_by(|&i, &j| edges[i].0.total_cmp(&edges[j].0).then(i.cmp(&j)));
        let mut parent: Vec<usize> = (0..w * h).collect();
        fn find(p: &mut [usize], mut n: usize) -> usize {
            while p[n] != n {
                n = p[n];
            }
            n
        }
        let (mut size, mut inner) = (vec![1u32; w * h], vec![0.0f32; w * h]);
        let k = scale / 255.0;
        for &e in &order {
            let (c, a, b) = edges[e];
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb
                && c < (inner[ra] + k / size[ra] as f32).min(inner[rb] + k / size[rb] as f32)
            {
                let (r, o) = (ra.min(rb), ra.max(rb));
                parent[o] = r;
                size[r] = size[ra] + size[rb];
                inner[r] = c;
            }
        }
        for &e in &order {
            let (_, a, b) = edges[e];
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb && (size[ra] < min_size || size[rb] < min_size) {
                let (r, o) = (ra.min(rb), ra.max(rb));
                parent[o] = r;
                size[r] = size[ra] + size[rb];
            }
        }
        let mut label_of = std::collections::HashMap::new();
        (0..w * h)
            .map(|i| {
                let r = find(&mut parent, i);
                let next = label_of.len() as u32;
                *label_of.entry(r).or_insert(next)
            })
            .collect()
    }

    #[test]
    fn union_by_size_gives_the_smallest_index_roots_sets() {
        // Blobs, a ramp and noise, so that regions of every size merge in every order.
        let (w, h) = (61u32, 47u32);
        let mut state = 12345u32;
        let img = GrayF32::from_raw(
            w,
            h,
            (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f32, (i / w) as f32);
                    state = state.wrapping_mul(1664525).wrapping_add(1013904223);
                    let noise = (state >> 24) as f32 / 8.0;
                    let blob = if (x - 20.0).hypot(y - 15.0) < 9.0 {
                        120.0
                    } else {
                        0.0
                    };
                    (blob + 1.5 * x + noise).min(255.0)
                })
                .collect(),
        )
        .unwrap();
        for (scale, min_size) in [(20.0, 1), (100.0, 20), (200.0, 30)] {
            let got = felzenszwalb_gray(
                &img,
                &SuperpixelParams {
                    scale,
                    sigma: 0.0,
                    min_size,
                },
            )
            .unwrap();
            let want = reference(&img, scale, min_size);
            assert!(got.count > 2, "scale {scale}: {} regions", got.count);
            assert_eq!(got.labels, want, "scale {scale}, min_size {min_size}");
        }
    }
}
