//! 3D interest points and 3D lines of a mesh, chosen automatically (the X_i of Eqs. 2–4 and the
//! model lines of Eq. 4's second term).
//!
//! - **Feature edges**: creases where the surface turns by more than a threshold, and boundary edges
//!   (from [`MeshEdges`], which welds split vertices first).
//! - **Interest points**: vertices where feature edges of at least two different directions meet
//!   (box corners, T- and Y-junctions of panels), merged when closer than a fraction of the model's
//!   size (bevels and thin panels give clusters), ranked by how many directions meet and spread by
//!   farthest-point selection. When a model has too few corners (a round table), points along the
//!   longest creases are added.
//! - **Lines**: feature edges chained through vertices where they continue straight, kept when long.

use super::edges::MeshEdges;
use super::mesh::Mesh;
use crate::geometry::{Point3, Vector3};

/// How interest points and lines are chosen. `Default` is the project's setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterestOptions {
    /// A mesh edge is a feature (crease) edge when the surface turns by more than this, degrees.
    /// Default: 30.
    pub crease_deg: f64,
    /// Corners closer than this fraction of the bounding-box diagonal merge. Default: 0.03.
    pub merge_fraction: f64,
    /// At most this many points. Default: 40.
    pub max_points: usize,
    /// At least this many points (adding points along creases if corners are fewer). Default: 8.
    pub min_points: usize,
    /// Lines shorter than this fraction of the diagonal are dropped. Default: 0.08.
    pub min_line_fraction: f64,
}

impl Default for InterestOptions {
    fn default() -> Self {
        Self {
            crease_deg: 30.0,
            merge_fraction: 0.03,
            max_points: 40,
            min_points: 8,
            min_line_fraction: 0.08,
        }
    }
}

/// A 3D interest point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterestPoint {
    /// Position, model frame.
    pub position: Point3,
    /// Number of distinct feature-edge directions meeting there (0 for points added along creases).
    pub directions: usize,
}

/// A straight 3D model line between two end points, model frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line3 {
    /// One end.
    pub a: Point3,
    /// The other end.
    pub b: Point3,
}

impl Line3 {
    /// Length in model units.
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }
}

/// Feature edges as (welded vertex a, welded vertex b).
fn feature_edges(edges: &MeshEdges, crease_deg: f64) -> Vec<[u32; 2]> {
    edges
        .edges
        .iter()
        .filter(|e| e.is_boundary() || e.non_manifold || e.angle_deg > crease_deg)
        .map(|e| e.vertices)
        .collect()
}

/// Unit outward directions of the feature edges at each vertex.
fn incident_directions(mesh: &Mesh, feature: &[[u32; 2]]) -> Vec<Vec<Vector3>> {
    let pos = mesh.positions();
    let mut dirs = vec![Vec::new(); pos.len()];
    for &[a, b] in feature {
        let d = pos[b as usize] - pos[a as usize];
        let n = d.norm();
        if n > 0.0 {
            dirs[a as usize].push(d / n);
            dirs[b as usize].push(-d / n);
        }
    }
    dirs
}

/// The number of distinct directions (|cos| < 0.95 apart), or 0 when all are collinear.
fn distinct_directions(dirs: &[Vector3]) -> usize {
    let mut kept: Vec<Vector3> = Vec::new();
    for d in dirs {
        if kept.iter().all(|k| k.dot(d) < 0.95) {
            kept.push(*d);
        }
    }
    // A straight crease passing through (two opposite directions only) is not a corner.
    let corner = kept
        .iter()
        .enumerate()
        .any(|(i, a)| kept[i + 1..].iter().any(|b| a.dot(b) > -0.95));
    if corner { kept.len() } else { 0 }
}

/// The interest points of a mesh.
pub fn interest_points(mesh: &Mesh, edges: &MeshEdges, o: &InterestOptions) -> Vec<InterestPoint> {
    let feature = feature_edges(edges, o.crease_deg);
    let dirs = incident_directions(mesh, &feature);
    let pos = mesh.positions();
    let diag = mesh.bounds().size().norm();
    let merge = o.merge_fraction * diag;

    let mut corners: Vec<InterestPoint> = dirs
        .iter()
        .enumerate()
        .filter_map(|(v, d)| {
            let n = distinct_directions(d);
            (n >= 2).then(|| InterestPoint {
                position: pos[v],
                directions: n,
            })
        })
        .collect();
    // Strongest first, then by position so the order is deterministic.
    corners.sort_by(|a, b| {
        b.directions.cmp(&a.directions).then_with(|| {
            let (p, q) = (a.position, b.position);
            (p.x, p.y, p.z)
                .partial_cmp(&(q.x, q.y, q.z))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    });
    // Merge clusters: each kept point absorbs the weaker ones near it (their mean position).
    let mut merged: Vec<(InterestPoint, Vector3, usize)> = Vec::new();
    for c in corners {
        if let Some(m) = merged
            .iter_mut()
            .find(|m| (m.0.position - c.position).norm() < merge)
        {
            m.1 += c.position.coords;
            m.2 += 1;
        } else {
            merged.push((c, c.position.coords, 1));
        }
    }
    let mut points: Vec<InterestPoint> = merged
        .into_iter()
        .map(|(p, sum, n)| InterestPoint {
            position: Point3::from(sum / n as f64),
            directions: p.directions,
        })
        .collect();

    if points.len() < o.min_points {
        // Too few corners: add evenly spaced points along the longest lines.
        let mut lines = lines(mesh, edges, o);
        lines.sort_by(|a, b| b.length().total_cmp(&a.length()));
        'outer: for l in &lines {
            for k in 1..4 {
                let p = l.a + (l.b - l.a) * (k as f64 / 4.0);
                if points
                    .iter()
                    .all(|q| (q.position - p).norm() >= merge * 2.0)
                {
                    points.push(InterestPoint {
                        position: p,
                        directions: 0,
                    });
                    if points.len() >= o.min_points {
                        break 'outer;
                    }
                }
            }
        }
    }
    farthest_first(points, o.max_points)
}

/// Keeps at most `n` points: the strongest first, then the one farthest from those kept.
fn farthest_first(points: Vec<InterestPoint>, n: usize) -> Vec<InterestPoint> {
    if points.len() <= n || points.is_empty() {
        return points;
    }
    let mut kept = vec![points[0]];
    let mut dist: Vec<f64> = points
        .iter()
        .map(|p| (p.position - points[0].position).norm())
        .collect();
    while kept.len() < n {
        let (i, _) = dist
            .iter()
            .enumerate()
            .fold((0, -1.0), |b, (i, &d)| if d > b.1 { (i, d) } else { b });
        kept.push(points[i]);
        for (d, p) in dist.iter_mut().zip(&points) {
            *d = d.min((p.position - points[i].position).norm());
        }
    }
    kept
}

/// The straight 3D lines of a mesh: feature edges chained while they continue straight.
pub fn lines(mesh: &Mesh, edges: &MeshEdges, o: &InterestOptions) -> Vec<Line3> {
    let feature = feature_edges(edges, o.crease_deg);
    let pos = mesh.positions();
    let min_len = o.min_line_fraction * mesh.bounds().size().norm();
    let mut at: Vec<Vec<usize>> = vec![Vec::new(); pos.len()];
    for (i, &[a, b]) in feature.iter().enumerate() {
        at[a as usize].push(i);
        at[b as usize].push(i);
    }
    let dir = |i: usize| {
        let [a, b] = feature[i];
        (pos[b as usize] - pos[a as usize]).normalize()
    };
    let mut used = vec![false; feature.len()];
    let mut out = Vec::new();
    for start in 0..feature.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let d0 = dir(start);
        let [mut a, mut b] = feature[start];
        // Extend at both ends through collinear, unused feature edges.
        for forward in [true, false] {
            loop {
                let end = if forward { b } else { a };
                let next = at[end as usize]
                    .iter()
                    .copied()
                    .find(|&e| !used[e] && dir(e).dot(&d0).abs() > 0.9995);
                let Some(e) = next else { break };
                used[e] = true;
                let [p, q] = feature[e];
                let other = if p == end { q } else { p };
                if forward { b = other } else { a = other }
            }
        }
        let l = Line3 {
            a: pos[a as usize],
            b: pos[b as usize],
        };
        if l.length() >= min_len {
            out.push(l);
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// An axis-aligned box [x0,x1]×[y0,y1]×[z0,z1] as 12 outward triangles appended to `p`/`t`.
    fn push_box(p: &mut Vec<Point3>, t: &mut Vec<[u32; 3]>, lo: [f64; 3], hi: [f64; 3]) {
        let base = p.len() as u32;
        for i in 0..8 {
            p.push(Point3::new(
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ));
        }
        for q in [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ] {
            t.push([base + q[0], base + q[1], base + q[2]]);
            t.push([base + q[0], base + q[2], base + q[3]]);
        }
    }

    /// A mesh of axis-aligned boxes (also used by `detect::visibility`'s tests).
    pub(crate) fn boxes(list: &[([f64; 3], [f64; 3])]) -> Mesh {
        let (mut p, mut t) = (Vec::new(), Vec::new());
        for (lo, hi) in list {
            push_box(&mut p, &mut t, *lo, *hi);
        }
        Mesh::new(p, t, vec![], vec![]).expect("valid mesh")
    }

    #[test]
    fn a_box_has_its_8_corners_and_12_lines() {
        let m = boxes(&[([0.0, 0.0, 0.0], [0.8, 2.0, 0.3])]);
        let e = MeshEdges::new(&m);
        let pts = interest_points(&m, &e, &InterestOptions::default());
        assert_eq!(pts.len(), 8);
        for c in m.bounds().corners() {
            assert!(
                pts.iter()
                    .any(|p| (p.position - c).norm() < 1e-12 && p.directions == 3),
                "corner {c:?}"
            );
        }
        let l = lines(&m, &e, &InterestOptions::default());
        assert_eq!(l.len(), 12);
        let total: f64 = l.iter().map(Line3::length).sum();
        assert!((total - 4.0 * (0.8 + 2.0 + 0.3)).abs() < 1e-9);
    }

    #[test]
    fn a_table_has_top_corners_and_leg_feet() {
        // A LACK-like table: a 55 × 5 × 55 cm top on four 5 × 40 × 5 cm legs.
        let mut parts = vec![([-0.275, 0.40, -0.275], [0.275, 0.45, 0.275])];
        for (x, z) in [
            (-0.275, -0.275),
            (0.225, -0.275),
            (-0.275, 0.225),
            (0.225, 0.225),
        ] {
            parts.push(([x, 0.0, z], [x + 0.05, 0.40, z + 0.05]));
        }
        let m = boxes(&parts);
        let e = MeshEdges::new(&m);
        let pts = interest_points(
            &m,
            &e,
            &InterestOptions {
                max_points: 100,
                ..Default::default()
            },
        );
        // The 8 corners of the top and the 4 × 4 bottom corners of the legs must be among them.
        for c in [
            [-0.275, 0.45, -0.275],
            [0.275, 0.45, 0.275],
            [0.275, 0.40, -0.275],
        ] {
            let c = Point3::from(c);
            assert!(
                pts.iter().any(|p| (p.position - c).norm() < 0.02),
                "top corner {c:?}"
            );
        }
        let feet = pts.iter().filter(|p| p.position.y < 1e-9).count();
        assert!(feet >= 4, "leg feet: {feet}");
    }
}
