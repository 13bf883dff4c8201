//! Small float-RGB image operations the scene generator composes with: bilinear sampling, box
//! downsampling (anti-aliasing), separable Gaussian blur, noise. Plain loops over slices so that
//! the compiler vectorises them; no transcendental functions (native and wasm give the same bytes).

use crate::rng::Pcg32;

/// A float RGB image, row-major, values nominally in [0, 1].
#[derive(Debug, Clone)]
pub struct RgbF {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major pixels.
    pub data: Vec<[f32; 3]>,
}

impl RgbF {
    /// A constant image.
    pub fn filled(width: usize, height: usize, c: [f32; 3]) -> Self {
        Self {
            width,
            height,
            data: vec![c; width * height],
        }
    }

    /// From 8-bit RGB.
    pub fn from_rgb8(img: &image::RgbImage) -> Self {
        let data = img
            .pixels()
            .map(|p| {
                [
                    p[0] as f32 / 255.0,
                    p[1] as f32 / 255.0,
                    p[2] as f32 / 255.0,
                ]
            })
            .collect();
        Self {
            width: img.width() as usize,
            height: img.height() as usize,
            data,
        }
    }

    /// To 8-bit RGB (clamped, rounded).
    pub fn to_rgb8(&self) -> image::RgbImage {
        let mut out = image::RgbImage::new(self.width as u32, self.height as u32);
        for (o, p) in out.pixels_mut().zip(&self.data) {
            *o = image::Rgb(p.map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8));
        }
        out
    }

    /// Bilinear sample at continuous coordinates (pixel centres at k + 0.5), clamped at the border.
    pub fn sample(&self, x: f32, y: f32) -> [f32; 3] {
        let fx = (x - 0.5).clamp(0.0, (self.width - 1) as f32);
        let fy = (y - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (fx as usize, fy as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (ax, ay) = (fx - x0 as f32, fy - y0 as f32);
        let p = |x: usize, y: usize| self.data[y * self.width + x];
        let (a, b, c, d) = (p(x0, y0), p(x1, y0), p(x0, y1), p(x1, y1));
        std::array::from_fn(|k| {
            let top = a[k] + (b[k] - a[k]) * ax;
            let bot = c[k] + (d[k] - c[k]) * ax;
            top + (bot - top) * ay
        })
    }

    /// The mean of each `s × s` block (the inverse of rendering at `s×` for anti-aliasing).
    pub fn downsample(&self, s: usize) -> Self {
        let (w, h) = (self.width / s, self.height / s);
        let mut out = Self::filled(w, h, [0.0; 3]);
        let norm = 1.0 / (s * s) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0f32; 3];
                for dy in 0..s {
                    let row = &self.data[(y * s + dy) * self.width + x * s..][..s];
                    for p in row {
                        for k in 0..3 {
                            acc[k] += p[k];
                        }
                    }
                }
                out.data[y * w + x] = acc.map(|v| v * norm);
            }
        }
        out
    }

    /// Separable Gaussian blur with standard deviation `sigma` pixels (kernel weights from exp of a
    /// polynomial computed with `geometry::det`, so every target gets the same kernel).
    pub fn blur(&self, sigma: f32) -> Self {
        if sigma <= 0.05 {
            return self.clone();
        }
        let k = gaussian_kernel(sigma);
        let r = (k.len() / 2) as isize;
        let (w, h) = (self.width as isize, self.height as isize);
        let mut tmp = self.clone();
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0f32; 3];
                for (i, wt) in k.iter().enumerate() {
                    let sx = (x + i as isize - r).clamp(0, w - 1);
                    let p = self.data[(y * w + sx) as usize];
                    for c in 0..3 {
                        acc[c] += p[c] * wt;
                    }
                }
                tmp.data[(y * w + x) as usize] = acc;
            }
        }
        let mut out = tmp.clone();
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0f32; 3];
                for (i, wt) in k.iter().enumerate() {
                    let sy = (y + i as isize - r).clamp(0, h - 1);
                    let p = tmp.data[(sy * w + x) as usize];
                    for c in 0..3 {
                        acc[c] += p[c] * wt;
                    }
                }
                out.data[(y * w + x) as usize] = acc;
            }
        }
        out
    }

    /// Adds Gaussian noise of standard deviation `sigma` (in [0, 1] units) to every channel.
    pub fn add_noise(&mut self, sigma: f32, rng: &mut Pcg32) {
        for p in &mut self.data {
            for v in p.iter_mut() {
                *v += sigma * rng.normal() as f32;
            }
        }
    }
}

/// A normalised 1-D Gaussian kernel of radius ⌈3σ⌉.
pub fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let r = (3.0 * sigma).ceil().max(1.0) as i32;
    let mut k: Vec<f32> = (-r..=r)
        .map(|i| {
            crate::geometry::det::exp(-((i * i) as f64) / (2.0 * (sigma as f64).powi(2))) as f32
        })
        .collect();
    let s: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    k
}

/// Blurs a single-channel float image (a soft shadow or matte) with a separable box filter of
/// radius `r`, applied `passes` times (three passes approximate a Gaussian).
pub fn box_blur_gray(data: &mut [f32], width: usize, height: usize, r: usize, passes: usize) {
    if r == 0 || width == 0 || height == 0 {
        return;
    }
    let mut line = vec![0.0f32; width.max(height)];
    for _ in 0..passes {
        for y in 0..height {
            let row = &mut data[y * width..(y + 1) * width];
            blur_line(row, &mut line[..width], r);
        }
        let mut col = vec![0.0f32; height];
        for x in 0..width {
            for y in 0..height {
                col[y] = data[y * width + x];
            }
            blur_line(&mut col, &mut line[..height], r);
            for y in 0..height {
                data[y * width + x] = col[y];
            }
        }
    }
}

fn blur_line(v: &mut [f32], scratch: &mut [f32], r: usize) {
    let n = v.len();
    let mut acc = 0.0f32;
    let at = |i: isize| v[i.clamp(0, n as isize - 1) as usize];
    for i in -(r as isize)..=(r as isize) {
        acc += at(i);
    }
    let norm = 1.0 / (2 * r + 1) as f32;
    for i in 0..n {
        scratch[i] = acc * norm;
        acc += at(i as isize + r as isize + 1) - at(i as isize - r as isize);
    }
    v.copy_from_slice(scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsample_averages_blocks() {
        let mut img = RgbF::filled(4, 2, [0.0; 3]);
        img.data[0] = [1.0, 1.0, 1.0];
        let d = img.downsample(2);
        assert_eq!((d.width, d.height), (2, 1));
        assert_eq!(d.data[0], [0.25; 3]);
        assert_eq!(d.data[1], [0.0; 3]);
    }

    #[test]
    fn blurs_keep_the_mean_of_a_constant_image() {
        let img = RgbF::filled(9, 7, [0.3, 0.5, 0.7]);
        let b = img.blur(1.5);
        assert!(
            b.data
                .iter()
                .all(|p| (p[0] - 0.3).abs() < 1e-5 && (p[2] - 0.7).abs() < 1e-5)
        );
        let mut g = vec![0.0f32; 25];
        g[12] = 25.0;
        box_blur_gray(&mut g, 5, 5, 1, 1);
        assert!((g.iter().sum::<f32>() - 25.0).abs() < 1e-4);
        assert!((g[12] - 25.0 / 9.0).abs() < 1e-5);
    }

    #[test]
    fn bilinear_sample_interpolates_between_pixel_centres() {
        let mut img = RgbF::filled(2, 1, [0.0; 3]);
        img.data[1] = [1.0; 3];
        assert_eq!(img.sample(0.5, 0.5)[0], 0.0);
        assert_eq!(img.sample(1.5, 0.5)[0], 1.0);
        assert!((img.sample(1.0, 0.5)[0] - 0.5).abs() < 1e-6);
    }
}
