//! The exact Euclidean distance transform of an edge map, with each pixel's nearest edge pixel, and
//! the truncated chamfer look-ups of Eq. 8.
//!
//! Algorithm: P. Felzenszwalb and D. Huttenlocher, "Distance Transforms of Sampled Functions",
//! Theory of Computing 8 (2012) — the 1-D squared-distance transform as the lower envelope of
//! parabolas, run down every column and then along every row. Each pass also records the argmin, so
//! the nearest edge pixel comes for free. Squared distances between integer pixel positions are
//! integers below 2²⁴ for images up to 2896 px a side, so they are exact in `f32`; the envelope's
//! intersections are computed in `f64`.
//!
//! Hand-written rather than `imageproc::distance_transform::euclidean_squared_distance_transform`
//! (the same algorithm) because that one returns no nearest-pixel coordinates, and the chamfer terms
//! and the page's nearest-edge display need them.

use super::canny::EdgeMap;

/// The truncation radii τ of Eq. 8's four chamfer features, in pixels (the last is ∞).
pub const CHAMFER_TAUS: [f32; 4] = [10.0, 25.0, 50.0, f32::INFINITY];

/// A distance map: for every pixel, the squared Euclidean distance in pixels to the nearest edge
/// pixel (between pixel centres) and that pixel's index `y * width + x`.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Squared distance per pixel (`f32::INFINITY` everywhere when the map has no edge).
    pub sq_dist: Vec<f32>,
    /// Index `y * width + x` of the nearest edge pixel (`u32::MAX` when there is none).
    pub nearest: Vec<u32>,
}

impl DistanceMap {
    /// Distance in pixels at `(x, y)` (∞ outside the image or when there is no edge).
    #[inline]
    pub fn dist(&self, x: u32, y: u32) -> f32 {
        if x >= self.width || y >= self.height {
            return f32::INFINITY;
        }
        self.sq_dist
            .get(y as usize * self.width as usize + x as usize)
            .map_or(f32::INFINITY, |d| d.sqrt())
    }

    /// The nearest edge pixel `(x, y)` to `(x, y)`, or `None` outside the image or without edges.
    pub fn nearest_edge(&self, x: u32, y: u32) -> Option<(u32, u32)> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let n = *self
            .nearest
            .get(y as usize * self.width as usize + x as usize)?;
        (n != u32::MAX).then(|| (n % self.width, n / self.width))
    }

    /// Distances in pixels (square roots of [`Self::sq_dist`]).
    pub fn distances(&self) -> Vec<f32> {
        self.sq_dist.iter().map(|d| d.sqrt()).collect()
    }

    /// `1/|P| Σ_{p∈P} min(d(p), τ)`: the mean truncated distance of the points `P` to this map's
    /// edges (one directed term of Eq. 8). Points outside the image count as τ. 0 for no points.
    pub fn truncated_mean(&self, points: &[(u32, u32)], tau: f32) -> f32 {
        if points.is_empty() {
            return 0.0;
        }
        let s: f64 = points
            .iter()
            .map(|&(x, y)| self.dist(x, y).min(tau) as f64)
            .sum();
        (s / points.len() as f64) as f32
    }
}

/// The exact Euclidean distance transform of `edges` (distance from each pixel to its nearest edge
/// pixel), as `cv2.distanceTransform(non_edges, DIST_L2, DIST_MASK_PRECISE)`.
pub fn distance_transform(edges: &EdgeMap) -> DistanceMap {
    transform(edges, true)
}

/// [`distance_transform`] without the nearest edge pixels ([`DistanceMap::nearest`] empty, so
/// [`DistanceMap::nearest_edge`] is `None`): the same distances for a third less work, for the
/// transforms made per candidate (the chamfer terms, the silhouette bands) that read only them.
pub fn distance_transform_only(edges: &EdgeMap) -> DistanceMap {
    transform(edges, false)
}

/// [`distance_transform_only`] where the squared distance is below `max_sq`; elsewhere a squared
/// distance of at least `max_sq` (often infinite). Column distances of `max_sq` or more cannot
/// make a squared distance below it, so they are left out of the rows' envelopes, and rows with
/// none left are skipped: for the consumers that truncate (`min(d, τ)` with τ² below `max_sq`) the
/// same values for less work.
pub fn distance_transform_below(edges: &EdgeMap, max_sq: f32) -> DistanceMap {
    transform_impl(edges, false, max_sq)
}

fn transform(edges: &EdgeMap, with_nearest: bool) -> DistanceMap {
    transform_impl(edges, with_nearest, f32::INFINITY)
}

fn transform_impl(edges: &EdgeMap, with_nearest: bool, max_sq: f32) -> DistanceMap {
    crate::work::add(crate::work::Kernel::DistanceTransforms, 1);
    let (w, h) = (edges.width as usize, edges.height as usize);
    let n = w.max(h);
    // Scratch for one 1-D transform.
    let mut f = vec![0.0f32; n];
    let mut d = vec![0.0f32; n];
    let mut arg = vec![0usize; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];

    // Pass 1: down each column, col_sq[y*w+x] = (y − y*)² and col_arg = y* for the nearest edge y*
    // in the column (the nearer one above on a tie, as the lower envelope picks). For a binary
    // input this 1-D transform is two linear sweeps over rows (Meijster et al. 2000, phase 1), not
    // an envelope: row-major, no division, a third of the transform's time.
    let mut col_sq = vec![f32::INFINITY; w * h];
    let mut col_arg = if with_nearest {
        vec![u32::MAX; w * h]
    } else {
        Vec::new()
    };
    // Downward sweep: the last edge row at or above y in each column.
    let mut last = vec![u32::MAX; w];
    for y in 0..h {
        let row = &edges.data[y * w..(y + 1) * w];
        for x in 0..w {
            if row[x] != 0 {
                last[x] = y as u32;
            }
            if last[x] != u32::MAX {
                let d = (y - last[x] as usize) as f32;
                col_sq[y * w + x] = d * d;
                if with_nearest {
                    col_arg[y * w + x] = last[x];
                }
            }
        }
    }
    // Upward sweep: the first edge row below y, taken only when strictly nearer.
    last.fill(u32::MAX);
    for y in (0..h).rev() {
        let row = &edges.data[y * w..(y + 1) * w];
        for x in 0..w {
            if row[x] != 0 {
                last[x] = y as u32;
            }
            if last[x] != u32::MAX {
                let d = (last[x] as usize - y) as f32;
                if d * d < col_sq[y * w + x] {
                    col_sq[y * w + x] = d * d;
                    if with_nearest {
                        col_arg[y * w + x] = last[x];
                    }
                }
            }
        }
    }
    // Pass 2: along each row over the column results.
    let mut sq_dist = vec![f32::INFINITY; w * h];
    let mut nearest = if with_nearest {
        vec![u32::MAX; w * h]
    } else {
        Vec::new()
    };
    for y in 0..h {
        let row = &col_sq[y * w..(y + 1) * w];
        if row.iter().all(|&v| !(v < max_sq)) {
            continue;
        }
        if max_sq.is_finite() {
            for (fx, &v) in f[..w].iter_mut().zip(row) {
                *fx = if v < max_sq { v } else { f32::INFINITY };
            }
        } else {
            f[..w].copy_from_slice(row);
        }
        lower_envelope(&f[..w], &mut d[..w], &mut arg[..w], &mut v, &mut z);
        if !with_nearest {
            sq_dist[y * w..(y + 1) * w].copy_from_slice(&d[..w]);
            continue;
        }
        for x in 0..w {
            let sx = arg[x];
            sq_dist[y * w + x] = d[x];
            nearest[y * w + x] = col_arg[y * w + sx] * w as u32 + sx as u32;
        }
    }
    DistanceMap {
        width: edges.width,
        height: edges.height,
        sq_dist,
        nearest,
    }
}

/// 1-D squared distance transform `d(p) = min_q (p − q)² + f(q)` with its argmin, over sample
/// functions whose infinite entries are skipped (at least one entry must be finite).
fn lower_envelope(f: &[f32], d: &mut [f32], arg: &mut [usize], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let mut k = 0usize;
    let mut started = false;
    for q in 0..n {
        let fq = f[q];
        if fq.is_infinite() {
            continue;
        }
        if !started {
            v[0] = q;
            z[0] = f64::NEG_INFINITY;
            z[1] = f64::INFINITY;
            started = true;
            continue;
        }
        let fq2 = fq as f64 + (q * q) as f64;
        loop {
            let p = v[k];
            let s = (fq2 - (f[p] as f64 + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
            } else if s <= z[k] {
                // k == 0 and z[0] = −∞ cannot happen; kept for clarity.
                break;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
                break;
            }
        }
    }
    let mut k = 0usize;
    for q in 0..n {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        d[q] = (dq * dq + f[p] as f64) as f32;
        arg[q] = p;
    }
}

/// The truncated symmetric chamfer distance of Eq. 8 for one τ:
/// `1/|A| Σ_{a∈A} min(d_B(a), τ) + 1/|B| Σ_{b∈B} min(d_A(b), τ)`, with `dt_a`, `dt_b` the distance
/// maps of the edge sets `a`, `b` (same image size).
pub fn symmetric_chamfer(
    a: &[(u32, u32)],
    dt_a: &DistanceMap,
    b: &[(u32, u32)],
    dt_b: &DistanceMap,
    tau: f32,
) -> f32 {
    dt_b.truncated_mean(a, tau) + dt_a.truncated_mean(b, tau)
}

/// The four chamfer features of Eq. 8, one per τ in [`CHAMFER_TAUS`].
pub fn chamfer_features(
    a: &[(u32, u32)],
    dt_a: &DistanceMap,
    b: &[(u32, u32)],
    dt_b: &DistanceMap,
) -> [f32; 4] {
    CHAMFER_TAUS.map(|t| symmetric_chamfer(a, dt_a, b, dt_b, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(edges: &EdgeMap) -> Vec<f32> {
        let pts = edges.points();
        let w = edges.width;
        (0..edges.width * edges.height)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                pts.iter()
                    .map(|&(px, py)| (px as f32 - x).powi(2) + (py as f32 - y).powi(2))
                    .fold(f32::INFINITY, f32::min)
            })
            .collect()
    }

    /// Below the bound the capped transform is the exact one; at or above it, never below the
    /// bound. On sparse maps (long empty stretches, where the cap leaves rows out) and denser ones.
    #[test]
    fn the_capped_transform_is_exact_below_its_bound() {
        let mut rng = crate::rng::Pcg32::new(9, 4);
        for (w, h, one_in) in [
            (61u32, 45u32, 400u32),
            (40, 33, 60),
            (23, 17, 7),
            (50, 3, 30),
        ] {
            let data: Vec<u8> = (0..w * h)
                .map(|_| u8::from(rng.next_u32() % one_in == 0))
                .collect();
            let e = EdgeMap::from_raw(w, h, data).unwrap();
            let exact = distance_transform_only(&e);
            for max_sq in [1.0f32, 26.0, 145.0, 1e9] {
                let capped = distance_transform_below(&e, max_sq);
                for (i, (&c, &x)) in capped.sq_dist.iter().zip(&exact.sq_dist).enumerate() {
                    if x < max_sq {
                        assert_eq!(c, x, "{w}×{h}, bound {max_sq}, pixel {i}");
                    } else {
                        assert!(c >= max_sq, "{w}×{h}, bound {max_sq}, pixel {i}: {c} < {x}");
                    }
                }
            }
            assert_eq!(
                distance_transform_below(&e, f32::INFINITY).sq_dist,
                exact.sq_dist
            );
        }
    }

    #[test]
    fn matches_brute_force_on_a_seeded_random_map() {
        let mut rng = crate::rng::Pcg32::new(7, 1);
        let (w, h) = (23u32, 17u32);
        let data: Vec<u8> = (0..w * h)
            .map(|_| (rng.next_u32() % 29 == 0) as u8)
            .collect();
        let e = EdgeMap::from_raw(w, h, data).unwrap();
        let dt = distance_transform(&e);
        assert_eq!(dt.sq_dist, brute(&e));
        let only = distance_transform_only(&e);
        assert_eq!(only.sq_dist, dt.sq_dist);
        assert_eq!(only.nearest_edge(0, 0), None);
        // The recorded nearest pixel is an edge at the recorded distance.
        for y in 0..h {
            for x in 0..w {
                let (nx, ny) = dt.nearest_edge(x, y).unwrap();
                assert!(e.is_edge(nx, ny));
                let d2 = (nx as f32 - x as f32).powi(2) + (ny as f32 - y as f32).powi(2);
                assert_eq!(d2, dt.sq_dist[(y * w + x) as usize]);
            }
        }
    }

    #[test]
    #[allow(
        clippy::identity_op,
        reason = "`1 * 5 + 3` is row 1, column 3 of a 5-wide map"
    )]
    fn single_pixel_and_empty_maps() {
        let mut data = vec![0u8; 5 * 4];
        data[1 * 5 + 3] = 1;
        let dt = distance_transform(&EdgeMap::from_raw(5, 4, data).unwrap());
        assert_eq!(dt.dist(0, 3), (9.0f32 + 4.0).sqrt());
        assert_eq!(dt.nearest_edge(0, 0), Some((3, 1)));
        let dt = distance_transform(&EdgeMap::from_raw(3, 3, vec![0; 9]).unwrap());
        assert!(dt.dist(1, 1).is_infinite());
        assert_eq!(dt.nearest_edge(1, 1), None);
        assert_eq!(dt.truncated_mean(&[(1, 1)], 10.0), 10.0);
    }

    #[test]
    fn chamfer_truncates_and_is_symmetric() {
        // A: a point at (0, 0); B: a point at (30, 0), in a 40×1 image.
        let mut a = vec![0u8; 40];
        a[0] = 1;
        let mut b = vec![0u8; 40];
        b[30] = 1;
        let (ea, eb) = (
            EdgeMap::from_raw(40, 1, a).unwrap(),
            EdgeMap::from_raw(40, 1, b).unwrap(),
        );
        let (da, db) = (distance_transform(&ea), distance_transform(&eb));
        let f = chamfer_features(&ea.points(), &da, &eb.points(), &db);
        assert_eq!(f, [20.0, 50.0, 60.0, 60.0]);
        let g = chamfer_features(&eb.points(), &db, &ea.points(), &da);
        assert_eq!(f, g);
    }
}
