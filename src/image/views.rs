//! Pictures of the photo's features for the page's stage views: the HOG of the edge map as
//! orientation glyphs (after Dalal and Triggs' figures and Felzenszwalb's `visualizeHOG`), the
//! distance transform as a heat map, the superpixel boundaries and the Hough lines as segments on
//! the edge map. Each is one pass over its feature (a few milliseconds at 640 × 480); RGBA8 bytes
//! are row-major, the size of the working photo.

use super::canny::EdgeMap;
use super::distance::DistanceMap;
use super::gradient::UNIT_20DEG;
use super::gray::FeatureError;
use super::hog::{HOG_DIMS, HogMap};
use super::hough::{HoughParams, hough_lines, line_segments};
use super::superpixels::Superpixels;

/// Glyphs of a HOG map over a black `width × height` image: per cell, a stroke through the cell's
/// centre along the edge direction of each of the 9 contrast-insensitive orientations (features
/// 18–26, perpendicular to their gradient direction), as bright as the feature over the map's
/// largest one. Opaque.
pub fn hog_glyphs_rgba(map: &HogMap, width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let mut lum = vec![0u8; w * h];
    let max = map.data.chunks_exact(HOG_DIMS).flat_map(|c| c[18..27].iter().copied()).fold(0.0f32, f32::max);
    if max > 0.0 {
        let s = map.sbin as f32;
        for cy in 0..map.cells_y {
            for cx in 0..map.cells_x {
                let Some(cell) = map.cell(cx, cy) else { continue };
                let (x0, y0) = map.cell_origin_px(cx, cy);
                let (mx, my) = (x0 as f32 + 0.5 * s, y0 as f32 + 0.5 * s);
                for (o, &(u, v)) in UNIT_20DEG.iter().enumerate() {
                    let value = (255.0 * cell[18 + o] / max).clamp(0.0, 255.0) as u8;
                    if value < 8 {
                        continue;
                    }
                    // The edge runs perpendicular to the gradient (u, v).
                    let (dx, dy) = (-v, u);
                    let steps = s as i32;
                    for k in -steps / 2..=steps / 2 {
                        let t = k as f32 * 0.5 * s / (steps as f32 / 2.0).max(1.0);
                        let (x, y) = ((mx + t * dx).floor(), (my + t * dy).floor());
                        if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
                            let p = &mut lum[y as usize * w + x as usize];
                            *p = (*p).max(value);
                        }
                    }
                }
            }
        }
    }
    lum.iter().flat_map(|&l| [l, l, l, 255]).collect()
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
    fn boundaries_lie_between_labels() {
        let sp = Superpixels { width: 4, height: 2, labels: vec![0, 0, 1, 1, 0, 0, 1, 1], count: 2, sizes: vec![4, 4] };
        let rgba = superpixel_boundaries_rgba(&sp, [255, 0, 0, 255]);
        let marked: Vec<usize> = (0..8).filter(|&i| rgba[4 * i + 3] == 255).collect();
        assert_eq!(marked, vec![1, 5]);
    }
}
