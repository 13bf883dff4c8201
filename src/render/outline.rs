//! Outlines as vector lines: the projected crease, silhouette and boundary edges of a mesh that are
//! visible in a render ([`outline_segments`]), from the mesh's edges analysed once per mesh
//! ([`MeshEdges`], in [`crate::model::edges`]).
//!
//! Visibility: each candidate edge is clipped to the near plane and to the render, sampled about
//! every pixel along its projection, and a sample is visible when the pixel under it is empty or the
//! plane of the triangle drawn there, evaluated at the sample itself, is not nearer than the edge
//! point (relative tolerance [`VISIBILITY_TOL`]); runs of visible samples become segments. Hidden-line removal by depth-buffer
//! lookup, as in Appel-style outline rendering on a z-buffer (e.g. Saito & Takahashi 1990,
//! "Comprehensible rendering of 3-D shapes").

use super::raster::{NO_FACE, Render};
use crate::geometry::Point3;
use crate::model::edges::MeshEdges;
use crate::model::mesh::Mesh;

/// The crease angle above which a mesh edge is drawn as part of the outline, degrees. Default: 30.
pub const OUTLINE_CREASE_DEG: f64 = 30.0;

/// A sample of an edge is hidden when the surface drawn over it is nearer than the edge by more than
/// this fraction of the edge's depth. Default: 2e-4 (0.6 mm at 3 m).
pub const VISIBILITY_TOL: f64 = 2e-4;

/// What an outline segment traces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutlineKind {
    /// An edge between a face turned towards the camera and one turned away.
    Silhouette,
    /// An edge where the surface turns by more than the crease angle.
    Crease,
    /// An edge of an open surface (one face only).
    Boundary,
}

/// A visible outline segment in image pixels (continuous coordinates of the camera contract:
/// pixel (i, j) spans [i, i + 1] × [j, j + 1]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment2 {
    /// Start (u, v).
    pub a: [f64; 2],
    /// End (u, v).
    pub b: [f64; 2],
    /// What it traces.
    pub kind: OutlineKind,
}

impl Segment2 {
    /// Length in pixels.
    pub fn length(&self) -> f64 {
        let (dx, dy) = (self.b[0] - self.a[0], self.b[1] - self.a[1]);
        (dx * dx + dy * dy).sqrt()
    }
}

/// The visible projected silhouette, crease (turn above `crease_deg` degrees) and boundary edges of
/// `mesh` in `render` (which must be a render of `mesh`; its camera is used), in image pixels.
/// `edges` must come from [`MeshEdges::new`] on the same mesh. Silhouette takes precedence over crease.
pub fn outline_segments(
    mesh: &Mesh,
    edges: &MeshEdges,
    render: &Render,
    crease_deg: f64,
) -> Vec<Segment2> {
    let mut out = Vec::new();
    let camera = &render.camera;
    let eye: Point3 = camera.pose.camera_centre();
    let pos = mesh.positions();
    let near = super::raster::DEFAULT_NEAR_M;
    for e in &edges.edges {
        let (Some(pa), Some(pb)) = (
            pos.get(e.vertices[0] as usize),
            pos.get(e.vertices[1] as usize),
        ) else {
            continue;
        };
        let kind = if e.is_boundary() {
            OutlineKind::Boundary
        } else {
            let n0 = edges
                .face_normals
                .get(e.faces[0] as usize)
                .copied()
                .unwrap_or_default();
            let n1 = edges
                .face_normals
                .get(e.faces[1] as usize)
                .copied()
                .unwrap_or_default();
            let n1 = if e.flipped { -n1 } else { n1 };
            let to_edge = pa - eye;
            let (s0, s1) = (n0.dot(&to_edge), n1.dot(&to_edge));
            if (s0 < 0.0) != (s1 < 0.0) && s0 != 0.0 && s1 != 0.0 {
                OutlineKind::Silhouette
            } else if e.non_manifold || e.angle_deg > crease_deg {
                OutlineKind::Crease
            } else {
                continue;
            }
        };
        visible_runs(
            render,
            camera.pose.apply(pa),
            camera.pose.apply(pb),
            near,
            kind,
            &mut out,
        );
    }
    out
}

/// Appends the visible parts of the camera-frame segment `pa`–`pb` to `out`.
fn visible_runs(
    render: &Render,
    mut pa: Point3,
    mut pb: Point3,
    near: f64,
    kind: OutlineKind,
    out: &mut Vec<Segment2>,
) {
    // Near-plane clip.
    if pa.z < near && pb.z < near {
        return;
    }
    if pa.z < near || pb.z < near {
        let (front, back) = if pa.z >= near { (pa, pb) } else { (pb, pa) };
        let s = (near - front.z) / (back.z - front.z);
        let mut c = front + (back - front) * s;
        c.z = near;
        if pa.z < near { pa = c } else { pb = c }
    }
    let k = &render.camera.intrinsics;
    let (ua, ub) = (k.project_unchecked(&pa), k.project_unchecked(&pb));
    // Clip the screen segment to the rendered rectangle (Liang–Barsky), parameter s along a→b.
    let [ox, oy] = [render.origin[0] as f64, render.origin[1] as f64];
    let rect = [ox, oy, ox + render.width as f64, oy + render.height as f64];
    let d = ub - ua;
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, ua.x - rect[0]),
        (d.x, rect[2] - ua.x),
        (-d.y, ua.y - rect[1]),
        (d.y, rect[3] - ua.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                s0 = s0.max(r)
            } else {
                s1 = s1.min(r)
            }
        }
    }
    if !(s0 < s1) {
        return;
    }
    let len = (d.x * d.x + d.y * d.y).sqrt() * (s1 - s0);
    if !len.is_finite() {
        return;
    }
    let n = (len.ceil() as usize).clamp(1, 1 << 16) + 1;
    let (iza, izb) = (1.0 / pa.z, 1.0 / pb.z);
    let mut run: Option<([f64; 2], [f64; 2])> = None;
    for i in 0..n {
        let s = s0 + (s1 - s0) * (i as f64 / (n - 1) as f64);
        let u = [ua.x + d.x * s, ua.y + d.y * s];
        // 1/z is affine along the projected segment.
        let z = 1.0 / (iza + (izb - iza) * s);
        if sample_visible(render, u, z) {
            run = Some(match run {
                None => (u, u),
                Some((a, _)) => (a, u),
            });
        } else if let Some((a, b)) = run.take() {
            push(out, a, b, kind);
        }
    }
    if let Some((a, b)) = run {
        push(out, a, b, kind);
    }
}

fn push(out: &mut Vec<Segment2>, a: [f64; 2], b: [f64; 2], kind: OutlineKind) {
    if a != b {
        out.push(Segment2 { a, b, kind });
    }
}

/// Whether the edge point at image position `u` and depth `z` is visible: the pixel under it is empty,
/// or the plane of the triangle drawn there, evaluated at `u` itself (not at the pixel centre), is not
/// nearer than the point by more than [`VISIBILITY_TOL`]. An edge lies in the planes of its own faces,
/// so a visible edge matches to rounding error however steeply those faces are seen.
fn sample_visible(render: &Render, u: [f64; 2], z: f64) -> bool {
    let x = (u[0] - render.origin[0] as f64).floor();
    let y = (u[1] - render.origin[1] as f64).floor();
    if !(x >= 0.0 && y >= 0.0 && x < render.width as f64 && y < render.height as f64) {
        return false;
    }
    let i = y as usize * render.width as usize + x as usize;
    let Some(&f) = render.face.get(i) else {
        return false;
    };
    if f == NO_FACE {
        return true;
    }
    let Some(&[a, b, c]) = render.planes.get(f as usize) else {
        return true;
    };
    let k = &render.camera.intrinsics;
    let w = a * (u[0] - k.width as f64 * 0.5) + b * (u[1] - k.height as f64 * 0.5) + c;
    // The surface at u has depth 1/w; the point is hidden when 1/w < z·(1 − tol), i.e. w·z·(1 − tol) > 1.
    !(w * z * (1.0 - VISIBILITY_TOL) > 1.0)
}
