//! Harris corners ranked by response: the baseline of Fig. 6 (C. Harris, M. Stephens, "A Combined
//! Corner and Edge Detector", Alvey 1988). Sobel gradients, the structure tensor smoothed by a
//! Gaussian of σ = 1.5 px, `R = det M − k (tr M)²` with k = 0.04, 3 × 3 local maxima with R > 0,
//! best first. Hand-written (a dozen lines on the crate's own Sobel and Gaussian) to keep the
//! baseline on exactly the same grey image as the detectors.

use crate::geometry::Point2;
use crate::image::gaussian::gaussian_blur;
use crate::image::gradient::sobel;
use crate::image::gray::{FeatureError, GrayF32};

/// Harris corners of a grey image as (pixel centre, response), strongest first, at most `max`.
pub fn harris_corners(img: &GrayF32, max: usize) -> Result<Vec<(Point2, f32)>, FeatureError> {
    let g = sobel(img);
    let (w, h) = (img.width, img.height);
    let prod = |f: &dyn Fn(f32, f32) -> f32| GrayF32 {
        width: w,
        height: h,
        data: g.gx.iter().zip(&g.gy).map(|(&x, &y)| f(x, y)).collect(),
    };
    let xx = gaussian_blur(&prod(&|x, _| x * x), 1.5)?;
    let yy = gaussian_blur(&prod(&|_, y| y * y), 1.5)?;
    let xy = gaussian_blur(&prod(&|x, y| x * y), 1.5)?;
    let r: Vec<f32> = (0..xx.data.len())
        .map(|i| {
            xx.data[i] * yy.data[i]
                - xy.data[i] * xy.data[i]
                - 0.04 * (xx.data[i] + yy.data[i]).powi(2)
        })
        .collect();
    let (wu, hu) = (w as usize, h as usize);
    let mut out = Vec::new();
    for y in 1..hu.saturating_sub(1) {
        for x in 1..wu.saturating_sub(1) {
            let v = r[y * wu + x];
            if v <= 0.0 {
                continue;
            }
            let is_max = (y - 1..=y + 1).all(|yy| {
                (x - 1..=x + 1).all(|xx| {
                    (xx == x && yy == y)
                        || r[yy * wu + xx] < v
                        || (r[yy * wu + xx] == v && (yy, xx) > (y, x))
                })
            });
            if is_max {
                out.push((Point2::new(x as f64 + 0.5, y as f64 + 0.5), v));
            }
        }
    }
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out.truncate(max);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_four_corners_of_a_square_first() {
        let mut img = GrayF32::new(64, 64).unwrap();
        for y in 20..44 {
            for x in 20..44 {
                img.data[y * 64 + x] = 255.0;
            }
        }
        let c = harris_corners(&img, 4).unwrap();
        assert_eq!(c.len(), 4);
        for (p, _) in c {
            let near = [(20.0, 20.0), (44.0, 20.0), (20.0, 44.0), (44.0, 44.0)]
                .iter()
                .any(|&(x, y)| (p.x - x).abs() < 3.0 && (p.y - y).abs() < 3.0);
            assert!(near, "{p:?}");
        }
    }
}
