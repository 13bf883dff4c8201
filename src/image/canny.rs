//! Canny edge maps (J. Canny, "A Computational Approach to Edge Detection", PAMI 1986): Sobel
//! gradients, non-maximum suppression along the gradient direction, hysteresis between two
//! thresholds.
//!
//! Two entry points:
//! - [`canny`] with explicit thresholds reproduces OpenCV's `cv2.Canny(img, low, high,
//!   L2gradient=True)` step for step: no smoothing, Sobel 3×3 with the border replicated, the same
//!   fixed-point tan 22.5° sector test and the same strict/non-strict comparisons in NMS, 8-connected
//!   hysteresis. It is the reference-test target.
//! - [`canny_auto`] smooths with a Gaussian and sets the thresholds from the image's own gradient
//!   statistics (a percentile of the magnitude), so that dim, bright, noisy or JPEG-compressed photos
//!   and renders in any unit (binary edge maps, depth in metres, normals) all give usable edges: a
//!   percentile is invariant to scaling the intensities. This is the one the pipeline uses on photos
//!   and on renders alike (the paper's answer to the modality gap).
//!
//! Hand-written rather than `imageproc::edges::canny`: that one takes only `u8` images, always
//! blurs with σ = 1.4, and uses an `atan2`-based direction quantisation, so it neither accepts `f32`
//! renders nor matches OpenCV pixel for pixel.

use super::gaussian::gaussian_blur;
use super::gradient::{Gradients, sobel};
use super::gray::{FeatureError, GrayF32};

/// A binary edge map, row-major, `data[y * width + x]` is 1 on an edge pixel and 0 elsewhere.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` values, 0 or 1.
    pub data: Vec<u8>,
}

impl EdgeMap {
    /// Wraps a buffer of 0/1 (any non-zero value counts as an edge and is stored as 1).
    pub fn from_raw(width: u32, height: u32, data: Vec<u8>) -> Result<Self, FeatureError> {
        super::gray::check_size(width, height)?;
        if data.len() != width as usize * height as usize {
            return Err(FeatureError::BadLength {
                width,
                height,
                len: data.len(),
            });
        }
        Ok(Self {
            width,
            height,
            data: data.into_iter().map(|v| (v != 0) as u8).collect(),
        })
    }

    /// Whether `(x, y)` is an edge (false outside the image).
    #[inline]
    pub fn is_edge(&self, x: u32, y: u32) -> bool {
        x < self.width
            && y < self.height
            && self.data.get(y as usize * self.width as usize + x as usize) == Some(&1)
    }

    /// Number of edge pixels.
    pub fn count(&self) -> usize {
        self.data.iter().map(|&v| v as usize).sum()
    }

    /// Calls `visit(x, y)` for every edge pixel of the window `[x0, y0, x1, y1)` (clipped to the
    /// map), row by row: the order of a scan with [`Self::is_edge`] over the window, for the cost of
    /// reading eight empty pixels at a time (the per-candidate terms scan the photo's edges over
    /// each candidate's window).
    pub fn edges_in(&self, [x0, y0, x1, y1]: [u32; 4], mut visit: impl FnMut(u32, u32)) {
        let (x1, y1) = (x1.min(self.width), y1.min(self.height));
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let w = self.width as usize;
        for y in y0..y1 {
            let start = y as usize * w + x0 as usize;
            let Some(row) = self.data.get(start..start + (x1 - x0) as usize) else {
                return;
            };
            let words = row.chunks_exact(8);
            let rest = words.remainder();
            for (k, word) in words.enumerate() {
                let bytes: [u8; 8] = word.try_into().unwrap_or_default();
                if u64::from_ne_bytes(bytes) == 0 {
                    continue;
                }
                for (i, &v) in word.iter().enumerate() {
                    if v == 1 {
                        visit(x0 + (8 * k + i) as u32, y);
                    }
                }
            }
            let x_rest = x0 + (row.len() - rest.len()) as u32;
            for (i, &v) in rest.iter().enumerate() {
                if v == 1 {
                    visit(x_rest + i as u32, y);
                }
            }
        }
    }

    /// The edge pixels as `(x, y)`, row by row.
    pub fn points(&self) -> Vec<(u32, u32)> {
        let w = self.width as usize;
        self.data
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0)
            .map(|(i, _)| ((i % w) as u32, (i / w) as u32))
            .collect()
    }

    /// The map as an image: 255 on edges, 0 elsewhere (the input HOG of edge maps reads).
    pub fn to_gray(&self) -> GrayF32 {
        GrayF32 {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(|&v| v as f32 * 255.0).collect(),
        }
    }
}

/// Parameters of [`canny_auto`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CannyParams {
    /// Gaussian σ in pixels applied before the gradients (0 = none). Default: 1.4
    pub sigma: f32,
    /// The high threshold is this quantile (0–1) of the gradient magnitude over all pixels. Default: 0.9
    pub high_quantile: f32,
    /// The low threshold as a fraction of the high one. Default: 0.4
    pub low_ratio: f32,
    /// A floor on the high threshold as a fraction of the largest magnitude, so that a nearly flat
    /// image (a render with few edges, float noise) does not turn its noise into edges. Default: 0.05
    pub min_high_fraction: f32,
    /// A floor on the low threshold as a multiple of the median magnitude (a robust noise level:
    /// for pure Gaussian noise the median gradient magnitude is about 1.18 σ of the gradient), so
    /// that hysteresis does not run through the noise of flat, noisy photos. Default: 2.5
    pub noise_factor: f32,
    /// Surround inhibition ([`surround_inhibited`]): the weight α of the surround's mean gradient
    /// magnitude subtracted from each pixel's (0 = none, plain Canny as OpenCV's). Default: 0
    pub surround: f32,
    /// The surround's Gaussian σ in pixels. Default: 6
    pub surround_sigma: f32,
}

impl Default for CannyParams {
    fn default() -> Self {
        Self {
            sigma: 1.4,
            high_quantile: 0.9,
            low_ratio: 0.4,
            min_high_fraction: 0.05,
            noise_factor: 2.5,
            surround: 0.0,
            surround_sigma: 6.0,
        }
    }
}

/// The weight α of [`surround_inhibited`] in [`CannyParams::inhibited`], the pipeline's edge map:
/// wood grain and patterned surfaces fade, outlines stay. With it for the detectors alone, the 216
/// validation scenes (f known) gave 139 / 138 → 159 / 138 correct tops (RANSAC seeds 1 / 2); for the
/// refinement, coverage and G(P) too 156 / 148, and 5 → 8 of the 9 catalog scenes of the page's test
/// (docs/history/RESULTS-log.md, sessions 11 and 12). α 1 there: 6 of 9.
pub const SURROUND_ALPHA: f32 = 2.0;

/// The Gaussian σ in pixels of the surround of [`SURROUND_ALPHA`] (grain lines lie 3–6 px apart at
/// the working size; the surround must hold several of them).
pub const SURROUND_SIGMA_PX: f32 = 6.0;

impl CannyParams {
    /// [`CannyParams::default`] (OpenCV's Canny with automatic thresholds) after surround inhibition
    /// with [`SURROUND_ALPHA`] and [`SURROUND_SIGMA_PX`]: the edge map the detectors, the background
    /// statistics, the refinement, the coverages and G(P) read. Its cost: an edge next to a dense
    /// pattern (a thin leg before a checked floor) fades with the pattern, so a start already close
    /// to the truth is refined on the plain map instead ([`crate::session::SessionOptions::initial`]).
    pub fn inhibited() -> Self {
        Self {
            surround: SURROUND_ALPHA,
            surround_sigma: SURROUND_SIGMA_PX,
            ..Self::default()
        }
    }
}

/// The thresholds [`canny_auto`] chose, in magnitude units of the smoothed image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CannyThresholds {
    /// Hysteresis low threshold.
    pub low: f32,
    /// Hysteresis high threshold.
    pub high: f32,
}

/// Canny with explicit thresholds on the L2 gradient magnitude, as `cv2.Canny(img, low, high,
/// apertureSize=3, L2gradient=True)`. No smoothing. A pixel is an edge when it survives NMS with
/// magnitude `> low` and is 8-connected through such pixels to one with magnitude `> high`.
pub fn canny(img: &GrayF32, low: f32, high: f32) -> Result<EdgeMap, FeatureError> {
    if !(low >= 0.0 && high >= low && high.is_finite()) {
        return Err(FeatureError::BadParameter {
            name: "canny thresholds",
            value: format!("low {low}, high {high}"),
            rule: "finite with 0 ≤ low ≤ high",
        });
    }
    let g = sobel(img);
    Ok(nms_hysteresis(&g, low, high))
}

/// Canny with smoothing and thresholds from the image's gradient statistics ([`CannyParams`]):
/// `high = max(quantile_q(|∇I|), min_high_fraction · max |∇I|)`,
/// `low = max(low_ratio · high, noise_factor · median |∇I|)`, `high ≥ low`.
/// Returns the edge map and the thresholds it chose.
pub fn canny_auto(
    img: &GrayF32,
    params: &CannyParams,
) -> Result<(EdgeMap, CannyThresholds), FeatureError> {
    check_auto(params)?;
    let smooth = gaussian_blur(img, params.sigma)?;
    canny_auto_from_gradients(&sobel(&smooth), params)
}

/// The second half of [`canny_auto`]: thresholds, NMS and hysteresis on `g`, the Sobel gradients
/// of the image smoothed with `params.sigma` (so that a caller who needs those gradients anyway, or
/// who runs the two halves in separate slices of work, computes them once).
pub fn canny_auto_from_gradients(
    g: &Gradients,
    params: &CannyParams,
) -> Result<(EdgeMap, CannyThresholds), FeatureError> {
    check_auto(params)?;
    let inhibited;
    let g = if params.surround > 0.0 {
        inhibited = surround_inhibited(g, params.surround, params.surround_sigma)?;
        &inhibited
    } else {
        g
    };
    let q = params.high_quantile;
    let mag = g.magnitude();
    let max = mag.iter().fold(0.0f32, |a, &b| a.max(b));
    let high = quantile(&mag, max, q).max(params.min_high_fraction * max);
    let low = (params.low_ratio * high).max(params.noise_factor * quantile(&mag, max, 0.5));
    let t = CannyThresholds {
        low,
        high: high.max(low),
    };
    Ok((nms_hysteresis(g, t.low, t.high), t))
}

/// Texture suppression by surround inhibition (Grigorescu, Petkov, Westenberg, "Contour detection
/// based on nonclassical receptive field inhibition", IEEE TIP 2003, isotropic form): each pixel's
/// gradient magnitude m loses `alpha` times the Gaussian-weighted (σ = `sigma` px) mean magnitude
/// S around it, t = max(0, m − α S), and the gradient is scaled to t (its direction kept). In wood
/// grain or a patterned fabric every pixel is surrounded by gradients and fades; an object's outline
/// against a plainer background keeps most of its strength. Written here: no wasm crate has it.
pub fn surround_inhibited(
    g: &Gradients,
    alpha: f32,
    sigma: f32,
) -> Result<Gradients, FeatureError> {
    let mag = g.magnitude();
    let surround = gaussian_blur(&GrayF32::from_raw(g.width, g.height, mag.clone())?, sigma)?;
    let (mut gx, mut gy) = (g.gx.clone(), g.gy.clone());
    for (i, (x, y)) in gx.iter_mut().zip(gy.iter_mut()).enumerate() {
        let m = mag[i];
        let scale = if m > 0.0 {
            (m - alpha * surround.data[i]).max(0.0) / m
        } else {
            0.0
        };
        *x *= scale;
        *y *= scale;
    }
    Ok(Gradients {
        width: g.width,
        height: g.height,
        gx,
        gy,
    })
}

#[allow(
    clippy::nonminimal_bool,
    reason = "one `!(valid)` per parameter reads as the list of rules; NaN fails each of them"
)]
fn check_auto(params: &CannyParams) -> Result<(), FeatureError> {
    let q = params.high_quantile;
    if !(0.0..=1.0).contains(&q)
        || !(0.0..=1.0).contains(&params.low_ratio)
        || !(0.0..=1.0).contains(&params.min_high_fraction)
        || !(params.noise_factor >= 0.0 && params.noise_factor.is_finite())
        || !(params.surround >= 0.0 && params.surround.is_finite())
        || !(params.surround_sigma >= 0.0 && params.surround_sigma.is_finite())
    {
        return Err(FeatureError::BadParameter {
            name: "CannyParams",
            value: format!("{params:?}"),
            rule: "high_quantile, low_ratio and min_high_fraction within [0, 1]",
        });
    }
    Ok(())
}

/// The `q` quantile of non-negative values whose maximum is `max`, from a 4096-bin histogram
/// (deterministic, O(n); resolution max/4096).
fn quantile(values: &[f32], max: f32, q: f32) -> f32 {
    const BINS: usize = 4096;
    if !(max > 0.0) {
        return 0.0;
    }
    let mut hist = vec![0u32; BINS];
    let s = (BINS - 1) as f32 / max;
    for &v in values {
        let b = ((v * s) as usize).min(BINS - 1);
        hist[b] += 1;
    }
    let target = (q as f64 * values.len() as f64).ceil() as u64;
    let mut acc = 0u64;
    for (b, &c) in hist.iter().enumerate() {
        acc += c as u64;
        if acc >= target {
            return (b as f32 + 1.0) / s;
        }
    }
    max
}

/// OpenCV's NMS and hysteresis on squared L2 magnitudes.
fn nms_hysteresis(g: &Gradients, low: f32, high: f32) -> EdgeMap {
    let (w, h) = (g.width as usize, g.height as usize);
    // Squared magnitudes in a buffer padded by one zero pixel on every side, as OpenCV pads.
    let pw = w + 2;
    let mut mag = vec![0.0f32; pw * (h + 2)];
    for y in 0..h {
        let (rx, ry) = (&g.gx[y * w..(y + 1) * w], &g.gy[y * w..(y + 1) * w]);
        let dst = &mut mag[(y + 1) * pw + 1..(y + 1) * pw + 1 + w];
        for ((d, a), b) in dst.iter_mut().zip(rx).zip(ry) {
            *d = a * a + b * b;
        }
    }
    let (low2, high2) = (low * low, high * high);
    // OpenCV's fixed-point tan(22.5°) with a 15-bit shift.
    const SHIFT: f64 = 32768.0;
    const TG22: f64 = 13573.0;
    // 0: candidate (passed NMS, > low), 1: not an edge, 2: edge.
    let mut map = vec![1u8; pw * (h + 2)];
    let mut stack: Vec<usize> = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = (y + 1) * pw + x + 1;
            let m = mag[i];
            if m <= low2 {
                continue;
            }
            let (dx, dy) = (g.gx[y * w + x] as f64, g.gy[y * w + x] as f64);
            let (ax, ay) = (dx.abs(), dy.abs() * SHIFT);
            let tg22x = ax * TG22;
            let keep = if ay < tg22x {
                m > mag[i - 1] && m >= mag[i + 1]
            } else {
                let tg67x = tg22x + ax * 2.0 * SHIFT;
                if ay > tg67x {
                    m > mag[i - pw] && m >= mag[i + pw]
                } else {
                    // Diagonal: the neighbours along the gradient, as OpenCV's s = sign(dx·dy).
                    if (dx < 0.0) != (dy < 0.0) {
                        m > mag[i - pw + 1] && m > mag[i + pw - 1]
                    } else {
                        m > mag[i - pw - 1] && m > mag[i + pw + 1]
                    }
                }
            };
            if keep {
                if m > high2 {
                    map[i] = 2;
                    stack.push(i);
                } else {
                    map[i] = 0;
                }
            }
        }
    }
    // 8-connected growth from the strong pixels; the padding ring is 1, so no bounds checks needed.
    while let Some(i) = stack.pop() {
        for n in [
            i - pw - 1,
            i - pw,
            i - pw + 1,
            i - 1,
            i + 1,
            i + pw - 1,
            i + pw,
            i + pw + 1,
        ] {
            if map[n] == 0 {
                map[n] = 2;
                stack.push(n);
            }
        }
    }
    let mut data = vec![0u8; w * h];
    for y in 0..h {
        let src = &map[(y + 1) * pw + 1..(y + 1) * pw + 1 + w];
        for (d, &s) in data[y * w..(y + 1) * w].iter_mut().zip(src) {
            *d = (s == 2) as u8;
        }
    }
    EdgeMap {
        width: g.width,
        height: g.height,
        data,
    }
}

#[cfg(test)]
mod tests {

    /// The window scan visits what a pixel-by-pixel scan with `is_edge` finds, in the same order,
    /// on windows inside, across and outside the map.
    #[test]
    fn edges_in_a_window_are_those_a_pixel_scan_finds() {
        let mut rng = crate::rng::Pcg32::new(17, 3);
        let (w, h) = (53u32, 29u32);
        let data: Vec<u8> = (0..w * h)
            .map(|_| u8::from(rng.next_u32() % 9 == 0))
            .collect();
        let e = EdgeMap::from_raw(w, h, data).expect("edge map");
        for win in [
            [0, 0, w, h],
            [3, 2, 50, 27],
            [7, 5, 16, 6],
            [40, 20, 90, 70],
            [60, 0, 70, 10],
            [5, 5, 5, 9],
        ] {
            let mut got = Vec::new();
            e.edges_in(win, |x, y| got.push((x, y)));
            let want: Vec<(u32, u32)> = (win[1]..win[3])
                .flat_map(|y| (win[0]..win[2]).map(move |x| (x, y)))
                .filter(|&(x, y)| e.is_edge(x, y))
                .collect();
            assert_eq!(got, want, "window {win:?}");
        }
    }
    use super::*;

    fn step_image(w: u32, h: u32, x0: u32) -> GrayF32 {
        let data = (0..w * h)
            .map(|i| if i % w >= x0 { 200.0 } else { 10.0 })
            .collect();
        GrayF32::from_raw(w, h, data).unwrap()
    }

    /// A bright square on a flat background beside a patch of dense stripes (grain, 3 px wide).
    fn square_and_stripes() -> GrayF32 {
        let (w, h) = (160u32, 80u32);
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (20..60).contains(&x) && (20..60).contains(&y) {
                    200.0
                } else if (90..150).contains(&x) && (10..70).contains(&y) {
                    if (x / 3) % 2 == 0 { 150.0 } else { 60.0 }
                } else {
                    60.0
                }
            })
            .collect();
        GrayF32::from_raw(w, h, data).unwrap()
    }

    #[test]
    fn surround_inhibition_removes_the_stripes_and_keeps_the_square() {
        let img = square_and_stripes();
        let count = |e: &EdgeMap, x: std::ops::Range<u32>, y: std::ops::Range<u32>| {
            y.clone()
                .flat_map(|y| x.clone().map(move |x| (x, y)))
                .filter(|&(x, y)| e.is_edge(x, y))
                .count()
        };
        let plain = canny_auto(&img, &CannyParams::default()).unwrap().0;
        let params = CannyParams {
            surround: 2.0,
            surround_sigma: 6.0,
            ..CannyParams::default()
        };
        let inhibited = canny_auto(&img, &params).unwrap().0;
        // Inside the striped patch (away from its border): plain Canny marks the stripes, the
        // inhibited map almost none of them.
        let (stripes_plain, stripes_inhibited) = (
            count(&plain, 96..144, 16..64),
            count(&inhibited, 96..144, 16..64),
        );
        assert!(
            stripes_plain > 500,
            "plain Canny finds the stripes: {stripes_plain}"
        );
        assert!(
            stripes_inhibited * 20 < stripes_plain,
            "inhibited: {stripes_inhibited} of {stripes_plain}"
        );
        // The square's outline (its 160-pixel perimeter, within a pixel) survives.
        let outline = |e: &EdgeMap| count(e, 17..63, 17..63) - count(e, 22..58, 22..58);
        assert!(
            outline(&plain) >= 150 && outline(&inhibited) * 10 >= outline(&plain) * 9,
            "outline {} → {}",
            outline(&plain),
            outline(&inhibited)
        );
        // α = 0 is plain Canny.
        assert_eq!(
            canny_auto(
                &img,
                &CannyParams {
                    surround: 0.0,
                    ..params
                }
            )
            .unwrap()
            .0,
            plain
        );
        assert!(
            canny_auto(
                &img,
                &CannyParams {
                    surround: f32::NAN,
                    ..params
                }
            )
            .is_err()
        );
    }

    #[test]
    fn vertical_step_gives_one_column_of_edges() {
        // Step between x = 4 and x = 5: Sobel |gx| = 4·190 at x = 4 and x = 5 (a tie); OpenCV's
        // `m > left && m >= right` keeps the left one, x = 4.
        let e = canny(&step_image(10, 6, 5), 50.0, 100.0).unwrap();
        for y in 0..6 {
            for x in 0..10 {
                assert_eq!(e.is_edge(x, y), x == 4, "({x}, {y})");
            }
        }
    }

    #[test]
    fn hysteresis_keeps_weak_pixels_only_when_connected_to_strong_ones() {
        // Two separate vertical steps: one strong (contrast 100), one weak (contrast 20).
        let w = 20;
        let data = (0..w * 5)
            .map(|i| {
                let x = i % w;
                (if x >= 5 { 100.0 } else { 0.0 }) + (if x >= 15 { 20.0 } else { 0.0 })
            })
            .collect();
        let img = GrayF32::from_raw(w, 5, data).unwrap();
        // Sobel magnitude: 400 at the strong step, 80 at the weak one.
        let e = canny(&img, 50.0, 300.0).unwrap();
        assert!(e.is_edge(4, 2));
        assert!(!e.is_edge(14, 2));
        let e = canny(&img, 50.0, 60.0).unwrap();
        assert!(e.is_edge(14, 2));
        // Weak pixels joined to strong ones survive: a column whose contrast fades from 100 to 28
        // (Sobel |gx| from 400, strong, down to 112, weak).
        let data = (0..w * 10)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if x >= 5 { 100.0 } else { 8.0 * y as f32 }
            })
            .collect();
        let e = canny(&GrayF32::from_raw(w, 10, data).unwrap(), 50.0, 300.0).unwrap();
        for y in 0..10 {
            assert!(e.is_edge(4, y), "row {y}");
        }
    }

    #[test]
    fn auto_thresholds_are_scale_free() {
        let a = step_image(32, 16, 11);
        let b = GrayF32::from_raw(32, 16, a.data.iter().map(|v| v * 0.25).collect()).unwrap();
        let (ea, ta) = canny_auto(&a, &CannyParams::default()).unwrap();
        let (eb, tb) = canny_auto(&b, &CannyParams::default()).unwrap();
        assert_eq!(ea, eb);
        assert!(ea.count() >= 16);
        assert_eq!(ta.high * 0.25, tb.high);
    }

    #[test]
    fn auto_edges_of_renders_trace_the_silhouette() {
        // A rectangle [10, 30) × [8, 20) as a depth map in metres (2 m on 5 m) and as a 0/1 mask:
        // the same operator must put edges on its outline, within a pixel, and nowhere else.
        let (w, h) = (40u32, 28u32);
        let inside = |i: u32| (10..30).contains(&(i % w)) && (8..20).contains(&(i / w));
        let depth = GrayF32::from_raw(
            w,
            h,
            (0..w * h)
                .map(|i| if inside(i) { 2.0 } else { 5.0 })
                .collect(),
        )
        .unwrap();
        let mask =
            GrayF32::from_raw(w, h, (0..w * h).map(|i| inside(i) as u8 as f32).collect()).unwrap();
        for img in [depth, mask] {
            let (e, _) = canny_auto(&img, &CannyParams::default()).unwrap();
            let pts = e.points();
            assert!(pts.len() >= 2 * (20 + 12) - 8, "{} edge pixels", pts.len());
            for (x, y) in pts {
                let (x, y) = (x as i32, y as i32);
                let dx = (x - 10).abs().min((x - 29).abs());
                let dy = (y - 8).abs().min((y - 19).abs());
                let near_v = dx <= 1 && (7..=20).contains(&y);
                let near_h = dy <= 1 && (9..=30).contains(&x);
                assert!(near_v || near_h, "stray edge at ({x}, {y})");
            }
        }
    }

    #[test]
    fn rejects_bad_thresholds() {
        assert!(canny(&step_image(4, 4, 2), 10.0, 5.0).is_err());
        assert!(canny(&step_image(4, 4, 2), f32::NAN, 5.0).is_err());
    }

    #[test]
    fn quantile_of_uniform_values() {
        let v: Vec<f32> = (0..1000).map(|i| i as f32).collect();
        let q = quantile(&v, 999.0, 0.9);
        assert!((q - 900.0).abs() < 1.0, "{q}");
    }
}
