//! Colour evidence of a candidate's outline: whether the photo's colours change where the rendered
//! silhouette says the object ends. Edge coverage (the verification's main evidence) cannot tell an
//! outline laid over the object from one laid over clutter's edges; the colours on the two sides of
//! the outline can: an object's silhouette separates its own material from what lies behind it,
//! while a pose on clutter cuts across regions.
//!
//! [`outline_contrast`] measures, from the mask of a render at the pose:
//!
//! | index | meaning |
//! |---|---|
//! | 0 | χ² distance between the colour histograms (4 × 4 × 4 RGB bins) of a band inside the outline and a band outside it, [`BAND_THIN_PX`] wide |
//! | 1 | the same with bands as wide as a tenth of the mask's box diagonal (4 to 16 px) |
//! | 2 | fraction of outline pixels across which the colour changes: the photo's mean absolute channel difference between 2 px outside and 2 px inside along the mask's normal above [`STEP_THRESHOLD`] |
//!
//! (A fourth entry, the colour concentration inside the mask, helped the verification less than
//! the other three and rewards uniformly coloured objects, which the scene generator's finishes are
//! and photographed furniture need not be: not used; docs/history/RESULTS-log.md, session 9.)

use crate::render::Mask;
use image::RgbImage;

/// Length of [`outline_contrast`]'s vector.
pub const CONTRAST_DIM: usize = 3;

/// A colour step across the outline (mean absolute channel difference, 0–255) above which an outline
/// pixel counts as separating two regions.
pub const STEP_THRESHOLD: f32 = 12.0;

/// Width of the thin bands (entry 0), pixels.
pub const BAND_THIN_PX: f32 = 3.0;

/// The widest band (entry 1), pixels.
pub const WIDE_MAX_PX: f32 = 16.0;

/// Bins per channel of the colour histograms.
const BINS: usize = 4;

fn bin(p: &[u8; 3]) -> usize {
    let q = |v: u8| v as usize * BINS / 256;
    (q(p[0]) * BINS + q(p[1])) * BINS + q(p[2])
}

/// The photo's colour bin (one of the histograms' 4 × 4 × 4 cells) at every pixel, made once per
/// photo: every pose's contrast reads the same photo pixels, which [`outline_contrast`] quantised
/// anew for each pose before (session 23: 0.955× of the user time per image).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColourBins {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl ColourBins {
    /// The bins of `rgb`'s pixels.
    pub fn new(rgb: &RgbImage) -> Self {
        let (width, height) = rgb.dimensions();
        let data = rgb
            .as_raw()
            .chunks_exact(3)
            .map(|p| bin(&[p[0], p[1], p[2]]) as u8)
            .collect();
        Self {
            width,
            height,
            data,
        }
    }

    /// Whether these are the bins of a photo of `rgb`'s size (not whether of `rgb` itself).
    fn fits(&self, rgb: &RgbImage) -> bool {
        (self.width, self.height) == rgb.dimensions()
            && self.data.len() == self.width as usize * self.height as usize
    }
}

fn chi2(a: &[f32], b: &[f32]) -> f64 {
    let (sa, sb) = (
        a.iter().sum::<f32>().max(1.0),
        b.iter().sum::<f32>().max(1.0),
    );
    a.iter()
        .zip(b)
        .map(|(&x, &y)| {
            let (x, y) = (x / sa, y / sb);
            if x + y > 0.0 {
                ((x - y) * (x - y) / (x + y)) as f64
            } else {
                0.0
            }
        })
        .sum::<f64>()
        * 0.5
}

/// The colour evidence (module docs) of a mask `mask` whose pixel (0, 0) is the photo's pixel
/// `origin`; zeros when the mask is empty or lies outside the photo. `bins` are the photo `rgb`'s
/// ([`ColourBins::new`]; bins of another size are made anew from `rgb`, while those of another
/// photo of the same size would be read as they are: the caller keeps the two together).
///
/// The bands come from one distance transform of the outline (the mask's pixels with a 4-neighbour
/// outside it and the outside pixels with one inside): a pixel lies in a band of width r when its
/// distance to the outline is below r. The transform is the two-pass 3-4 chamfer (Borgefors 1986),
/// within 8 % of the Euclidean distance, capped just above the widest band: hand-written because
/// only distances up to 16 px matter and the screening measures 384 poses per photo, where an
/// exact transform ([`crate::image::distance::distance_transform`]) and per-pixel bounds checks
/// made this cost more than the render it reads (6 ms against 1–3 ms on a 400-px window).
///
/// Only pixels within [`WIDE_MAX_PX`] + 1 of the outline count, and the outline lies within a pixel
/// of the mask's box, so the window is first cut to that box grown by [`CROP_MARGIN_PX`]: a 3-4
/// chamfer distance is at least three times the chessboard distance, so every pixel cut away lies
/// at or beyond the cap, and a shortest chamfer path runs inside the rectangle of its ends, so the
/// distances left are those of the whole window (the same vector; the render's window has a margin
/// of 15 % of the box, which the passes no longer visit).
pub fn outline_contrast(
    rgb: &RgbImage,
    bins: &ColourBins,
    mask: &Mask,
    origin: [u32; 2],
) -> [f64; CONTRAST_DIM] {
    let (w, h) = (mask.width, mask.height);
    let Some([bx0, by0, bx1, by1]) = mask.bbox().filter(|_| mask.data.len() == (w * h) as usize)
    else {
        return [0.0; CONTRAST_DIM];
    };
    let (x0, y0) = (
        bx0.saturating_sub(CROP_MARGIN_PX),
        by0.saturating_sub(CROP_MARGIN_PX),
    );
    let (x1, y1) = ((bx1 + CROP_MARGIN_PX).min(w), (by1 + CROP_MARGIN_PX).min(h));
    if (x0, y0, x1, y1) == (0, 0, w, h) {
        return window_contrast(rgb, bins, mask, origin);
    }
    let cw = (x1 - x0) as usize;
    let mut data = Vec::with_capacity(cw * (y1 - y0) as usize);
    for y in y0..y1 {
        let row = (y * w) as usize;
        data.extend_from_slice(&mask.data[row + x0 as usize..row + x1 as usize]);
    }
    let cropped = Mask {
        width: x1 - x0,
        height: y1 - y0,
        data,
    };
    window_contrast(rgb, bins, &cropped, [origin[0] + x0, origin[1] + y0])
}

/// How far beyond the mask's box [`outline_contrast`] looks, pixels: past the widest band and the
/// outline's one pixel outside the mask.
pub const CROP_MARGIN_PX: u32 = WIDE_MAX_PX as u32 + 3;

/// [`outline_contrast`] over the whole window of `mask`.
fn window_contrast(
    rgb: &RgbImage,
    bins: &ColourBins,
    mask: &Mask,
    origin: [u32; 2],
) -> [f64; CONTRAST_DIM] {
    let mut out = [0.0; CONTRAST_DIM];
    let (w, h) = (mask.width as usize, mask.height as usize);
    if w == 0 || h == 0 || mask.data.len() != w * h || mask.area() == 0 {
        return out;
    }
    let own;
    let bins = if bins.fits(rgb) {
        bins
    } else {
        own = ColourBins::new(rgb);
        &own
    };
    let (pw, ph) = rgb.dimensions();
    let (ox, oy) = (origin[0] as usize, origin[1] as usize);
    // The part of the window inside the photo.
    let (x_end, y_end) = (
        w.min((pw as usize).saturating_sub(ox)),
        h.min((ph as usize).saturating_sub(oy)),
    );
    if x_end == 0 || y_end == 0 {
        return out;
    }
    let m = &mask.data;
    let bin_at = |x: usize, y: usize| usize::from(bins.data[(y + oy) * pw as usize + x + ox]);

    // Chamfer distances to the outline, in thirds of a pixel.
    let wide = {
        let diag = mask.bbox().map_or(0.0, |b| {
            (((b[2] - b[0]) as f32).powi(2) + ((b[3] - b[1]) as f32).powi(2)).sqrt()
        });
        (0.1 * diag).clamp(4.0, WIDE_MAX_PX)
    };
    const CAP: u16 = 3 * (WIDE_MAX_PX as u16 + 1);
    let d = chamfer_to_outline(m, w, h, CAP);
    // The padded buffer's row stride; window pixel (x, y) is d[(y + 1) · stride + x + 1].
    let stride = w + 2;

    let (thin, wide3) = ((3.0 * BAND_THIN_PX) as u16, 3.0 * wide);
    const NB: usize = BINS * BINS * BINS;
    let (mut thin_in, mut thin_out, mut wide_in, mut wide_out) =
        ([0.0f32; NB], [0.0f32; NB], [0.0f32; NB], [0.0f32; NB]);
    let (mut outline, mut steps) = (0usize, 0usize);
    let inside = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && m[y as usize * w + x as usize] != 0
    };
    for y in 0..y_end {
        for x in 0..x_end {
            let i = y * w + x;
            let di = d[(y + 1) * stride + x + 1];
            if di >= CAP {
                continue;
            }
            let inner = m[i] != 0;
            let b = bin_at(x, y);
            if di < thin {
                if inner {
                    thin_in[b] += 1.0
                } else {
                    thin_out[b] += 1.0
                }
            }
            if (di as f32) < wide3 {
                if inner {
                    wide_in[b] += 1.0
                } else {
                    wide_out[b] += 1.0
                }
            }
            if !inner || di > 0 {
                continue;
            }
            // An outline pixel of the mask: the colour step along the mask's normal (its Sobel
            // gradient, pointing into the mask).
            let (xi, yi) = (x as i64, y as i64);
            let s = |dx: i64, dy: i64| f32::from(u8::from(inside(xi + dx, yi + dy)));
            let gx = (s(1, -1) + 2.0 * s(1, 0) + s(1, 1)) - (s(-1, -1) + 2.0 * s(-1, 0) + s(-1, 1));
            let gy = (s(-1, 1) + 2.0 * s(0, 1) + s(1, 1)) - (s(-1, -1) + 2.0 * s(0, -1) + s(1, -1));
            let norm = (gx * gx + gy * gy).sqrt();
            if norm < 1e-3 {
                continue;
            }
            let (nx, ny) = (gx / norm, gy / norm);
            let at = |t: f32| {
                let (px, py) = (
                    xi + (t * nx).round() as i64 + ox as i64,
                    yi + (t * ny).round() as i64 + oy as i64,
                );
                (px >= 0 && py >= 0 && (px as u32) < pw && (py as u32) < ph)
                    .then(|| rgb.get_pixel(px as u32, py as u32).0)
            };
            let (Some(a), Some(c)) = (at(2.0), at(-2.0)) else {
                continue;
            };
            outline += 1;
            let step = (0..3)
                .map(|k| (a[k] as f32 - c[k] as f32).abs())
                .sum::<f32>()
                / 3.0;
            if step > STEP_THRESHOLD {
                steps += 1;
            }
        }
    }
    out[0] = chi2(&thin_in, &thin_out);
    out[1] = chi2(&wide_in, &wide_out);
    out[2] = if outline > 0 {
        steps as f64 / outline as f64
    } else {
        0.0
    };
    out
}

/// The 3-4 chamfer distance (thirds of a pixel, capped at `cap`) from each pixel of the `w` × `h`
/// mask `m` to its outline (the pixels with a 4-neighbour of the other value inside the window), in
/// a buffer padded by one pixel of `cap` on every side (stride `w + 2`): the padding stands for
/// the neighbours outside the window, which no pass may use, so the passes need no bounds tests.
fn chamfer_to_outline(m: &[u8], w: usize, h: usize, cap: u16) -> Vec<u16> {
    let stride = w + 2;
    let mut d = vec![cap; stride * (h + 2)];
    // The outline: a pixel whose value differs from a 4-neighbour's. A neighbour outside the window
    // is read as the pixel itself (never different), so the test is branch-free.
    for y in 0..h {
        let row = &m[y * w..(y + 1) * w];
        let above = if y > 0 { &m[(y - 1) * w..y * w] } else { row };
        let below = if y + 1 < h {
            &m[(y + 1) * w..(y + 2) * w]
        } else {
            row
        };
        let out = &mut d[(y + 1) * stride + 1..(y + 1) * stride + 1 + w];
        for (x, o) in out.iter_mut().enumerate() {
            let v = row[x] != 0;
            let (l, r) = (row[x.saturating_sub(1)] != 0, row[(x + 1).min(w - 1)] != 0);
            let differs = (l != v) | (r != v) | ((above[x] != 0) != v) | ((below[x] != 0) != v);
            *o = if differs { 0 } else { *o };
        }
    }
    // Each pass takes a row's terms from the row before it (final already) in one loop without a
    // carried dependency, which vectorises, then runs the row's own chain as a running minimum:
    // the same minima as one loop over the five terms (the chain reads its left or right
    // neighbour after that neighbour's own minimum, as the single loop did).
    for y in 1..=h {
        let (before, rest) = d.split_at_mut(y * stride);
        let above = &before[(y - 1) * stride..y * stride];
        let row = &mut rest[..stride];
        for ((r, a), (al, ar)) in row[1..=w]
            .iter_mut()
            .zip(&above[1..=w])
            .zip(above[..w].iter().zip(&above[2..=w + 1]))
        {
            *r = (*r).min(a + 3).min(al + 4).min(ar + 4);
        }
        // The chain r[x] = min(t[x], r[x - 1] + 3, cap) unrolled: min(cap, min over j ≤ x of
        // t[j] + 3 (x − j)), a running minimum of t[j] − 3 j (one operation carried, not three).
        let mut m = i32::MAX / 2;
        for (x, r) in row[1..=w].iter_mut().enumerate() {
            let x = 3 * x as i32;
            m = m.min(i32::from(*r) - x);
            *r = (m + x).min(i32::from(cap)) as u16;
        }
    }
    for y in (1..=h).rev() {
        let (upto, after) = d.split_at_mut((y + 1) * stride);
        let row = &mut upto[y * stride..];
        let below = &after[..stride];
        for ((r, b), (bl, br)) in row[1..=w]
            .iter_mut()
            .zip(&below[1..=w])
            .zip(below[..w].iter().zip(&below[2..=w + 1]))
        {
            *r = (*r).min(b + 3).min(br + 4).min(bl + 4);
        }
        // As above, from the right: a running minimum of t[j] + 3 j.
        let mut m = i32::MAX / 2;
        for (x, r) in row[1..=w].iter_mut().enumerate().rev() {
            let x = 3 * x as i32;
            m = m.min(i32::from(*r) + x);
            *r = (m - x).min(i32::from(cap)) as u16;
        }
    }
    d
}

/// [`outline_contrast`] of `candidate` over its window ([`super::features::window`]): from
/// `renderer`'s last render when that was made at the candidate's camera over the same window (the
/// screening measures a pose's coverage from such a render just before), else from a new render;
/// zeros when nothing renders.
pub fn pose_contrast(
    renderer: &mut crate::render::Renderer,
    mesh: &crate::model::mesh::Mesh,
    rgb: &RgbImage,
    bins: &ColourBins,
    candidate: &super::Proposal,
) -> [f64; CONTRAST_DIM] {
    let (w, h) = rgb.dimensions();
    let (Some(roi), Ok(cam)) = (
        super::features::window(mesh, candidate, w, h),
        candidate.camera(w, h),
    ) else {
        return [0.0; CONTRAST_DIM];
    };
    let last = renderer.last();
    let render = if last.camera == cam
        && last.origin == [roi[0], roi[1]]
        && last.width == roi[2] - roi[0]
        && last.height == roi[3] - roi[1]
    {
        last
    } else {
        renderer.render_with(mesh, &cam, &super::window_render(roi))
    };
    outline_contrast(rgb, bins, &render.mask(), render.origin)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A photo with colour blocks and noise, and masks of several blobs in windows much larger than
    /// they are, some touching the window's or the photo's edges: the cut window gives the same
    /// vector as the whole one.
    #[test]
    fn cutting_the_window_to_the_mask_changes_nothing() {
        let mut rng = crate::rng::Pcg32::new(12345, 1);
        let mut next = move || rng.next_u32();
        let photo = RgbImage::from_fn(300, 220, |x, y| {
            image::Rgb([
                (x * 7 % 256) as u8,
                ((x / 40 + y / 30) * 60 % 256) as u8,
                (y * 3 % 256) as u8,
            ])
        });
        // The photo's bins, and another photo's (which the contrast replaces with the right ones).
        let (bins, other) = (
            ColourBins::new(&photo),
            ColourBins::new(&RgbImage::new(3, 2)),
        );
        let mut checked = 0;
        for case in 0..40 {
            let (w, h) = (60 + next() % 200, 50 + next() % 150);
            let mut data = vec![0u8; (w * h) as usize];
            for _ in 0..1 + next() % 3 {
                let (cx, cy) = (next() % w, next() % h);
                let (rx, ry) = (2 + next() % (w / 3), 2 + next() % (h / 3));
                for y in 0..h {
                    for x in 0..w {
                        let (dx, dy) = (x as f64 - cx as f64, y as f64 - cy as f64);
                        if (dx / rx as f64).powi(2) + (dy / ry as f64).powi(2) <= 1.0 {
                            data[(y * w + x) as usize] = 1;
                        }
                    }
                }
            }
            let mask = Mask {
                width: w,
                height: h,
                data,
            };
            let origin = if case % 5 == 0 {
                [280, 200]
            } else {
                [next() % 80, next() % 60]
            };
            let whole = window_contrast(&photo, &bins, &mask, origin);
            assert_eq!(
                outline_contrast(&photo, &bins, &mask, origin),
                whole,
                "case {case}"
            );
            assert_eq!(
                outline_contrast(&photo, &other, &mask, origin),
                whole,
                "case {case}, another photo's bins"
            );
            checked += usize::from(whole.iter().any(|&v| v > 0.0));
        }
        assert!(checked > 30, "only {checked} masks had any contrast");
    }

    /// The passes split into a row's terms from its neighbour row and its own chain give the
    /// distances of the single loop over all five terms from seeds found pixel by pixel, on random
    /// blobs and noise.
    #[test]
    fn the_split_chamfer_passes_match_the_single_loop() {
        fn single_loop(m: &[u8], w: usize, h: usize, cap: u16) -> Vec<u16> {
            let stride = w + 2;
            // The seeds: pixels with a 4-neighbour of the other value inside the window.
            let mut d = vec![cap; stride * (h + 2)];
            let at = |x: i64, y: i64| {
                (x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h)
                    .then(|| m[y as usize * w + x as usize] != 0)
            };
            for y in 0..h as i64 {
                for x in 0..w as i64 {
                    let v = at(x, y);
                    if [(-1, 0), (1, 0), (0, -1), (0, 1)]
                        .iter()
                        .any(|&(dx, dy)| at(x + dx, y + dy).is_some_and(|q| Some(q) != v))
                    {
                        d[(y as usize + 1) * stride + x as usize + 1] = 0;
                    }
                }
            }
            // Then the passes as one loop.
            for y in 1..=h {
                for x in 1..=w {
                    let i = y * stride + x;
                    let v = d[i]
                        .min(d[i - 1] + 3)
                        .min(d[i - stride] + 3)
                        .min(d[i - stride - 1] + 4)
                        .min(d[i - stride + 1] + 4);
                    d[i] = v.min(cap);
                }
            }
            for y in (1..=h).rev() {
                for x in (1..=w).rev() {
                    let i = y * stride + x;
                    let v = d[i]
                        .min(d[i + 1] + 3)
                        .min(d[i + stride] + 3)
                        .min(d[i + stride + 1] + 4)
                        .min(d[i + stride - 1] + 4);
                    d[i] = v.min(cap);
                }
            }
            d
        }
        let mut rng = crate::rng::Pcg32::new(987, 1);
        let mut next = move || rng.next_u32() as usize;
        for case in 0..40 {
            let (w, h) = (1 + next() % 90, 1 + next() % 70);
            let m: Vec<u8> = if case % 2 == 0 {
                (0..w * h).map(|_| u8::from(next() % 7 == 0)).collect()
            } else {
                let (cx, cy, r) = (next() % w, next() % h, 1 + next() % 30);
                (0..w * h)
                    .map(|i| {
                        let (x, y) = ((i % w) as i64 - cx as i64, (i / w) as i64 - cy as i64);
                        u8::from(x * x + y * y <= (r * r) as i64)
                    })
                    .collect()
            };
            let cap = 3 * (WIDE_MAX_PX as u16 + 1);
            assert_eq!(
                chamfer_to_outline(&m, w, h, cap),
                single_loop(&m, w, h, cap),
                "case {case} ({w} x {h})"
            );
        }
    }
}
