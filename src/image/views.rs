//! Pictures of the photo's features for the page's stage views: the HOG of the edge map as
//! orientation glyphs (after Dalal and Triggs' figures and Felzenszwalb's `visualizeHOG`), the
//! distance transform as a heat map, the superpixel boundaries, the Hough lines as segments on
//! the edge map and the LBP codes as a colour map; and a linear filter over HOG cells (an LDA
//! template) as glyphs of its positive weights. Each is one pass over its feature (a few
//! milliseconds at 640 × 480); RGBA8 bytes are row-major, the photo's pictures at the size of the
//! working photo.

use super::canny::EdgeMap;
use super::distance::DistanceMap;
use super::gradient::UNIT_20DEG;
use super::gray::FeatureError;
use super::hog::{HOG_DIMS, HogMap};
use super::hough::{HoughParams, hough_lines, line_segments};
use super::lbp::{LbpCodes, LbpMethod};
use super::superpixels::Superpixels;

/// Glyphs of a HOG map over a black `width × height` image: per cell, a stroke through the cell's
/// centre along the edge direction of each of the 9 contrast-insensitive orientations (features
/// 18–26, perpendicular to their gradient direction), as bright as the feature over the map's
/// largest one. Opaque.
pub fn hog_glyphs_rgba(map: &HogMap, width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let mut lum = vec![0u8; w * h];
    let max = map
        .data
        .chunks_exact(HOG_DIMS)
        .flat_map(|c| c[18..27].iter().copied())
        .fold(0.0f32, f32::max);
    if max > 0.0 {
        let s = map.sbin as f32;
        for cy in 0..map.cells_y {
            for cx in 0..map.cells_x {
                let Some(cell) = map.cell(cx, cy) else {
                    continue;
                };
                let (x0, y0) = map.cell_origin_px(cx, cy);
                let mut bins = [0.0f32; 9];
                bins.copy_from_slice(&cell[18..27]);
                draw_glyph(
                    &mut lum,
                    w,
                    h,
                    (x0 as f32 + 0.5 * s, y0 as f32 + 0.5 * s),
                    s,
                    &bins,
                    max,
                );
            }
        }
    }
    lum.iter().flat_map(|&l| [l, l, l, 255]).collect()
}

/// One cell's glyph into the luminance image `lum` (`w × h`): for each orientation `o` of
/// [`UNIT_20DEG`], a stroke of length `side` through `centre` along the edge direction
/// (perpendicular to the gradient), as bright as `bins[o] / max`; a pixel keeps the brightest stroke.
fn draw_glyph(
    lum: &mut [u8],
    w: usize,
    h: usize,
    centre: (f32, f32),
    side: f32,
    bins: &[f32; 9],
    max: f32,
) {
    let (mx, my) = centre;
    for (o, &(u, v)) in UNIT_20DEG.iter().enumerate() {
        let value = (255.0 * bins[o] / max).clamp(0.0, 255.0) as u8;
        if value < 8 {
            continue;
        }
        // The edge runs perpendicular to the gradient (u, v).
        let (dx, dy) = (-v, u);
        let steps = side as i32;
        for k in -steps / 2..=steps / 2 {
            let t = k as f32 * 0.5 * side / (steps as f32 / 2.0).max(1.0);
            let (x, y) = ((mx + t * dx).floor(), (my + t * dy).floor());
            if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
                let p = &mut lum[y as usize * w + x as usize];
                *p = (*p).max(value);
            }
        }
    }
}

/// Glyphs of a linear filter over `cells × cells` HOG cells (an LDA template's weights, 31 per
/// cell in the [`HogMap`] layout), `cell_px` pixels per cell: per cell, the 9 orientations'
/// positive weights folded as Felzenszwalb's `foldHOG.m` does (voc-release: contrast-sensitive
/// bins `o` and `o + 9` and contrast-insensitive bin `o`, each `max(w, 0)`, summed), drawn as
/// [`hog_glyphs_rgba`] draws a HOG cell, as bright as `(f − m) / (max − m)` for a folded weight `f`,
/// `m` the median and `max` the largest of the filter's folded weights. An LDA template spreads
/// some positive weight over nearly every bin (Σ⁻¹ decorrelates them); drawn as it is, that
/// baseline buried the strokes that matter under a star in every cell (and drawing `f / max` left
/// all but a few strokes near black), so the picture shows what the template rewards more than a
/// typical orientation: bright strokes are the edges it looks for. Opaque, `(cells·cell_px)²`
/// pixels; all black for weights of the wrong length or with no positive weight.
pub fn filter_glyphs_rgba(weights: &[f32], cells: u32, cell_px: u32) -> Vec<u8> {
    let side = (cells * cell_px) as usize;
    let mut lum = vec![0u8; side * side];
    let n = (cells * cells) as usize;
    if weights.len() == n * HOG_DIMS {
        let folded: Vec<[f32; 9]> = weights
            .chunks_exact(HOG_DIMS)
            .map(|c| {
                std::array::from_fn(|o| c[o].max(0.0) + c[o + 9].max(0.0) + c[18 + o].max(0.0))
            })
            .collect();
        let mut sorted: Vec<f32> = folded.iter().flatten().copied().collect();
        sorted.sort_by(f32::total_cmp);
        let (median, max) = (sorted[sorted.len() / 2], sorted[sorted.len() - 1]);
        if max > median {
            let s = cell_px as f32;
            for (i, bins) in folded.iter().enumerate() {
                let (cx, cy) = ((i % cells as usize) as f32, (i / cells as usize) as f32);
                let shown = bins.map(|b| (b - median).max(0.0));
                draw_glyph(
                    &mut lum,
                    side,
                    side,
                    ((cx + 0.5) * s, (cy + 0.5) * s),
                    s,
                    &shown,
                    max - median,
                );
            }
        }
    }
    lum.iter().flat_map(|&l| [l, l, l, 255]).collect()
}

/// The colour of uniform LBP code `code` of `p` neighbours ([`LbpMethod::Uniform`]): the codes
/// `0..=p` (how many of the `p` neighbours on the circle are at least as bright as the centre,
/// those forming one arc) on a hue ramp from red (0: every neighbour darker, a bright spot)
/// through yellow (a bright corner or line end), green (`p/2`: half the circle brighter, an edge)
/// and blue (a dark corner) to violet (`p`: no neighbour darker, a dark spot or a flat patch); the
/// non-uniform code `p + 1` (the circle crosses the centre's brightness more than twice: texture,
/// noise) mid grey.
pub fn lbp_colour(code: u16, p: u32) -> [u8; 3] {
    if u32::from(code) > p || p == 0 {
        return [128, 128, 128];
    }
    hsv_rgb(270.0 * f32::from(code) / p as f32, 0.85, 0.95)
}

/// RGB of hue `h` degrees, saturation `s` and value `v` (both 0–1).
fn hsv_rgb(h: f32, s: f32, v: f32) -> [u8; 3] {
    let c = v * s;
    let hp = (h / 60.0).rem_euclid(6.0);
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let byte = |t: f32| (255.0 * (t + m)).round().clamp(0.0, 255.0) as u8;
    [byte(r), byte(g), byte(b)]
}

/// The photo's LBP codes as a colour map ([`lbp_colour`] per pixel): a student sees where the
/// texture term f_texture finds edges (green), corners (yellow, blue), spots and flat patches (red,
/// violet) and noisy texture (grey). Codes of another method than [`LbpMethod::Uniform`] are all
/// drawn grey. Opaque.
pub fn lbp_rgba(codes: &LbpCodes) -> Vec<u8> {
    let uniform = codes.method == LbpMethod::Uniform;
    codes
        .codes
        .iter()
        .flat_map(|&c| {
            let [r, g, b] = if uniform {
                lbp_colour(c, codes.p)
            } else {
                [128, 128, 128]
            };
            [r, g, b, 255]
        })
        .collect()
}

/// The distance transform as a heat map: black on an edge pixel, through red and orange to pale
/// yellow at `cap_px` pixels and beyond (brightness rises with the distance). Opaque.
pub fn distance_rgba(map: &DistanceMap, cap_px: f32) -> Vec<u8> {
    let cap = cap_px.max(1.0);
    map.sq_dist
        .iter()
        .flat_map(|&d2| {
            let t = (d2.sqrt() / cap).clamp(0.0, 1.0);
            let t = if t.is_nan() { 1.0 } else { t };
            // A ramp with each channel non-decreasing in t: red first, then green, then blue.
            let r = (255.0 * (3.0 * t).min(1.0)) as u8;
            let g = (255.0 * (1.5 * t - 0.5).clamp(0.0, 1.0)) as u8;
            let b = (200.0 * (3.0 * t - 2.0).clamp(0.0, 1.0)) as u8;
            [r, g, b, 255]
        })
        .collect()
}

/// The boundaries of the superpixels: a pixel whose label differs from its right or lower
/// neighbour's gets `colour`, every other pixel is transparent.
pub fn superpixel_boundaries_rgba(sp: &Superpixels, colour: [u8; 4]) -> Vec<u8> {
    let (w, h) = (sp.width as usize, sp.height as usize);
    let mut out = vec![0u8; 4 * w * h];
    for y in 0..h {
        for x in 0..w {
            let l = sp.labels[y * w + x];
            let right = x + 1 < w && sp.labels[y * w + x + 1] != l;
            let down = y + 1 < h && sp.labels[(y + 1) * w + x] != l;
            if right || down {
                out[4 * (y * w + x)..4 * (y * w + x) + 4].copy_from_slice(&colour);
            }
        }
    }
    out
}

/// Shortest Hough segment drawn, pixels.
pub const MIN_SEGMENT_PX: f64 = 20.0;
/// Largest gap bridged along a Hough line, pixels.
pub const MAX_GAP_PX: f64 = 3.0;

/// The Hough lines of `edges` ([`HoughParams::default`], strongest first) cut into their runs of
/// edge pixels ([`line_segments`], at least [`MIN_SEGMENT_PX`] long across gaps of at most
/// [`MAX_GAP_PX`]), as `[x0, y0, x1, y1, ...]` in pixels.
pub fn hough_segments(edges: &EdgeMap) -> Result<Vec<f32>, FeatureError> {
    let lines = hough_lines(edges, &HoughParams::default())?;
    Ok(lines
        .iter()
        .flat_map(|l| line_segments(edges, l, MIN_SEGMENT_PX, MAX_GAP_PX))
        .flat_map(|s| [s.p0.0 as f32, s.p0.1 as f32, s.p1.0 as f32, s.p1.1 as f32])
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heat_map_is_dark_on_edges_and_bright_far_away() {
        let mut data = vec![0u8; 40 * 10];
        data[5 * 40 + 2] = 1;
        let edges = EdgeMap::from_raw(40, 10, data).unwrap();
        let rgba = distance_rgba(&crate::image::distance::distance_transform(&edges), 20.0);
        let lum = |i: usize| rgba[4 * i] as u32 + rgba[4 * i + 1] as u32 + rgba[4 * i + 2] as u32;
        assert_eq!(lum(5 * 40 + 2), 0);
        assert!(lum(5 * 40 + 39) > 500);
        assert!((3..39).all(|x| lum(5 * 40 + x) >= lum(5 * 40 + x - 1)));
    }

    #[test]
    fn lbp_colours_tell_every_uniform_code_apart_and_grey_the_rest() {
        let colours: Vec<[u8; 3]> = (0..=9).map(|c| lbp_colour(c, 8)).collect();
        for (i, a) in colours.iter().enumerate() {
            assert!(
                colours[i + 1..].iter().all(|b| b != a),
                "code {i}: {colours:?}"
            );
        }
        assert_eq!(colours[9], [128, 128, 128]);
        let [r, g, b] = colours[0];
        assert!(
            r > 200 && g < 60 && b < 60,
            "code 0 is red: {:?}",
            colours[0]
        );
        let [r, g, b] = colours[4];
        assert!(
            g > 200 && r < 100 && b < 160,
            "code 4 (an edge) is green: {:?}",
            colours[4]
        );
        let codes = LbpCodes {
            width: 2,
            height: 1,
            p: 8,
            method: LbpMethod::Uniform,
            codes: vec![4, 9],
        };
        assert_eq!(
            lbp_rgba(&codes),
            [
                colours[4][0],
                colours[4][1],
                colours[4][2],
                255,
                128,
                128,
                128,
                255
            ]
        );
    }

    #[test]
    fn filter_glyphs_draw_the_rewarded_orientation_only() {
        // One cell rewarding horizontal gradients (a vertical edge), penalising vertical ones.
        let mut w = vec![0.0f32; HOG_DIMS];
        w[18] = 1.0;
        w[18 + 4] = -2.0;
        w[4] = -2.0;
        let rgba = filter_glyphs_rgba(&w, 1, 16);
        assert_eq!(rgba.len(), 4 * 16 * 16);
        let lit: Vec<(usize, usize)> = (0..256)
            .filter(|&i| rgba[4 * i] > 0)
            .map(|i| (i % 16, i / 16))
            .collect();
        assert!(
            lit.len() >= 12 && lit.iter().all(|&(x, _)| x == 8),
            "{lit:?}"
        );
        assert!(
            filter_glyphs_rgba(&[0.5; 3], 1, 16)
                .iter()
                .step_by(4)
                .all(|&l| l == 0)
        );
    }

    #[test]
    fn boundaries_lie_between_labels() {
        let sp = Superpixels {
            width: 4,
            height: 2,
            labels: vec![0, 0, 1, 1, 0, 0, 1, 1],
            count: 2,
            sizes: vec![4, 4],
        };
        let rgba = superpixel_boundaries_rgba(&sp, [255, 0, 0, 255]);
        let marked: Vec<usize> = (0..8).filter(|&i| rgba[4 * i + 3] == 255).collect();
        assert_eq!(marked, vec![1, 5]);
    }
}
