//! Local Binary Patterns (T. Ojala, M. Pietikäinen, T. Mäenpää, "Multiresolution Gray-Scale and
//! Rotation Invariant Texture Classification with Local Binary Patterns", PAMI 2002), and their
//! histograms over a mask or a band along a silhouette: the f_texture feature.
//!
//! Codes are identical to `skimage.feature.local_binary_pattern(image, P, R, method)` for the
//! methods `default`, `ror` and `uniform`: the same neighbour offsets (`−R sin(2πp/P)`, `R cos(2πp/P)`
//! rounded to 5 decimals), the same `f64` bilinear interpolation with 0 outside the image, and the
//! same `≥` comparison. The offsets use `crate::geometry::det` trig, so codes are identical natively
//! and in wasm. Written here because `imageproc::local_binary_patterns` only has the 8-neighbour,
//! radius-1 code without interpolation.

use super::gray::{FeatureError, GrayF32};
use crate::geometry::det;

/// Which LBP code (scikit-image's method names).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LbpMethod {
    /// `Σ s_p 2^p`, codes `0..2^P`.
    Default,
    /// Rotation-invariant: the smallest circular bit rotation of the default code.
    RotationInvariant,
    /// Rotation-invariant uniform: the number of set bits when the pattern has at most two 0/1
    /// transitions, else `P + 1`; codes `0..=P+1`.
    Uniform,
}

impl LbpMethod {
    /// Number of distinct codes for `p` neighbours (the histogram length).
    pub fn bins(self, p: u32) -> usize {
        match self {
            LbpMethod::Default | LbpMethod::RotationInvariant => 1usize << p,
            LbpMethod::Uniform => p as usize + 2,
        }
    }
}

/// LBP codes per pixel, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct LbpCodes {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Neighbours per pattern.
    pub p: u32,
    /// The method the codes were computed with.
    pub method: LbpMethod,
    /// One code per pixel.
    pub codes: Vec<u16>,
}

#[inline]
fn pixel(img: &GrayF32, r: i64, c: i64) -> f64 {
    if r < 0 || c < 0 || r >= img.height as i64 || c >= img.width as i64 {
        0.0
    } else {
        img.data[r as usize * img.w() + c as usize] as f64
    }
}

/// LBP codes of `img` with `p` neighbours (1..=16) on a circle of radius `r` pixels.
pub fn local_binary_pattern(
    img: &GrayF32,
    p: u32,
    r: f64,
    method: LbpMethod,
) -> Result<LbpCodes, FeatureError> {
    let mut codes = vec![0u16; img.w() * img.h()];
    local_binary_pattern_rows(img, p, r, method, 0..img.h(), &mut codes)?;
    Ok(LbpCodes {
        width: img.width,
        height: img.height,
        p,
        method,
        codes,
    })
}

/// The rows `rows` of [`local_binary_pattern`] written into `codes` (image-sized, row-major), so
/// that the codes can be computed a band of rows per slice of work; rows outside the image are
/// skipped.
pub fn local_binary_pattern_rows(
    img: &GrayF32,
    p: u32,
    r: f64,
    method: LbpMethod,
    rows: std::ops::Range<usize>,
    codes: &mut [u16],
) -> Result<(), FeatureError> {
    if !(1..=16).contains(&p) {
        return Err(FeatureError::BadParameter {
            name: "P",
            value: p.to_string(),
            rule: "between 1 and 16",
        });
    }
    if !(r > 0.0 && r.is_finite()) {
        return Err(FeatureError::BadParameter {
            name: "R",
            value: r.to_string(),
            rule: "finite and > 0",
        });
    }
    let (w, h) = (img.w(), img.h());
    if codes.len() != w * h {
        return Err(FeatureError::BadParameter {
            name: "codes",
            value: codes.len().to_string(),
            rule: "one code per pixel",
        });
    }
    let round5 = |v: f64| (v * 1e5).round_ties_even() / 1e5;
    let offs: Vec<(f64, f64)> = (0..p)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / p as f64;
            (round5(-r * det::sin(a)), round5(r * det::cos(a)))
        })
        .collect();
    // Per neighbour, the integer offsets of the four interpolation samples (the same for every pixel:
    // `floor(row + dr) = row + floor(dr)` for an integer row) decide whether a pixel's samples all lie
    // inside the image; inside, they are read without bounds checks. The arithmetic of each sample is
    // skimage's (`rr = row + dr`, then floor, ceil and the bilinear weights), so codes stay identical.
    let reach = offs
        .iter()
        .flat_map(|&(dr, dc)| [dr.abs().ceil(), dc.abs().ceil()])
        .fold(0.0, f64::max) as usize;
    // floor and ceil of (row + dr, col + dc) as offsets from (row, col), shifted by `reach` to stay
    // unsigned: exact, as row + dr is never an integer unless dr is.
    let cells: Vec<(usize, usize, usize, usize)> = offs
        .iter()
        .map(|&(dr, dc)| {
            let k = |v: f64| (v + reach as f64) as usize;
            (k(dr.floor()), k(dr.ceil()), k(dc.floor()), k(dc.ceil()))
        })
        .collect();
    let mut bits = [0u32; 16];
    let bits = &mut bits[..p as usize];
    for row in rows.start.min(h)..rows.end.min(h) {
        let row_inside = row >= reach && row + reach < h;
        for col in 0..w {
            let centre = img.data[row * w + col] as f64;
            let inside = row_inside && col >= reach && col + reach < w;
            for ((b, &(dr, dc)), &(r0, r1, c0, c1)) in bits.iter_mut().zip(&offs).zip(&cells) {
                let (rr, cc) = (row as f64 + dr, col as f64 + dc);
                // The fractional offsets and the four samples (top left, top right, bottom left,
                // bottom right), then skimage's bilinear interpolation.
                let (fr, fc, [s00, s01, s10, s11]) = if inside {
                    let (minr, maxr, minc, maxc) = (
                        row + r0 - reach,
                        row + r1 - reach,
                        col + c0 - reach,
                        col + c1 - reach,
                    );
                    let at = |r: usize, c: usize| img.data[r * w + c] as f64;
                    (
                        rr - minr as f64,
                        cc - minc as f64,
                        [
                            at(minr, minc),
                            at(minr, maxc),
                            at(maxr, minc),
                            at(maxr, maxc),
                        ],
                    )
                } else {
                    let (minr, minc) = (rr.floor(), cc.floor());
                    let (maxr, maxc) = (rr.ceil() as i64, cc.ceil() as i64);
                    let (r, c) = (minr as i64, minc as i64);
                    (
                        rr - minr,
                        cc - minc,
                        [
                            pixel(img, r, c),
                            pixel(img, r, maxc),
                            pixel(img, maxr, c),
                            pixel(img, maxr, maxc),
                        ],
                    )
                };
                let top = (1.0 - fc) * s00 + fc * s01;
                let bottom = (1.0 - fc) * s10 + fc * s11;
                let v = (1.0 - fr) * top + fr * bottom;
                *b = (v - centre >= 0.0) as u32;
            }
            let code = match method {
                LbpMethod::Uniform => {
                    let changes: u32 = bits.windows(2).map(|w| (w[0] != w[1]) as u32).sum();
                    if changes <= 2 {
                        bits.iter().sum::<u32>()
                    } else {
                        p + 1
                    }
                }
                LbpMethod::Default | LbpMethod::RotationInvariant => {
                    let v: u32 = bits.iter().enumerate().map(|(i, &b)| b << i).sum();
                    if method == LbpMethod::Default {
                        v
                    } else {
                        let mut best = v;
                        let mut x = v;
                        for _ in 1..p {
                            x = (x >> 1) | ((x & 1) << (p - 1));
                            best = best.min(x);
                        }
                        best
                    }
                }
            };
            codes[row * w + col] = code as u16;
        }
    }
    Ok(())
}

impl LbpCodes {
    /// The normalised histogram (sums to 1; all zeros for an empty mask) of the codes at pixels
    /// where `mask[i] != 0`; `mask` has one entry per pixel.
    pub fn histogram(&self, mask: &[u8]) -> Result<Vec<f32>, FeatureError> {
        if mask.len() != self.codes.len() {
            return Err(FeatureError::BadLength {
                width: self.width,
                height: self.height,
                len: mask.len(),
            });
        }
        let mut hist = vec![0u32; self.method.bins(self.p)];
        for (&c, &m) in self.codes.iter().zip(mask) {
            if m != 0 {
                if let Some(h) = hist.get_mut(c as usize) {
                    *h += 1;
                }
            }
        }
        let total: u32 = hist.iter().sum();
        Ok(hist
            .iter()
            .map(|&v| {
                if total == 0 {
                    0.0
                } else {
                    v as f32 / total as f32
                }
            })
            .collect())
    }
}

/// The χ² distance `½ Σ (a − b)² / (a + b)` of two histograms (bins with a + b = 0 skipped).
pub fn chi2(a: &[f32], b: &[f32]) -> f32 {
    0.5 * a
        .iter()
        .zip(b)
        .map(|(&x, &y)| {
            if x + y > 0.0 {
                (x - y) * (x - y) / (x + y)
            } else {
                0.0
            }
        })
        .sum::<f32>()
}

/// The bands along a silhouette: `(inside, outside)`, the mask pixels within `width_px` (Euclidean)
/// of a non-mask pixel (mask minus its erosion) and the non-mask pixels within `width_px` of the
/// mask (its dilation minus the mask), inside the `width × height` window.
///
/// Written as disk stamps around the boundary, not two distance transforms (which it replaced:
/// the transforms were two thirds of all distance-transform time in scoring, ~12 % of a known-f
/// detection): the nearest non-mask pixel to a mask pixel always has a mask pixel among its 8
/// neighbours (else one of its neighbours would be nearer), so stamping a disk of radius
/// `width_px` around every such pixel reaches exactly the pixels the transform would; the same
/// the other way round. Identical output (tested against the transforms). The boundary is found
/// from 3 × 3 minima and maxima and the disks are stamped a row span at a time (a per-pixel test
/// of the eight neighbours, each bounds-checked, was about 3 % of a known-f detection).
pub fn silhouette_bands(
    mask: &[u8],
    width: u32,
    height: u32,
    width_px: f32,
) -> Result<(Vec<u8>, Vec<u8>), FeatureError> {
    let (w, h) = (width as usize, height as usize);
    if width == 0 || height == 0 {
        return Err(FeatureError::Empty { width, height });
    }
    if mask.len() != w * h {
        return Err(FeatureError::BadLength {
            width,
            height,
            len: mask.len(),
        });
    }
    let r = width_px.max(0.0).floor() as i64;
    let r2 = width_px * width_px;
    // The disk as row spans: for each dy, the dx in -reach..=reach (a disk's row is contiguous).
    let spans: Vec<(i64, i64)> = (-r..=r)
        .filter_map(|dy| {
            let reach = (0..=r)
                .take_while(|&dx| ((dx * dx + dy * dy) as f32) <= r2)
                .last()?;
            Some((dy, reach))
        })
        .collect();
    let b: Vec<u8> = mask.iter().map(|&v| u8::from(v != 0)).collect();
    // A pixel with an 8-neighbour of the other kind (inside the window) is on the boundary: its
    // 3 × 3 neighbourhood, cut to the window, holds both values, i.e. its minimum differs from its
    // maximum. Row minima and maxima over three columns first (loops that vectorise), then over
    // three rows.
    let (mut lo, mut hi) = (vec![0u8; w * h], vec![0u8; w * h]);
    for ((row, lo), hi) in b
        .chunks_exact(w)
        .zip(lo.chunks_exact_mut(w))
        .zip(hi.chunks_exact_mut(w))
    {
        for x in 0..w {
            let (a, c) = (row[x.saturating_sub(1)], row[(x + 1).min(w - 1)]);
            lo[x] = row[x].min(a).min(c);
            hi[x] = row[x].max(a).max(c);
        }
    }
    let (mut band_in, mut band_out) = (vec![0u8; w * h], vec![0u8; w * h]);
    let mut boundary = vec![false; w];
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for (x, on) in boundary.iter_mut().enumerate() {
            let (mut l, mut u) = (1u8, 0u8);
            for yy in y0..=y1 {
                l = l.min(lo[yy * w + x]);
                u = u.max(hi[yy * w + x]);
            }
            *on = l != u;
        }
        for x in (0..w).filter(|&x| boundary[x]) {
            // A non-mask boundary pixel stamps the inside band, a mask one the outside band.
            let m = b[y * w + x];
            let target = if m != 0 { &mut band_out } else { &mut band_in };
            for &(dy, reach) in &spans {
                let qy = y as i64 + dy;
                if qy < 0 || qy >= h as i64 {
                    continue;
                }
                let (qa, qb) = (
                    (x as i64 - reach).max(0) as usize,
                    (x as i64 + reach).min(w as i64 - 1) as usize,
                );
                let row = qy as usize * w;
                for (t, &v) in target[row + qa..=row + qb]
                    .iter_mut()
                    .zip(&b[row + qa..=row + qb])
                {
                    *t |= u8::from(v != m);
                }
            }
        }
    }
    Ok((band_in, band_out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::canny::EdgeMap;
    use crate::image::distance::distance_transform_only;

    /// The bands through two exact distance transforms (the definition).
    fn bands_by_distance_transforms(
        mask: &[u8],
        width: u32,
        height: u32,
        width_px: f32,
    ) -> (Vec<u8>, Vec<u8>) {
        let inside = EdgeMap::from_raw(width, height, mask.to_vec()).unwrap();
        let outside = EdgeMap::from_raw(
            width,
            height,
            mask.iter().map(|&m| (m == 0) as u8).collect(),
        )
        .unwrap();
        let (d_in, d_out) = (
            distance_transform_only(&inside),
            distance_transform_only(&outside),
        );
        let w2 = width_px * width_px;
        let band_in = inside
            .data
            .iter()
            .zip(&d_out.sq_dist)
            .map(|(&m, &d)| (m != 0 && d <= w2) as u8)
            .collect();
        let band_out = outside
            .data
            .iter()
            .zip(&d_in.sq_dist)
            .map(|(&m, &d)| (m != 0 && d <= w2) as u8)
            .collect();
        (band_in, band_out)
    }

    #[test]
    fn silhouette_bands_equal_the_distance_transform_definition() {
        let mut rng = crate::rng::Pcg32::new(11, 3);
        for case in 0..60 {
            let (w, h) = (5 + rng.below(40), 5 + rng.below(30));
            // Blobs: a few random discs and boxes, some touching the window's border; also empty and full.
            let mut mask = vec![0u8; (w * h) as usize];
            if case == 1 {
                mask.fill(1);
            }
            for _ in 0..(case % 5) {
                let (cx, cy, r) = (
                    rng.below(w) as i64,
                    rng.below(h) as i64,
                    1 + rng.below(8) as i64,
                );
                for y in 0..h as i64 {
                    for x in 0..w as i64 {
                        if (x - cx).pow(2) + (y - cy).pow(2) <= r * r
                            || (rng.below(50) == 0 && (x - cx).abs() < r)
                        {
                            mask[(y * w as i64 + x) as usize] = 1;
                        }
                    }
                }
            }
            for width_px in [1.0f32, 2.5, 3.0, 4.0] {
                assert_eq!(
                    silhouette_bands(&mask, w, h, width_px).unwrap(),
                    bands_by_distance_transforms(&mask, w, h, width_px),
                    "case {case}, {w}×{h}, width {width_px}"
                );
            }
        }
        assert!(silhouette_bands(&[1, 0], 3, 1, 3.0).is_err());
    }

    #[test]
    fn hand_computed_codes_on_a_3x3_patch() {
        // Centre 5; neighbours (P = 8, R = 1): p=0 right, p=2 up, p=4 left, p=6 down (row − R sin).
        // Diagonals interpolate with weights 0.29289/0.70711 towards the centre pixel.
        #[rustfmt::skip]
        let img = GrayF32::from_raw(3, 3, vec![
            9.0, 9.0, 9.0,
            1.0, 5.0, 9.0,
            1.0, 1.0, 1.0,
        ]).unwrap();
        let c = local_binary_pattern(&img, 8, 1.0, LbpMethod::Default).unwrap();
        // right 9 ≥ 5 → 1; up-right (9, 9, 5, 9 mix) → 1; up 9 → 1; up-left mix of 9, 9, 1, 5:
        // 0.29289·… let the code below decide the diagonal from its interpolation; the axes are fixed:
        let code = c.codes[4];
        assert_eq!(code & 0b0000_0101, 0b0000_0101); // p0 (right) and p2 (up) set
        assert_eq!(code & 0b0101_0000, 0); // p4 (left, 1) and p6 (down, 1) clear
        let u = local_binary_pattern(&img, 8, 1.0, LbpMethod::Uniform).unwrap();
        assert!(u.codes[4] <= 9);
    }

    #[test]
    fn flat_image_is_all_ones_uniform_and_ror_is_minimal() {
        let img = GrayF32::from_raw(5, 5, vec![7.0; 25]).unwrap();
        let u = local_binary_pattern(&img, 8, 1.0, LbpMethod::Uniform).unwrap();
        assert_eq!(u.codes[12], 8); // all neighbours equal → all bits set → P
        // Corner: outside is 0 < 7, so some bits are clear.
        assert!(u.codes[0] < 8);
        // ror of a single set bit is 1.
        let mut d = vec![0.0f32; 25];
        d[2 * 5 + 3] = 10.0; // right of centre (2, 2)
        let r = local_binary_pattern(
            &GrayF32::from_raw(5, 5, d).unwrap(),
            8,
            1.0,
            LbpMethod::RotationInvariant,
        )
        .unwrap();
        // Centre 0: every neighbour ≥ 0 → 255, rotation-invariant 255.
        assert_eq!(r.codes[12], 255);
        // Pixel (4, 2) = right of the bright one: centre 0 … left neighbour 10 → bits set everywhere.
        let d2: Vec<f32> = (0..25).map(|i| if i == 12 { 1.0 } else { 0.0 }).collect();
        let r = local_binary_pattern(
            &GrayF32::from_raw(5, 5, d2).unwrap(),
            8,
            1.0,
            LbpMethod::RotationInvariant,
        )
        .unwrap();
        assert_eq!(r.codes[12], 0); // centre 1 above all neighbours 0 → 0
    }

    #[test]
    fn histograms_and_bands() {
        let (w, h) = (10u32, 10u32);
        let mask: Vec<u8> = (0..100)
            .map(|i| ((3..7).contains(&(i % 10)) && (3..7).contains(&(i / 10))) as u8)
            .collect();
        let (inb, outb) = silhouette_bands(&mask, w, h, 1.0).unwrap();
        // Inside band: the 12 boundary pixels of the 4×4 square; outside: the 16 pixels next to its sides.
        assert_eq!(inb.iter().map(|&v| v as u32).sum::<u32>(), 12);
        assert_eq!(outb.iter().map(|&v| v as u32).sum::<u32>(), 16);
        let img =
            GrayF32::from_raw(w, h, (0..100).map(|i| (i * 37 % 11) as f32).collect()).unwrap();
        let c = local_binary_pattern(&img, 8, 1.0, LbpMethod::Uniform).unwrap();
        let hi = c.histogram(&inb).unwrap();
        assert_eq!(hi.len(), 10);
        assert!((hi.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(chi2(&hi, &hi), 0.0);
        assert!(chi2(&hi, &c.histogram(&outb).unwrap()) >= 0.0);
    }
}
