//! Straight lines in an edge map by the Hough transform, in polar form (θ, ρ), with non-maximum
//! suppression, and the edge segments (end points) along each line: the image lines of Eq. 4.
//!
//! Voting follows OpenCV's `HoughLines` (standard Hough, R. Duda and P. Hart, "Use of the Hough
//! transformation to detect lines and curves in pictures", CACM 1972) step for step — the same
//! accumulator size, `f32` trig tables built by accumulating the angle in `f32`, round-half-even
//! votes, the same 4-neighbour local-maximum test and ordering — so the strongest lines match
//! `cv2.HoughLines` on the same edge map. Trig comes from `crate::geometry::det`, so native and wasm
//! vote identically. A second, optional suppression removes lines within a (Δθ, Δρ) window of a
//! stronger one. Hand-written: `imageproc::hough::detect_lines` votes in whole degrees with its own
//! rounding and suppression, and returns no segments.
//!
//! **Convention.** A line is `{ (x, y) : x·cos θ + y·sin θ = ρ }` in the image coordinates of
//! [`crate::geometry::camera`] (pixel `(i, j)` has its centre at `(i + 0.5, j + 0.5)`), θ ∈ [0, π)
//! measured from +x towards +y (down), ρ in pixels (may be negative). OpenCV votes with pixel indices,
//! so its ρ equals ours minus `0.5·(cos θ + sin θ)`.

use super::canny::EdgeMap;
use super::gray::FeatureError;
use crate::geometry::det;

/// A line `x·cos θ + y·sin θ = ρ` (module docs) and its accumulator votes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarLine {
    /// Angle of the normal in radians, in [0, π).
    pub theta: f64,
    /// Signed distance from the image origin (top-left corner) in pixels.
    pub rho: f64,
    /// Edge pixels that voted for this accumulator cell.
    pub votes: u32,
}

/// Parameters of [`hough_lines`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoughParams {
    /// Accumulator step in θ, degrees. Default: 1
    pub theta_step_deg: f64,
    /// Accumulator step in ρ, pixels. Default: 1
    pub rho_step: f64,
    /// A line needs more than this many votes. Default: 60
    pub threshold: u32,
    /// At most this many lines, strongest first. Default: 100
    pub max_lines: usize,
    /// Drop a line within this many degrees *and* [`Self::suppress_rho_px`] of a stronger one
    /// (0 = only the accumulator's 4-neighbour local-maximum test, as OpenCV). Default: 2
    pub suppress_theta_deg: f64,
    /// See [`Self::suppress_theta_deg`]. Default: 5
    pub suppress_rho_px: f64,
}

impl Default for HoughParams {
    fn default() -> Self {
        Self {
            theta_step_deg: 1.0,
            rho_step: 1.0,
            threshold: 60,
            max_lines: 100,
            suppress_theta_deg: 2.0,
            suppress_rho_px: 5.0,
        }
    }
}

/// The lines of `edges`, strongest first (ties: smaller θ, then smaller ρ, as OpenCV orders them).
pub fn hough_lines(edges: &EdgeMap, params: &HoughParams) -> Result<Vec<PolarLine>, FeatureError> {
    let bad = |name, v: f64| FeatureError::BadParameter {
        name,
        value: v.to_string(),
        rule: "finite and > 0",
    };
    if !(params.theta_step_deg > 0.0 && params.theta_step_deg.is_finite()) {
        return Err(bad("theta_step_deg", params.theta_step_deg));
    }
    if !(params.rho_step > 0.0 && params.rho_step.is_finite()) {
        return Err(bad("rho_step", params.rho_step));
    }
    let (w, h) = (edges.width as usize, edges.height as usize);
    let theta = params.theta_step_deg.to_radians();
    let pi = std::f64::consts::PI;
    // OpenCV 4.x: floor(π/θ) + 1, minus one if the last angle would be π (up to half a step).
    let mut numangle = (pi / theta).floor() as usize + 1;
    if numangle > 1 && (pi - (numangle - 1) as f64 * theta).abs() < theta / 2.0 {
        numangle -= 1;
    }
    let irho = (1.0 / params.rho_step) as f32;
    let numrho = (((w + h) * 2 + 1) as f64 / params.rho_step).round() as usize;
    let (mut tab_sin, mut tab_cos) = (vec![0.0f32; numangle], vec![0.0f32; numangle]);
    let mut ang = 0.0f32;
    for n in 0..numangle {
        tab_sin[n] = (det::sin(ang as f64) * irho as f64) as f32;
        tab_cos[n] = (det::cos(ang as f64) * irho as f64) as f32;
        ang += theta as f32;
    }
    let stride = numrho + 2;
    let mut acc = vec![0u32; (numangle + 2) * stride];
    let offset = ((numrho - 1) / 2) as i64;
    // Angle-major voting: one accumulator row (a few KB, in L1) per angle, all edge pixels into it.
    // Same votes as OpenCV's pixel-major loop, since each vote depends only on (pixel, angle).
    let pts: Vec<(f32, f32)> = edges
        .data
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0)
        .map(|(k, _)| ((k % w) as f32, (k / w) as f32))
        .collect();
    // Round half to even like OpenCV's cvRound (lrintf): adding and subtracting 1.5·2²³ rounds
    // exactly so for |v| < 2²², without a libm call on targets lacking SSE4.1.
    const MAGIC: f32 = 12_582_912.0;
    for n in 0..numangle {
        let (c, sn) = (tab_cos[n], tab_sin[n]);
        let row = &mut acc[(n + 1) * stride + 1..(n + 2) * stride - 1];
        for &(fj, fi) in &pts {
            let v = fj * c + fi * sn;
            let r = ((v + MAGIC) - MAGIC) as i64 + offset;
            if let Some(a) = usize::try_from(r).ok().and_then(|r| row.get_mut(r)) {
                *a += 1;
            }
        }
    }
    // 4-neighbour local maxima, OpenCV's strict/non-strict pattern.
    let mut peaks: Vec<usize> = Vec::new();
    for r in 0..numrho {
        for n in 0..numangle {
            let b = (n + 1) * stride + r + 1;
            let v = acc[b];
            if v > params.threshold
                && v > acc[b - 1]
                && v >= acc[b + 1]
                && v > acc[b - stride]
                && v >= acc[b + stride]
            {
                peaks.push(b);
            }
        }
    }
    peaks.sort_by(|&a, &b| acc[b].cmp(&acc[a]).then(a.cmp(&b)));
    let mut out: Vec<PolarLine> = Vec::new();
    let (st, sr) = (
        params.suppress_theta_deg.to_radians(),
        params.suppress_rho_px,
    );
    for b in peaks {
        if out.len() >= params.max_lines {
            break;
        }
        let n = b / stride - 1;
        let r = b - (n + 1) * stride - 1;
        let rho_idx = (r as f32 - (numrho - 1) as f32 * 0.5) * params.rho_step as f32;
        let th = (n as f32 * theta as f32) as f64;
        // To the camera contract's pixel centres.
        let rho = rho_idx as f64 + 0.5 * (det::cos(th) + det::sin(th));
        let line = PolarLine {
            theta: th,
            rho,
            votes: acc[b],
        };
        if (st > 0.0 || sr > 0.0) && out.iter().any(|k| close(k, &line, st, sr)) {
            continue;
        }
        out.push(line);
    }
    Ok(out)
}

/// Whether two lines are within (Δθ, Δρ), counting (θ, ρ) and (θ ± π, −ρ) as the same line.
fn close(a: &PolarLine, b: &PolarLine, dt: f64, dr: f64) -> bool {
    let pi = std::f64::consts::PI;
    let d = (a.theta - b.theta).abs();
    (d <= dt && (a.rho - b.rho).abs() <= dr)
        || ((pi - d).abs() <= dt && (a.rho + b.rho).abs() <= dr)
}

/// An edge segment along a line, end points in image coordinates (pixel centres at k + 0.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSegment {
    /// First end point `(x, y)`, pixels.
    pub p0: (f64, f64),
    /// Second end point `(x, y)`, pixels.
    pub p1: (f64, f64),
}

impl LineSegment {
    /// Length in pixels.
    pub fn length(&self) -> f64 {
        ((self.p1.0 - self.p0.0).powi(2) + (self.p1.1 - self.p0.1).powi(2)).sqrt()
    }
}

/// The runs of edge pixels along `line`: walks the line through the image in 1-px steps, counts a
/// step as on an edge when an edge pixel lies within 1 px of the line there, joins runs across gaps
/// of at most `max_gap_px`, and keeps runs at least `min_length_px` long.
pub fn line_segments(
    edges: &EdgeMap,
    line: &PolarLine,
    min_length_px: f64,
    max_gap_px: f64,
) -> Vec<LineSegment> {
    let (w, h) = (edges.width as f64, edges.height as f64);
    let (c, s) = (det::cos(line.theta), det::sin(line.theta));
    // Foot of the perpendicular and the direction along the line.
    let (px, py) = (line.rho * c, line.rho * s);
    let (dx, dy) = (-s, c);
    // Clip p + t·d to [0, w] × [0, h] (Liang–Barsky).
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for (p, d, hi) in [(px, dx, w), (py, dy, h)] {
        if d.abs() < 1e-12 {
            if p < 0.0 || p > hi {
                return Vec::new();
            }
        } else {
            let (a, b) = ((0.0 - p) / d, (hi - p) / d);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    if !(t1 > t0) {
        return Vec::new();
    }
    let on_edge = |x: f64, y: f64| -> bool {
        // The pixel under the point and its neighbours across the line (1-px tolerance).
        [-1.0, 0.0, 1.0].iter().any(|&k| {
            let (qx, qy) = ((x + k * c).floor(), (y + k * s).floor());
            qx >= 0.0 && qy >= 0.0 && edges.is_edge(qx as u32, qy as u32)
        })
    };
    let mut out = Vec::new();
    let mut run: Option<(f64, f64)> = None; // (start t, last on-edge t)
    let mut t = t0 + 0.5;
    while t < t1 {
        let (x, y) = (px + t * dx, py + t * dy);
        if on_edge(x, y) {
            run = match run {
                Some((a, last)) if t - last <= max_gap_px + 1.0 => Some((a, t)),
                Some((a, last)) => {
                    push_run(&mut out, (px, py), (dx, dy), a, last, min_length_px);
                    Some((t, t))
                }
                None => Some((t, t)),
            };
        }
        t += 1.0;
    }
    if let Some((a, last)) = run {
        push_run(&mut out, (px, py), (dx, dy), a, last, min_length_px);
    }
    out
}

fn push_run(
    out: &mut Vec<LineSegment>,
    p: (f64, f64),
    d: (f64, f64),
    a: f64,
    b: f64,
    min_len: f64,
) {
    if b - a >= min_len {
        out.push(LineSegment {
            p0: (p.0 + a * d.0, p.1 + a * d.1),
            p1: (p.0 + b * d.0, p.1 + b * d.1),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_vertical_and_a_horizontal_line() {
        // Column x = 10 (centre 10.5) and row y = 20 (centre 20.5) in a 40×30 map.
        let (w, h) = (40u32, 30u32);
        let data = (0..w * h)
            .map(|i| (i % w == 10 || (i / w == 20 && i % w >= 5)) as u8)
            .collect();
        let e = EdgeMap::from_raw(w, h, data).unwrap();
        let lines = hough_lines(
            &e,
            &HoughParams {
                threshold: 27,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert_eq!(lines[0].votes, 35); // the row: 35 pixels (x = 5..40)
        assert!(
            (lines[0].theta - std::f64::consts::FRAC_PI_2).abs() < 1e-6
                && (lines[0].rho - 20.5).abs() < 1e-5
        );
        assert_eq!(lines[1].votes, 30);
        assert!(lines[1].theta.abs() < 1e-9 && (lines[1].rho - 10.5).abs() < 1e-9);
        let segs = line_segments(&e, &lines[0], 10.0, 2.0);
        assert_eq!(segs.len(), 1);
        let s = segs[0];
        assert!(
            (s.p0.0.min(s.p1.0) - 5.0).abs() <= 1.0 && (s.p0.0.max(s.p1.0) - 40.0).abs() <= 1.0,
            "{s:?}"
        );
    }

    #[test]
    fn gaps_split_segments() {
        let (w, h) = (60u32, 5u32);
        let data = (0..w * h)
            .map(|i| (i / w == 2 && (i % w < 20 || i % w >= 30)) as u8)
            .collect();
        let e = EdgeMap::from_raw(w, h, data).unwrap();
        let line = PolarLine {
            theta: std::f64::consts::FRAC_PI_2,
            rho: 2.5,
            votes: 0,
        };
        assert_eq!(line_segments(&e, &line, 5.0, 3.0).len(), 2);
        assert_eq!(line_segments(&e, &line, 5.0, 12.0).len(), 1);
    }

    #[test]
    fn suppression_merges_near_duplicates() {
        // Two columns 3 px apart: two accumulator peaks, one line after a 5-px suppression.
        let (w, h) = (30u32, 40u32);
        let data = (0..w * h)
            .map(|i| (i % w == 10 || i % w == 13) as u8)
            .collect();
        let e = EdgeMap::from_raw(w, h, data).unwrap();
        let p = HoughParams {
            threshold: 30,
            ..Default::default()
        };
        let raw = hough_lines(
            &e,
            &HoughParams {
                suppress_theta_deg: 0.0,
                suppress_rho_px: 0.0,
                ..p
            },
        )
        .unwrap();
        let sup = hough_lines(&e, &p).unwrap();
        assert_eq!(raw.len(), 2, "{raw:?}");
        assert_eq!(sup.len(), 1);
        assert!(
            sup[0].theta.abs() < 1e-9 && (sup[0].rho - 10.5).abs() < 1e-9,
            "{:?}",
            sup[0]
        );
    }
}
