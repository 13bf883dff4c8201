//! Separable Gaussian smoothing with SciPy's `ndimage.gaussian_filter` conventions: the kernel is
//! truncated at `int(truncate · σ + 0.5)` pixels (truncate = 4) and the border is mirrored with the
//! edge pixel repeated (`mode='reflect'`: … c b a | a b c …).
//!
//! Hand-written: `imageproc::filter::gaussian_blur_f32` works on `ImageBuffer`s and uses a different
//! kernel extent and border, and superpixels must match scikit-image, which calls SciPy. The kernel
//! weights use `crate::geometry::det::exp`, so they are bit-identical natively and in wasm.

use super::gray::{FeatureError, GrayF32};
use crate::geometry::det;

/// The normalised 1-D kernel for σ (pixels), radius `int(4σ + 0.5)`; `[1.0]` for σ ≤ 0.
pub fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    if !(sigma > 0.0) {
        return vec![1.0];
    }
    let s = sigma as f64;
    let radius = (4.0 * s + 0.5) as i64;
    let w: Vec<f64> = (-radius..=radius)
        .map(|i| det::exp(-0.5 * (i * i) as f64 / (s * s)))
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|v| (v / sum) as f32).collect()
}

/// Mirror index `i` into `0..n` with SciPy's 'reflect' rule (edge repeated).
#[inline]
fn reflect(mut i: i64, n: i64) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * n;
    i = i.rem_euclid(period);
    if i >= n {
        (period - 1 - i) as usize
    } else {
        i as usize
    }
}

/// Smooths `img` with a Gaussian of standard deviation `sigma` pixels (σ = 0 returns a copy).
pub fn gaussian_blur(img: &GrayF32, sigma: f32) -> Result<GrayF32, FeatureError> {
    if !(sigma >= 0.0) || !sigma.is_finite() {
        return Err(FeatureError::BadParameter {
            name: "sigma",
            value: sigma.to_string(),
            rule: "finite and ≥ 0",
        });
    }
    let k = gaussian_kernel(sigma);
    if k.len() == 1 {
        return Ok(img.clone());
    }
    let r = (k.len() / 2) as i64;
    let (w, h) = (img.w(), img.h());
    // Horizontal pass into a padded row, so the inner loop is a plain dot product.
    let mut tmp = vec![0.0f32; w * h];
    let mut padded = vec![0.0f32; w + 2 * r as usize];
    for y in 0..h {
        let src = img.row(y);
        for (j, p) in padded.iter_mut().enumerate() {
            *p = src[reflect(j as i64 - r, w as i64)];
        }
        // One shifted multiply-add of the whole row per tap (vectorises, unlike a per-pixel dot product).
        let dst = &mut tmp[y * w..(y + 1) * w];
        for (t, &kt) in k.iter().enumerate() {
            for (d, &p) in dst.iter_mut().zip(&padded[t..t + w]) {
                *d += kt * p;
            }
        }
    }
    // Vertical pass: accumulate whole rows (vectorises across x).
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        let dst = &mut out[y * w..(y + 1) * w];
        for (t, &kt) in k.iter().enumerate() {
            let sy = reflect(y as i64 + t as i64 - r, h as i64);
            let src = &tmp[sy * w..(sy + 1) * w];
            for (d, s) in dst.iter_mut().zip(src) {
                *d += kt * s;
            }
        }
    }
    GrayF32::from_raw(img.width, img.height, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_is_normalised_and_has_scipy_radius() {
        let k = gaussian_kernel(1.0);
        assert_eq!(k.len(), 9);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(gaussian_kernel(0.8).len(), 2 * 3 + 1);
    }

    #[test]
    fn reflect_repeats_the_edge() {
        assert_eq!(reflect(-1, 4), 0);
        assert_eq!(reflect(-2, 4), 1);
        assert_eq!(reflect(4, 4), 3);
        assert_eq!(reflect(5, 4), 2);
    }

    #[test]
    fn blur_preserves_constants_and_sums_of_impulses() {
        let c = GrayF32::from_raw(7, 5, vec![3.0; 35]).unwrap();
        let b = gaussian_blur(&c, 1.5).unwrap();
        assert!(b.data.iter().all(|v| (v - 3.0).abs() < 1e-5));
        let mut d = vec![0.0; 21 * 21];
        d[10 * 21 + 10] = 1.0;
        let b = gaussian_blur(&GrayF32::from_raw(21, 21, d).unwrap(), 1.0).unwrap();
        assert!((b.data.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        // Separable: the centre is k0².
        let k = gaussian_kernel(1.0);
        assert!((b.data[10 * 21 + 10] - k[4] * k[4]).abs() < 1e-7);
    }
}
