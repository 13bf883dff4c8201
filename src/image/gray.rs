//! Greyscale images in `f32`, the one image type every feature kernel reads.
//!
//! [`GrayF32`] is a plain row-major buffer (`data[y * width + x]`), not `image::ImageBuffer<Luma<f32>>`:
//! kernels index the slice directly, take row sub-slices and let the compiler drop bounds checks and
//! vectorise (simd128 on wasm). Photos arrive as [`image::RgbImage`] and become grey with the
//! ITU-R BT.601 weights that OpenCV's `cvtColor(RGB2GRAY)` uses, on the 0–255 scale (not rounded), so
//! gradient thresholds read in the same units as OpenCV's. Renders (binary edge maps, depth, normals)
//! come in as `GrayF32` directly through [`GrayF32::from_raw`].

use image::RgbImage;

/// What is wrong with an image handed to a feature.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeatureError {
    /// A width or height is zero.
    #[error("the image is {width}×{height} pixels; both sides must be at least 1")]
    Empty {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// The buffer does not hold width × height values.
    #[error("the image is {width}×{height} pixels but its buffer holds {len} values")]
    BadLength {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Values in the buffer.
        len: usize,
    },
    /// Two images that must match in size do not.
    #[error(
        "the images are {a_width}×{a_height} and {b_width}×{b_height} pixels; they must be the same size"
    )]
    SizeMismatch {
        /// Width of the first.
        a_width: u32,
        /// Height of the first.
        a_height: u32,
        /// Width of the second.
        b_width: u32,
        /// Height of the second.
        b_height: u32,
    },
    /// A parameter is out of its range.
    #[error("the parameter {name} is {value}, but it must be {rule}")]
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What it must be.
        rule: &'static str,
    },
    /// A value is NaN or infinite.
    #[error("the image has a NaN or infinite value at pixel ({x}, {y})")]
    NotFinite {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
    },
}

/// A greyscale image, row-major, `data[y * width + x]`, one `f32` per pixel.
///
/// Photos are on the 0–255 scale ([`rgb_to_gray`]); renders may use any finite scale (the edge
/// operator's automatic thresholds are scale-free). Pixel `(x, y)` covers `[x, x+1) × [y, y+1)` and
/// its centre is `(x + 0.5, y + 0.5)`, as in [`crate::geometry::camera`].
#[derive(Debug, Clone, PartialEq)]
pub struct GrayF32 {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` values, row by row.
    pub data: Vec<f32>,
}

impl GrayF32 {
    /// An image of `width × height` zeros; both sides must be at least 1.
    pub fn new(width: u32, height: u32) -> Result<Self, FeatureError> {
        check_size(width, height)?;
        Ok(Self {
            width,
            height,
            data: vec![0.0; width as usize * height as usize],
        })
    }

    /// Wraps a buffer after checking its length and that every value is finite.
    pub fn from_raw(width: u32, height: u32, data: Vec<f32>) -> Result<Self, FeatureError> {
        check_size(width, height)?;
        if data.len() != width as usize * height as usize {
            return Err(FeatureError::BadLength {
                width,
                height,
                len: data.len(),
            });
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(FeatureError::NotFinite {
                x: (i % width as usize) as u32,
                y: (i / width as usize) as u32,
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Converts 8-bit grey values (0–255) to `f32`.
    pub fn from_luma8(img: &image::GrayImage) -> Result<Self, FeatureError> {
        let (w, h) = img.dimensions();
        check_size(w, h)?;
        Ok(Self {
            width: w,
            height: h,
            data: img.as_raw().iter().map(|&v| v as f32).collect(),
        })
    }

    /// Width as `usize`.
    #[inline]
    pub fn w(&self) -> usize {
        self.width as usize
    }

    /// Height as `usize`.
    #[inline]
    pub fn h(&self) -> usize {
        self.height as usize
    }

    /// The value at `(x, y)`, or `None` outside the image.
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Option<f32> {
        if x < self.width && y < self.height {
            self.data.get(y as usize * self.w() + x as usize).copied()
        } else {
            None
        }
    }

    /// Row `y` as a slice (`y < height` is the caller's contract inside the crate).
    #[inline]
    pub(crate) fn row(&self, y: usize) -> &[f32] {
        let w = self.w();
        &self.data[y * w..(y + 1) * w]
    }

    /// The sub-image `[x0, x0+w) × [y0, y0+h)`, clipped to the image; `Err` when nothing is left.
    pub fn crop(&self, x0: u32, y0: u32, w: u32, h: u32) -> Result<Self, FeatureError> {
        let x1 = x0.saturating_add(w).min(self.width);
        let y1 = y0.saturating_add(h).min(self.height);
        let (cw, ch) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
        check_size(cw, ch)?;
        let mut data = Vec::with_capacity(cw as usize * ch as usize);
        for y in y0..y1 {
            data.extend_from_slice(&self.row(y as usize)[x0 as usize..x1 as usize]);
        }
        Ok(Self {
            width: cw,
            height: ch,
            data,
        })
    }

    /// Resizes by area averaging (each output pixel is the mean of the input area it covers), the
    /// resampling Felzenszwalb's HOG pyramid uses. Separable; exact for integer factors.
    pub fn resize_area(&self, new_w: u32, new_h: u32) -> Result<Self, FeatureError> {
        check_size(new_w, new_h)?;
        // Horizontal pass, then vertical, each a sparse matrix of (source index, weight) per output.
        let wx = area_weights(self.w(), new_w as usize);
        let wy = area_weights(self.h(), new_h as usize);
        let (nw, nh) = (new_w as usize, new_h as usize);
        let mut tmp = vec![0.0f32; nw * self.h()];
        for y in 0..self.h() {
            let src = self.row(y);
            let dst = &mut tmp[y * nw..(y + 1) * nw];
            for (d, ws) in dst.iter_mut().zip(&wx) {
                *d = ws
                    .iter()
                    .map(|&(i, wt)| src.get(i).copied().unwrap_or(0.0) * wt)
                    .sum();
            }
        }
        let mut out = vec![0.0f32; nw * nh];
        for (oy, ws) in wy.iter().enumerate() {
            let dst = &mut out[oy * nw..(oy + 1) * nw];
            for &(sy, wt) in ws {
                let src = &tmp[sy * nw..(sy + 1) * nw];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d += s * wt;
                }
            }
        }
        Ok(Self {
            width: new_w,
            height: new_h,
            data: out,
        })
    }
}

/// For each of `m` outputs over `n` inputs, the inputs it covers and their weights (summing to 1).
fn area_weights(n: usize, m: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = n as f64 / m as f64;
    (0..m)
        .map(|o| {
            let (a, b) = (o as f64 * scale, (o + 1) as f64 * scale);
            let mut v = Vec::new();
            let mut i = a.floor() as usize;
            while (i as f64) < b && i < n {
                let lo = a.max(i as f64);
                let hi = b.min((i + 1) as f64);
                if hi > lo {
                    v.push((i, ((hi - lo) / scale) as f32));
                }
                i += 1;
            }
            v
        })
        .collect()
}

pub(crate) fn check_size(width: u32, height: u32) -> Result<(), FeatureError> {
    if width == 0 || height == 0 {
        Err(FeatureError::Empty { width, height })
    } else {
        Ok(())
    }
}

/// RGB → grey with BT.601 weights (0.299 R + 0.587 G + 0.114 B), on the 0–255 scale, not rounded.
///
/// Fails only on an empty image.
pub fn rgb_to_gray(img: &RgbImage) -> Result<GrayF32, FeatureError> {
    let (w, h) = img.dimensions();
    check_size(w, h)?;
    let data = img
        .as_raw()
        .chunks_exact(3)
        .map(|p| 0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32)
        .collect();
    Ok(GrayF32 {
        width: w,
        height: h,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gray_weights_match_bt601() {
        let img = RgbImage::from_raw(3, 1, vec![255, 0, 0, 0, 255, 0, 10, 20, 30]).unwrap();
        let g = rgb_to_gray(&img).unwrap();
        assert!((g.data[0] - 76.245).abs() < 1e-3);
        assert!((g.data[1] - 149.685).abs() < 1e-3);
        assert!((g.data[2] - (2.99 + 11.74 + 3.42)).abs() < 1e-3);
    }

    #[test]
    fn from_raw_rejects_bad_input() {
        assert!(matches!(
            GrayF32::from_raw(2, 2, vec![0.0; 3]),
            Err(FeatureError::BadLength { .. })
        ));
        assert!(matches!(
            GrayF32::from_raw(0, 2, vec![]),
            Err(FeatureError::Empty { .. })
        ));
        assert!(matches!(
            GrayF32::from_raw(2, 1, vec![0.0, f32::NAN]),
            Err(FeatureError::NotFinite { x: 1, y: 0 })
        ));
    }

    #[test]
    fn resize_area_halves_by_averaging_and_keeps_mean() {
        let g = GrayF32::from_raw(4, 2, vec![0., 2., 4., 6., 2., 4., 6., 8.]).unwrap();
        let r = g.resize_area(2, 1).unwrap();
        assert_eq!(r.data, vec![2.0, 6.0]);
        // Non-integer factor: the mean is preserved.
        let g = GrayF32::from_raw(5, 3, (0..15).map(|v| v as f32).collect()).unwrap();
        let r = g.resize_area(3, 2).unwrap();
        let m0: f32 = g.data.iter().sum::<f32>() / 15.0;
        let m1: f32 = r.data.iter().sum::<f32>() / 6.0;
        assert!((m0 - m1).abs() < 1e-4);
    }

    #[test]
    fn crop_clips() {
        let g = GrayF32::from_raw(3, 3, (0..9).map(|v| v as f32).collect()).unwrap();
        let c = g.crop(1, 1, 5, 5).unwrap();
        assert_eq!(
            (c.width, c.height, c.data.clone()),
            (2, 2, vec![4., 5., 7., 8.])
        );
        assert!(g.crop(3, 0, 1, 1).is_err());
    }
}
