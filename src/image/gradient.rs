//! Image gradients: the 3×3 Sobel operator (as OpenCV's `Sobel(ksize=3)`, border replicated),
//! their magnitude, and orientation bins chosen by dot products with fixed unit vectors.
//!
//! Orientation is never computed with `atan2`: a bin is the fixed direction `(cos θ_k, sin θ_k)`
//! with the largest dot product with the gradient, as in Felzenszwalb's `features.cc`
//! (voc-release), so native and wasm bin identically without transcendental functions.
//! Hand-written rather than `imageproc::gradients::sobel_gradients` because that one returns
//! `i16`/`u16` images from `u8` input, while renders (depth, normals) arrive as `f32`.

use super::gray::GrayF32;

/// Unit vectors `(cos θ_k, sin θ_k)` for θ_k = k · 20°, k = 0..9 (Felzenszwalb's `uu`, `vv`).
pub const UNIT_20DEG: [(f32, f32); 9] = [
    (1.0, 0.0),
    (0.939_692_6, 0.342_020_14),
    (0.766_044_4, 0.642_787_6),
    (0.5, 0.866_025_4),
    (0.173_648_18, 0.984_807_7),
    (-0.173_648_18, 0.984_807_7),
    (-0.5, 0.866_025_4),
    (-0.766_044_4, 0.642_787_6),
    (-0.939_692_6, 0.342_020_14),
];

/// The contrast-sensitive orientation bin (0..18, 20° each, 0 = +x, counting towards +y) of the
/// gradient `(dx, dy)`, by the largest signed dot product with [`UNIT_20DEG`] and their opposites.
/// A zero gradient gets bin 0. Ties go to the lower bin, as in `features.cc`.
#[inline]
pub fn orientation_bin18(dx: f32, dy: f32) -> usize {
    let mut best = 0.0f32;
    let mut best_o = 0usize;
    for (o, &(u, v)) in UNIT_20DEG.iter().enumerate() {
        let dot = u * dx + v * dy;
        if dot > best {
            best = dot;
            best_o = o;
        } else if -dot > best {
            best = -dot;
            best_o = o + 9;
        }
    }
    best_o
}

/// Horizontal and vertical derivatives of an image, row-major like the image.
#[derive(Debug, Clone, PartialEq)]
pub struct Gradients {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// ∂I/∂x (towards +x, right), per pixel.
    pub gx: Vec<f32>,
    /// ∂I/∂y (towards +y, down), per pixel.
    pub gy: Vec<f32>,
}

impl Gradients {
    /// Euclidean magnitude `sqrt(gx² + gy²)` per pixel.
    pub fn magnitude(&self) -> Vec<f32> {
        self.gx
            .iter()
            .zip(&self.gy)
            .map(|(a, b)| (a * a + b * b).sqrt())
            .collect()
    }

    /// L1 magnitude `|gx| + |gy|` per pixel (OpenCV Canny's default norm).
    pub fn magnitude_l1(&self) -> Vec<f32> {
        self.gx
            .iter()
            .zip(&self.gy)
            .map(|(a, b)| a.abs() + b.abs())
            .collect()
    }

    /// The 18-bin contrast-sensitive orientation per pixel ([`orientation_bin18`]).
    pub fn orientation_bins18(&self) -> Vec<u8> {
        self.gx
            .iter()
            .zip(&self.gy)
            .map(|(&a, &b)| orientation_bin18(a, b) as u8)
            .collect()
    }
}

/// The 3×3 Sobel derivatives (unnormalised, kernel `[-1 0 1] ⊗ [1 2 1]ᵀ`), with the border replicated,
/// exactly OpenCV's `Sobel(src, CV_32F, 1, 0, 3, borderType=BORDER_REPLICATE)` and its `dy` twin.
pub fn sobel(img: &GrayF32) -> Gradients {
    let (w, h) = (img.w(), img.h());
    let mut gx = vec![0.0f32; w * h];
    let mut gy = vec![0.0f32; w * h];
    // Vertical pass first: s = smoothing [1 2 1] down the column, d = difference down the column.
    let mut s = vec![0.0f32; w];
    let mut d = vec![0.0f32; w];
    for y in 0..h {
        let up = img.row(y.saturating_sub(1));
        let mid = img.row(y);
        let down = img.row((y + 1).min(h - 1));
        for ((((s, d), &a), &b), &c) in s.iter_mut().zip(d.iter_mut()).zip(up).zip(mid).zip(down) {
            *s = a + 2.0 * b + c;
            *d = c - a;
        }
        let rx = &mut gx[y * w..(y + 1) * w];
        let ry = &mut gy[y * w..(y + 1) * w];
        if w == 1 {
            rx[0] = 0.0;
            ry[0] = 4.0 * d[0];
            continue;
        }
        // Horizontal pass: gx = [-1 0 1] on s, gy = [1 2 1] on d; interior without bounds checks.
        for x in 1..w - 1 {
            rx[x] = s[x + 1] - s[x - 1];
            ry[x] = d[x - 1] + 2.0 * d[x] + d[x + 1];
        }
        rx[0] = s[1] - s[0];
        ry[0] = 3.0 * d[0] + d[1];
        rx[w - 1] = s[w - 1] - s[w - 2];
        ry[w - 1] = d[w - 2] + 3.0 * d[w - 1];
    }
    Gradients {
        width: img.width,
        height: img.height,
        gx,
        gy,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobel_of_a_ramp_is_eight_times_the_slope() {
        // I = 2x + 3y: Sobel gx = 8 * 2 inside, gy = 8 * 3 inside.
        let img = GrayF32::from_raw(
            5,
            4,
            (0..20)
                .map(|i| (2 * (i % 5) + 3 * (i / 5)) as f32)
                .collect(),
        )
        .unwrap();
        let g = sobel(&img);
        for y in 1..3 {
            for x in 1..4 {
                assert_eq!(g.gx[y * 5 + x], 16.0);
                assert_eq!(g.gy[y * 5 + x], 24.0);
            }
        }
        // Replicated border: at x = 0 the difference spans only one pixel step.
        assert_eq!(g.gx[5], 8.0);
        assert_eq!(g.gy[0], 4.0 * 3.0);
    }

    #[test]
    fn orientation_bins_by_dot_product() {
        assert_eq!(orientation_bin18(1.0, 0.0), 0);
        assert_eq!(orientation_bin18(-1.0, 0.0), 9);
        assert_eq!(orientation_bin18(0.0, 1.0), 4); // 80° and 100° tie: the lower bin wins
        assert_eq!(orientation_bin18(0.0, -1.0), 13);
        assert_eq!(orientation_bin18(0.5, 0.866), 3);
        assert_eq!(orientation_bin18(0.0, 0.0), 0);
        // Mirroring x maps bin k (angle 20k) to angle 180 - 20k, i.e. bin (9 - k) mod 18.
        for k in 0..18 {
            let a = (k as f64 * 20.0 + 3.0).to_radians();
            let (dx, dy) = (a.cos() as f32, a.sin() as f32);
            let b = orientation_bin18(dx, dy);
            let m = orientation_bin18(-dx, dy);
            assert_eq!(b, k);
            assert_eq!(m, (27 - k) % 18, "k = {k}");
        }
    }
}
