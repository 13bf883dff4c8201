//! The fine pose: local refinement of a candidate on the photograph's edges, so that the top pose
//! is fine and not just near (issue 7, "Fine pose").
//!
//! Iterated closest edges (ICP on edges, as in model-based tracking: T. Drummond and R. Cipolla,
//! "Real-time visual tracking of complex structures", PAMI 2002; C. Harris, "Tracking with rigid
//! models", 1992):
//! 1. render the model at P over the candidate's window and take the render's edge pixels
//!    (silhouette, creases, depth discontinuities), subsampled to at most
//!    [`RefineOptions::max_points`];
//! 2. back-project each through the render's depth to its camera-frame point `X` on the surface;
//! 3. match it to the nearest photo edge pixel `e` along the rendered edge's normal (minor axis of
//!    its 5 × 5 edge scatter), both ways within the current search radius (which shrinks from
//!    [`RefineOptions::initial_radius_px`] to [`RefineOptions::final_radius_px`]), whose gradient
//!    agrees with that normal within [`MIN_NORMAL_COS`] ([`search_along_normal`]): nearer edges of
//!    another direction (texture, clutter) are skipped, not matched. (Matching the nearest edge in
//!    any direction through the distance transform, then rejecting disagreeing directions, left
//!    nudged true poses of 18 validation scenes at a mean Eq. 9 error of 0.040 from 0.03–0.045;
//!    the 1-D search brings them to 0.019, `examples/refine_conv.rs`);
//! 4. residual: the point-to-line distance `r = nᵀ(π(X') − e)` along the photo edge normal `n` (the
//!    direction of the smoothed photo gradient at `e`), so points may slide along edges;
//! 5. Levenberg–Marquardt steps on these fixed matches with Huber weights (k = [`HUBER_PX`]); the
//!    parameters are `δ = (ω, τ[, φ])`: `X' = exp([ω]×)(X − c) + c + τ` (a rotation about the
//!    object's camera-frame centre `c`, which decouples rotation from translation) and
//!    `f' = f·e^φ` when the focal length is free;
//! 6. stop when a step moves the pose by less than [`RefineOptions::min_step`] (rotation in radians
//!    plus translation over depth) at the final radius, or after [`RefineOptions::max_iterations`].
//!
//! The pose returned is the one with the lowest truncated symmetric chamfer (Eq. 8, τ = the
//! initial radius) over the iterates, among those whose projected box diagonal stays within
//! [`MAX_SIZE_CHANGE`] of the start's, so refinement never returns a worse alignment than its start,
//! and stays local: on clutter, an unconstrained chamfer descent shrinks the model onto a patch of
//! dense edges.
//!
//! Length: about 970 lines of code and its tests: the refinement, its resumable form and the
//! screening's quick variant share the matching along normals and the cost, so they stay together.

use nalgebra::{SMatrix, SVector};

use super::ScoreError;
use super::features::{GlobalScorer, Proposal, window};
use super::image_side::PhotoFeatures;
use super::svm::LinearSvm;
use crate::geometry::camera::{Camera, Intrinsics};
use crate::geometry::{Point2, Point3, Vector2, Vector3, exp_so3};
use crate::image::canny::EdgeMap;
use crate::image::distance::distance_transform_below;
use crate::model::mesh::Mesh;
use crate::render::{EdgeOptions, RenderedEdges, Renderer};

/// The largest factor by which refinement may change the projected box diagonal (module docs).
pub const MAX_SIZE_CHANGE: f64 = 1.25;

/// The projected box diagonal of a candidate, pixels.
pub(crate) fn diagonal(mesh: &Mesh, c: &Proposal, w: u32, h: u32) -> Option<f64> {
    let b = c.projected_box(mesh, w, h)?;
    Some(((b[2] - b[0]).powi(2) + (b[3] - b[1]).powi(2)).sqrt())
}

/// Huber threshold in pixels.
pub const HUBER_PX: f64 = 2.0;

/// The camera and window an iteration renders with: the photo's, or both at half resolution
/// ([`RefineOptions::coarse_iterations`]).
struct Frame {
    camera: Camera,
    roi: [u32; 4],
    /// Photo coordinates of a render pixel: `scale · (u − c_render) + c_photo`.
    scale: f64,
    offset: Vector2,
}

impl Frame {
    fn full(camera: &Camera, roi: [u32; 4]) -> Self {
        Self {
            camera: *camera,
            roi,
            scale: 1.0,
            offset: Vector2::zeros(),
        }
    }

    /// The camera of an image half the photo's size (rounded up) with the same pose, and the
    /// window's half; `to_photo` maps through both principal points, so an odd side costs nothing.
    fn half(camera: &Camera, roi: [u32; 4]) -> Self {
        let k = camera.intrinsics;
        let (hw, hh) = (k.width.div_ceil(2), k.height.div_ceil(2));
        let half = Intrinsics {
            focal_px: 0.5 * k.focal_px,
            width: hw,
            height: hh,
        };
        let roi = [
            roi[0] / 2,
            roi[1] / 2,
            roi[2].div_ceil(2).min(hw),
            roi[3].div_ceil(2).min(hh),
        ];
        Self {
            camera: Camera {
                intrinsics: half,
                pose: camera.pose,
            },
            roi,
            scale: 2.0,
            offset: k.principal().coords - 2.0 * half.principal().coords,
        }
    }

    fn to_photo(&self, p: Point2) -> Point2 {
        Point2::from(self.scale * p.coords + self.offset)
    }
}

/// Options of [`refine_pose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions {
    /// Also refine the focal length. Default: false.
    pub refine_focal: bool,
    /// Largest number of render–match–solve iterations. Default: 30.
    pub max_iterations: u32,
    /// Search radius of the first iteration in pixels. Default: 24.
    pub initial_radius_px: f64,
    /// Search radius the schedule shrinks to in pixels. Default: 6.
    pub final_radius_px: f64,
    /// Radius multiplier per iteration. Default: 0.8.
    pub radius_decay: f64,
    /// Most rendered edge points used per iteration. Default: 800.
    pub max_points: usize,
    /// First iterations matching the silhouette only (coarse to fine). Default: 2.
    pub silhouette_iterations: u32,
    /// Convergence: rotation (rad) + translation / depth below this ends the search. Default: 2e-5.
    pub min_step: f64,
    /// Iterations after the first that render at half the photo's resolution (iterations 1 to
    /// this, coarse to fine): a quarter of the pixels to rasterise and trace, while the matches,
    /// the solve and every measurement stay on the full-resolution photo (each half-resolution
    /// edge pixel is mapped exactly into the photo through the two cameras). The first iteration,
    /// which measures the start, and the later ones render at full resolution; a half-resolution
    /// iterate's cost is not measured (the best iterate is chosen among full-resolution ones).
    /// Default: 0.
    pub coarse_iterations: u32,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self {
            refine_focal: false,
            max_iterations: 30,
            initial_radius_px: 24.0,
            final_radius_px: 6.0,
            radius_decay: 0.8,
            max_points: 800,
            silhouette_iterations: 2,
            min_step: 2e-5,
            coarse_iterations: 0,
        }
    }
}

/// Why the refinement stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The step became smaller than `min_step` at the final radius.
    Converged,
    /// `max_iterations` were used.
    MaxIterations,
    /// Too few matched edge points to constrain the pose (fewer than 12).
    TooFewMatches,
    /// The model renders no pixel at the pose.
    NothingRendered,
}

/// The result of [`refine_pose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOutcome {
    /// The refined candidate (the best iterate by mean truncated edge distance).
    pub candidate: Proposal,
    /// Mean truncated edge distance (pixels) at the start.
    pub cost_before: f64,
    /// Mean truncated edge distance (pixels) of the returned candidate.
    pub cost_after: f64,
    /// Iterations run.
    pub iterations: u32,
    /// Why it stopped.
    pub termination: Termination,
}

/// One match: a camera-frame surface point and the photo edge line it should lie on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Match {
    x_cam: Point3,
    edge: Point2,
    normal: Vector2,
}

/// The candidate after the step `delta = (ω, τ, φ)` about the camera-frame centre `centre`
/// (module docs, step 5); φ is ignored unless `with_focal`.
pub(crate) fn apply_step(
    c: &Proposal,
    centre: &Vector3,
    delta: &[f64; 7],
    with_focal: bool,
) -> Proposal {
    let r = exp_so3(&Vector3::new(delta[0], delta[1], delta[2]));
    let tau = Vector3::new(delta[3], delta[4], delta[5]);
    let mut out = *c;
    out.pose.rotation = r * c.pose.rotation;
    out.pose.translation = r * (c.pose.translation - centre) + centre + tau;
    if with_focal {
        out.focal_px = c.focal_px * crate::geometry::det::exp(delta[6]);
    }
    out
}

/// The residual `nᵀ(π(X) − e)` of a camera-frame point and its Jacobian with respect to
/// `δ = (ω, τ, φ)` at δ = 0 (module docs): `∂X/∂ω = −[X − c]×`, `∂X/∂τ = I`, `∂π/∂φ = π − (cx, cy)`.
pub(crate) fn residual_jacobian(
    x: &Point3,
    centre: &Vector3,
    k: &Intrinsics,
    edge: &Point2,
    normal: &Vector2,
) -> (f64, [f64; 7]) {
    let f = k.focal_px;
    let p = k.project_unchecked(x);
    let r = normal.dot(&(p - edge));
    let (iz, xz, yz) = (1.0 / x.z, x.x / x.z, x.y / x.z);
    // ∂π/∂X (2×3).
    let du = Vector3::new(f * iz, 0.0, -f * xz * iz);
    let dv = Vector3::new(0.0, f * iz, -f * yz * iz);
    let g = du * normal.x + dv * normal.y; // ∂r/∂X
    let a = x.coords - centre;
    // ∂r/∂ω = gᵀ(−[a]×) = (a × g)ᵀ
    let dw = a.cross(&g);
    let c = k.principal();
    let dphi = normal.dot(&(p - c));
    (r, [dw.x, dw.y, dw.z, g.x, g.y, g.z, dphi])
}

/// Matches whose rendered and photo edge normals differ by more than about 37° are rejected.
pub const MIN_NORMAL_COS: f64 = 0.8;

/// The unit normal of the rendered edge through pixel (x, y) of `edges`: the minor axis of the
/// scatter of edge pixels in the 5 × 5 window around it; `None` with fewer than 3 neighbours or an
/// isotropic scatter (a corner).
fn edge_normal(edges: &RenderedEdges, x: u32, y: u32) -> Option<Vector2> {
    let (mut sxx, mut sxy, mut syy, mut n) = (0.0f64, 0.0f64, 0.0f64, 0u32);
    for dy in -2i64..=2 {
        for dx in -2i64..=2 {
            let (qx, qy) = (x as i64 + dx, y as i64 + dy);
            if qx < 0 || qy < 0 || !edges.is_edge(qx as u32, qy as u32) {
                continue;
            }
            sxx += (dx * dx) as f64;
            sxy += (dx * dy) as f64;
            syy += (dy * dy) as f64;
            n += 1;
        }
    }
    if n < 3 {
        return None;
    }
    // Smaller eigenvalue of [[sxx, sxy], [sxy, syy]] and its eigenvector.
    let (tr, dt) = (sxx + syy, sxx * syy - sxy * sxy);
    let disc = (0.25 * tr * tr - dt).max(0.0).sqrt();
    let (lmin, lmax) = (0.5 * tr - disc, 0.5 * tr + disc);
    if !(lmax > 2.0 * lmin.max(0.0)) {
        return None;
    }
    let v = if sxy.abs() > 1e-12 {
        Vector2::new(sxy, lmin - sxx)
    } else if sxx <= syy {
        Vector2::new(1.0, 0.0)
    } else {
        Vector2::new(0.0, 1.0)
    };
    let len = v.norm();
    (len > 0.0).then(|| v / len)
}

/// The photo edge nearest to `pixel` along the rendered edge's normal `rn` (both ways, within
/// `radius` pixels) whose gradient direction agrees with `rn` (|cos| ≥ [`MIN_NORMAL_COS`]), and the
/// unit photo gradient there: the 1-D search of model-based edge tracking (Harris's RAPiD,
/// Drummond–Cipolla), which skips over nearer edges of another direction (texture, clutter) instead
/// of matching them.
fn search_along_normal(
    photo: &PhotoFeatures,
    pixel: &Point2,
    rn: &Vector2,
    radius: f64,
) -> Option<(Point2, Vector2)> {
    search_edges_along(
        &photo.edges,
        &photo.gradients.gx,
        &photo.gradients.gy,
        pixel,
        rn,
        radius,
    )
}

/// [`search_along_normal`] over an edge map and its gradient images.
fn search_edges_along(
    edges: &EdgeMap,
    gxs: &[f32],
    gys: &[f32],
    pixel: &Point2,
    rn: &Vector2,
    radius: f64,
) -> Option<(Point2, Vector2)> {
    let (w, h) = (edges.width as i64, edges.height as i64);
    let steps = radius.ceil() as i64;
    let probe = |t: f64| -> Option<(Point2, Vector2)> {
        let q = pixel + rn * t;
        let (qx, qy) = (q.x.floor() as i64, q.y.floor() as i64);
        if qx < 0 || qy < 0 || qx >= w || qy >= h || !edges.is_edge(qx as u32, qy as u32) {
            return None;
        }
        let gi = (qy * w + qx) as usize;
        let (gx, gy) = (
            gxs.get(gi).copied().unwrap_or(0.0) as f64,
            gys.get(gi).copied().unwrap_or(0.0) as f64,
        );
        let gn = (gx * gx + gy * gy).sqrt();
        if !(gn > 1e-6) {
            return None;
        }
        let g = Vector2::new(gx / gn, gy / gn);
        (g.dot(rn).abs() >= MIN_NORMAL_COS)
            .then(|| (Intrinsics::pixel_centre(qx as u32, qy as u32), g))
    };
    if let Some(hit) = probe(0.0) {
        return Some(hit);
    }
    for i in 1..=steps {
        let t = i as f64;
        if let Some(hit) = probe(t).or_else(|| probe(-t)) {
            return Some(hit);
        }
    }
    None
}

fn huber(r: f64) -> f64 {
    let a = r.abs();
    if a <= HUBER_PX { 1.0 } else { HUBER_PX / a }
}

/// The truncated symmetric chamfer (Eq. 8, one τ = `tau` pixels) between all rendered edges of `c`
/// and the photo's edges inside the candidate's window, or `None` when nothing renders. Symmetric,
/// because the one-sided term alone rewards poses whose edges shrink onto a few photo edges.
fn full_cost(
    renderer: &mut Renderer,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    c: &Proposal,
    tau: f32,
) -> Option<f64> {
    let cam = c.camera(photo.width, photo.height).ok()?;
    let roi = window(mesh, c, photo.width, photo.height)?;
    let render = renderer.render_with(mesh, &cam, &super::window_render(roi));
    edges_cost(
        &render.edge_map(&EdgeOptions::default()),
        render.origin,
        photo,
        tau,
    )
}

/// [`full_cost`] of a render's edge map (all kinds, [`EdgeOptions::default`]) with its origin in
/// the photo.
fn edges_cost(
    edges: &RenderedEdges,
    origin: [u32; 2],
    photo: &PhotoFeatures,
    tau: f32,
) -> Option<f64> {
    let [ox, oy] = origin;
    let px = edges.pixels();
    if px.is_empty() {
        return None;
    }
    let a = px
        .iter()
        .map(|&[x, y]| photo.distance.dist(x + ox, y + oy).min(tau) as f64)
        .sum::<f64>()
        / px.len() as f64;
    // The photo-to-render term through the distance transform of the rendered edges at half
    // resolution (a cell is an edge when one of its 2 × 2 pixels is; distances within 1.5 px of the
    // full resolution's): a quarter of the work, and this cost only ranks the iterates.
    let (hw, hh) = (edges.width.div_ceil(2), edges.height.div_ceil(2));
    let mut half = vec![0u8; (hw * hh) as usize];
    for [x, y] in px.iter().copied() {
        half[((y / 2) * hw + x / 2) as usize] = 255;
    }
    // Distances are read as min(2d, τ): only half-resolution squared distances below (τ/2)² need
    // to be exact, and any square an integer above that reads as τ too (the margin of 1 keeps the
    // f32 rounding of 2·sqrt away from τ).
    let below = ((0.5 * tau) * (0.5 * tau)).ceil() + 1.0;
    let dt = distance_transform_below(&EdgeMap::from_raw(hw, hh, half).ok()?, below);
    let (mut sum, mut n) = (0.0f64, 0usize);
    let window = [ox, oy, ox + edges.width, oy + edges.height];
    photo.edges.edges_in(window, |x, y| {
        sum += (2.0 * dt.dist((x - ox) / 2, (y - oy) / 2)).min(tau) as f64;
        n += 1;
    });
    Some(a + if n > 0 { sum / n as f64 } else { 0.0 })
}

/// Oriented edge coverage of candidate `c`: the fraction of its rendered edge pixels (silhouette,
/// creases, depth edges) that have a photo edge within `radius_px` whose gradient direction agrees
/// with the rendered edge's normal (|cos| ≥ [`MIN_NORMAL_COS`]); rendered pixels without a defined
/// normal (corners) are skipped. `None` when nothing renders.
pub fn oriented_coverage(
    renderer: &mut Renderer,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    c: &Proposal,
    radius_px: f32,
) -> Option<f64> {
    oriented_coverages(renderer, mesh, photo, c, &[radius_px]).map(|v| v[0])
}

/// [`oriented_coverage`] for several radii from one render.
pub fn oriented_coverages(
    renderer: &mut Renderer,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    c: &Proposal,
    radii_px: &[f32],
) -> Option<Vec<f64>> {
    let (hits, n) = oriented_coverage_counts(renderer, mesh, photo, c, radii_px)?;
    Some(hits.iter().map(|&h| h as f64 / n as f64).collect())
}

/// The counts behind [`oriented_coverages`]: covered rendered edge pixels per radius, and the
/// rendered edge pixels with a defined normal (at least one). `None` when nothing renders.
pub fn oriented_coverage_counts(
    renderer: &mut Renderer,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    c: &Proposal,
    radii_px: &[f32],
) -> Option<(Vec<usize>, usize)> {
    let cam = c.camera(photo.width, photo.height).ok()?;
    let roi = window(mesh, c, photo.width, photo.height)?;
    render_coverage_counts(
        renderer.render_with(mesh, &cam, &super::window_render(roi)),
        photo,
        radii_px,
    )
}

/// [`oriented_coverage_counts`] of a render already made (over the candidate's window).
pub fn render_coverage_counts(
    render: &crate::render::Render,
    photo: &PhotoFeatures,
    radii_px: &[f32],
) -> Option<(Vec<usize>, usize)> {
    edges_coverage_counts(
        &render.edge_map(&EdgeOptions::default()),
        render.origin,
        photo,
        radii_px,
    )
}

/// [`render_coverage_counts`] over the rendered edges of the kinds `options` draws only.
pub fn render_coverage_counts_of(
    render: &crate::render::Render,
    options: &EdgeOptions,
    photo: &PhotoFeatures,
    radii_px: &[f32],
) -> Option<(Vec<usize>, usize)> {
    edges_coverage_counts(&render.edge_map(options), render.origin, photo, radii_px)
}

/// The rendered edge pixels (all kinds) of `render` with a defined normal, in photo pixels, each with
/// whether it is covered within `radius_px` as [`oriented_coverage`] counts it.
pub fn render_covered_pixels(
    render: &crate::render::Render,
    photo: &PhotoFeatures,
    radius_px: f32,
) -> Vec<([u32; 2], bool)> {
    let edges = render.edge_map(&EdgeOptions::default());
    let [ox, oy] = render.origin;
    let mut out = Vec::new();
    for [x, y] in edges.pixels() {
        let Some(rn) = edge_normal(&edges, x, y) else {
            continue;
        };
        let (ix, iy) = (x + ox, y + oy);
        let covered =
            photo.distance.dist(ix, iy) <= radius_px && nearest_edge_agrees(photo, ix, iy, rn);
        out.push(([ix, iy], covered));
    }
    out
}

/// Whether the photo edge nearest to photo pixel (ix, iy) has a gradient along the rendered edge's
/// normal `rn` (|cos| ≥ [`MIN_NORMAL_COS`]): the orientation test of [`oriented_coverage`].
fn nearest_edge_agrees(photo: &PhotoFeatures, ix: u32, iy: u32, rn: Vector2) -> bool {
    let Some((ex, ey)) = photo.distance.nearest_edge(ix, iy) else {
        return false;
    };
    let gi = (ey * photo.width + ex) as usize;
    let (gx, gy) = (
        photo.gradients.gx.get(gi).copied().unwrap_or(0.0) as f64,
        photo.gradients.gy.get(gi).copied().unwrap_or(0.0) as f64,
    );
    let gn = (gx * gx + gy * gy).sqrt();
    gn > 1e-6 && (rn.x * gx + rn.y * gy).abs() / gn >= MIN_NORMAL_COS
}

/// [`render_coverage_counts`] of a render's edge map (all kinds) with its origin in the photo.
fn edges_coverage_counts(
    edges: &RenderedEdges,
    origin: [u32; 2],
    photo: &PhotoFeatures,
    radii_px: &[f32],
) -> Option<(Vec<usize>, usize)> {
    let [ox, oy] = origin;
    let mut hits = vec![0usize; radii_px.len()];
    let mut n = 0usize;
    for [x, y] in edges.pixels() {
        let Some(rn) = edge_normal(edges, x, y) else {
            continue;
        };
        n += 1;
        let (ix, iy) = (x + ox, y + oy);
        let d = photo.distance.dist(ix, iy);
        if !radii_px.iter().any(|&r| d <= r) {
            continue;
        }
        if nearest_edge_agrees(photo, ix, iy, rn) {
            for (h, &r) in hits.iter_mut().zip(radii_px) {
                if d <= r {
                    *h += 1;
                }
            }
        }
    }
    crate::work::add(crate::work::Kernel::CoverageLookups, n as u64);
    (n > 0).then_some((hits, n))
}

/// Refines `start` on the photo's edges (module docs), all iterations at once.
pub fn refine_pose(
    renderer: &mut Renderer,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    start: &Proposal,
    options: &RefineOptions,
) -> Result<RefineOutcome, ScoreError> {
    let mut r = Refiner::new(mesh, photo, start, options)?;
    while !r.step(renderer, mesh, photo)? {}
    Ok(r.finish(renderer, mesh, photo))
}

/// The result of [`quick_refine`]: the start's and the end's oriented coverage counts
/// ([`oriented_coverage_counts`]; `None` when nothing renders) and the end.
#[derive(Debug, Clone, PartialEq)]
pub struct QuickRefine {
    /// Covered rendered edge pixels per radius and rendered edge pixels with a normal, at the start.
    pub start_counts: Option<(Vec<usize>, usize)>,
    /// The last iterate (the start when the refinement left [`MAX_SIZE_CHANGE`] or could not begin).
    pub end: Proposal,
    /// The counts at the end (the start's when the end is the start).
    pub end_counts: Option<(Vec<usize>, usize)>,
}

/// A few refinement iterations for the screening of many candidates (the session's
/// [`SCREEN_ITERATIONS`](crate::session::SCREEN_ITERATIONS)): the schedule of `options` without
/// the per-iterate chamfer of [`refine_pose`] (the caller compares the start and the end by their
/// edge coverage at `radii_px`, both measured here: the start's from the first iteration's render),
/// so `options.max_iterations` + 1 renders in all.
pub fn quick_refine(
    renderer: &mut Renderer,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    start: &Proposal,
    options: &RefineOptions,
    radii_px: &'static [f32],
) -> Result<QuickRefine, ScoreError> {
    let mut r = Refiner::quick(mesh, photo, start, options, radii_px)?;
    while !r.step(renderer, mesh, photo)? {}
    Ok(r.finish_quick(renderer, mesh, photo))
}

/// [`refine_pose`] one iteration at a time ([`Refiner::step`]), so that a browser spends at most
/// one render–match–solve iteration per slice.
#[derive(Debug, Clone)]
pub struct Refiner {
    start: Proposal,
    options: RefineOptions,
    current: Proposal,
    radius: f64,
    tau: f32,
    best: Option<(f64, Proposal)>,
    cost_before: f64,
    start_diagonal: f64,
    termination: Option<Termination>,
    iterations: u32,
    edges: RenderedEdges,
    matches: Vec<Match>,
    /// Screening mode ([`quick_refine`]): no cost per iterate, and the start's coverage counts at
    /// these radii from the first iteration's render.
    quick: Option<&'static [f32]>,
    start_counts: Option<(Vec<usize>, usize)>,
    /// Screening mode: the iteration whose render also gives its iterate's coverage counts
    /// ([`Self::probe_at`]), and those counts with the iterate once it has run.
    probe_at: Option<u32>,
    probe: Option<(Proposal, Option<(Vec<usize>, usize)>)>,
}

impl Refiner {
    /// A refinement of `start` (the start's cost is measured by the first [`Self::step`]).
    pub fn new(
        mesh: &Mesh,
        photo: &PhotoFeatures,
        start: &Proposal,
        options: &RefineOptions,
    ) -> Result<Self, ScoreError> {
        start.camera(photo.width, photo.height)?;
        let tau = options.initial_radius_px as f32;
        Ok(Self {
            start: *start,
            options: *options,
            current: *start,
            radius: options.initial_radius_px.max(options.final_radius_px),
            tau,
            best: None,
            // Measured by the first iteration, from its render of the start.
            cost_before: f64::NAN,
            start_diagonal: diagonal(mesh, start, photo.width, photo.height).unwrap_or(0.0),
            termination: None,
            iterations: 0,
            edges: RenderedEdges {
                width: 0,
                height: 0,
                data: Vec::new(),
            },
            matches: Vec::new(),
            quick: None,
            start_counts: None,
            probe_at: None,
            probe: None,
        })
    }

    /// A screening refinement ([`Self::quick`]) whose iteration `it` (counted from 0, the start's)
    /// also measures the coverage counts of the iterate it renders, for [`Self::take_probe`]: the
    /// screening can judge a candidate half-way without a render of its own. Only an iteration that
    /// renders every edge kind at full resolution measures (not the first
    /// [`RefineOptions::silhouette_iterations`] after the start, nor the coarse ones).
    pub fn probe_at(mut self, it: u32) -> Self {
        self.probe_at = Some(it);
        self
    }

    /// The iterate [`Self::probe_at`]'s iteration rendered and its coverage counts, once it has
    /// run (then `None` again).
    pub fn take_probe(&mut self) -> Option<(Proposal, Option<(Vec<usize>, usize)>)> {
        self.probe.take()
    }

    /// [`quick_refine`] one iteration per [`Self::step`] (the session's screening, so that no
    /// slice holds all its renders); end it with [`Self::finish_quick`].
    pub fn quick(
        mesh: &Mesh,
        photo: &PhotoFeatures,
        start: &Proposal,
        options: &RefineOptions,
        radii_px: &'static [f32],
    ) -> Result<Self, ScoreError> {
        let mut r = Self::new(mesh, photo, start, options)?;
        r.quick = Some(radii_px);
        Ok(r)
    }

    /// The outcome of a [`Self::quick`] refinement (after [`Self::step`] returned true): one more
    /// render, for the end's coverage, when the end is a new local pose.
    pub fn finish_quick(
        mut self,
        renderer: &mut Renderer,
        mesh: &Mesh,
        photo: &PhotoFeatures,
    ) -> QuickRefine {
        let start_counts = self.start_counts.take();
        let (start, end) = (self.start, self.current);
        let radii = self.quick.unwrap_or(&[]);
        if end == start || !self.local(mesh, &end, photo.width, photo.height) {
            return QuickRefine {
                end_counts: start_counts.clone(),
                start_counts,
                end: start,
            };
        }
        let end_counts = oriented_coverage_counts(renderer, mesh, photo, &end, radii);
        QuickRefine {
            start_counts,
            end,
            end_counts,
        }
    }

    /// The outcome of a [`Self::quick`] refinement stopped after its probe ([`Self::take_probe`]):
    /// the probed iterate is the end, with the counts its probe measured (no render).
    pub fn finish_quick_at(
        mut self,
        end: Proposal,
        end_counts: Option<(Vec<usize>, usize)>,
    ) -> QuickRefine {
        let start_counts = self.start_counts.take();
        if end == self.start {
            return QuickRefine {
                end_counts: start_counts.clone(),
                start_counts,
                end,
            };
        }
        QuickRefine {
            start_counts,
            end,
            end_counts,
        }
    }

    /// Whether `c` stays local: its projected diagonal within [`MAX_SIZE_CHANGE`] of the start's.
    fn local(&self, mesh: &Mesh, c: &Proposal, w: u32, h: u32) -> bool {
        let d0 = self.start_diagonal;
        diagonal(mesh, c, w, h)
            .is_some_and(|d| d <= d0 * MAX_SIZE_CHANGE && d * MAX_SIZE_CHANGE >= d0)
    }

    /// Whether the refinement has stopped.
    pub fn is_finished(&self) -> bool {
        self.termination.is_some()
    }

    /// Whether no iteration is left to run: stopped, or its last iteration run (the next
    /// [`Self::step`] would only note that).
    pub fn is_spent(&self) -> bool {
        self.termination.is_some() || self.iterations >= self.options.max_iterations
    }

    /// Iterations run so far.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    /// The current iterate.
    pub fn current(&self) -> &Proposal {
        &self.current
    }

    fn stop(&mut self, why: Termination) -> Result<bool, ScoreError> {
        self.termination = Some(why);
        Ok(true)
    }

    /// One render–match–solve iteration; true when the refinement has stopped.
    pub fn step(
        &mut self,
        renderer: &mut Renderer,
        mesh: &Mesh,
        photo: &PhotoFeatures,
    ) -> Result<bool, ScoreError> {
        if self.termination.is_some() {
            return Ok(true);
        }
        if self.iterations >= self.options.max_iterations {
            return self.stop(Termination::MaxIterations);
        }
        let (w, h) = (photo.width, photo.height);
        let options = self.options;
        let it = self.iterations;
        crate::work::add(crate::work::Kernel::LmIterations, 1);
        self.iterations += 1;
        let current = self.current;
        if !self.local(mesh, &current, w, h) {
            return self.stop(Termination::MaxIterations);
        }
        let cam = current.camera(w, h)?;
        let Some(roi) = window(mesh, &current, w, h) else {
            return self.stop(Termination::NothingRendered);
        };
        let coarse = it >= 1 && it <= options.coarse_iterations;
        let frame = if coarse {
            Frame::half(&cam, roi)
        } else {
            Frame::full(&cam, roi)
        };
        let render = renderer.render_with(mesh, &frame.camera, &super::window_render(frame.roi));
        // Coarse to fine: the silhouette alone first (unambiguous), then creases and depth edges.
        let silhouette_only = it < options.silhouette_iterations;
        let silhouette_options = EdgeOptions {
            creases: false,
            depth: false,
            ..EdgeOptions::default()
        };
        // The whole map is needed for the cost (or the screening's start counts); a silhouette-only
        // iteration that needs neither computes just the silhouette.
        let full_needed = !silhouette_only || (self.quick.is_none() && !coarse) || it == 0;
        let all_kinds = EdgeOptions::default();
        render.edge_map_into(
            if full_needed {
                &all_kinds
            } else {
                &silhouette_options
            },
            &mut self.edges,
        );
        if let Some(radii) = self.quick {
            if it == 0 {
                self.start_counts = edges_coverage_counts(&self.edges, render.origin, photo, radii);
            } else if self.probe_at == Some(it) && full_needed && !silhouette_only && !coarse {
                let counts = edges_coverage_counts(&self.edges, render.origin, photo, radii);
                self.probe = Some((current, counts));
            }
        } else if !coarse {
            // The iterate's cost, from the render (and the edge map) the matching uses.
            let cost = edges_cost(&self.edges, render.origin, photo, self.tau);
            if it == 0 {
                self.cost_before = cost.unwrap_or(f64::NAN);
            }
            if let Some(cost) = cost
                && self.best.is_none_or(|(b, _)| cost < b)
            {
                self.best = Some((cost, current));
            }
        }
        if silhouette_only && full_needed {
            // The silhouette flags do not depend on the other kinds (render::edges), so the
            // silhouette-only map is the whole map's silhouette bits.
            for v in &mut self.edges.data {
                *v &= RenderedEdges::SILHOUETTE;
            }
        }
        let edges = &self.edges;
        let pixels = edges.pixels();
        if pixels.is_empty() {
            return self.stop(Termination::NothingRendered);
        }
        let [ox, oy] = render.origin;
        let radius = self.radius;
        // Matches.
        let stride = pixels.len().div_ceil(options.max_points.max(1)).max(1);
        let k = cam.intrinsics;
        let matches = &mut self.matches;
        matches.clear();
        for &[x, y] in pixels.iter().step_by(stride) {
            let Some(z) = render.depth_at(x, y) else {
                continue;
            };
            let Some(rn) = edge_normal(edges, x, y) else {
                continue;
            };
            let pixel = frame.to_photo(Intrinsics::pixel_centre(x + ox, y + oy));
            let Some((edge, normal)) = search_along_normal(photo, &pixel, &rn, radius) else {
                continue;
            };
            matches.push(Match {
                x_cam: k.back_project(&pixel, z as f64),
                edge,
                normal,
            });
        }
        if matches.len() < 12 {
            return self.stop(Termination::TooFewMatches);
        }
        let matches = &self.matches;
        // Levenberg–Marquardt on the fixed matches.
        let centre_model = mesh.bounds().centre();
        let n_params = if options.refine_focal { 7 } else { 6 };
        let centre = current.pose.apply(&centre_model).coords;
        let robust_cost = |cand: &Proposal| -> f64 {
            let kk = Intrinsics {
                focal_px: cand.focal_px,
                ..k
            };
            matches
                .iter()
                .map(|m| {
                    // X' for this candidate: the model point re-posed.
                    let xp = cand.pose.apply(&current.pose.unapply(&m.x_cam));
                    if !(xp.z > 0.0) {
                        return HUBER_PX * 100.0;
                    }
                    let r = m.normal.dot(&(kk.project_unchecked(&xp) - m.edge)).abs();
                    if r <= HUBER_PX {
                        0.5 * r * r
                    } else {
                        HUBER_PX * (r - 0.5 * HUBER_PX)
                    }
                })
                .sum()
        };
        let mut hmat = SMatrix::<f64, 7, 7>::zeros();
        let mut grad = SVector::<f64, 7>::zeros();
        for m in matches {
            let (r, j) = residual_jacobian(&m.x_cam, &centre, &k, &m.edge, &m.normal);
            let wgt = huber(r);
            let jv = SVector::<f64, 7>::from_row_slice(&j);
            hmat += jv * jv.transpose() * wgt;
            grad += jv * (wgt * r);
        }
        let e0 = robust_cost(&current);
        let mut lambda = 1e-3;
        let mut moved = None;
        for _ in 0..6 {
            let mut a = hmat;
            for d in 0..7 {
                a[(d, d)] += lambda * hmat[(d, d)].max(1e-9);
            }
            if n_params == 6 {
                for d in 0..7 {
                    a[(6, d)] = 0.0;
                    a[(d, 6)] = 0.0;
                }
                a[(6, 6)] = 1.0;
            }
            let mut b = -grad;
            if n_params == 6 {
                b[6] = 0.0;
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&b)) else {
                lambda *= 10.0;
                continue;
            };
            let delta: [f64; 7] = std::array::from_fn(|i| step[i]);
            let next = apply_step(&current, &centre, &delta, options.refine_focal);
            if robust_cost(&next) < e0 {
                let size = (delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]).sqrt()
                    + (delta[3] * delta[3] + delta[4] * delta[4] + delta[5] * delta[5]).sqrt()
                        / centre.z.abs().max(1e-9)
                    + delta[6].abs();
                moved = Some((next, size));
                break;
            }
            lambda *= 10.0;
        }
        let at_final = radius <= options.final_radius_px + 1e-9 && !silhouette_only;
        self.radius = (radius * options.radius_decay).max(options.final_radius_px);
        match moved {
            Some((next, size)) => {
                self.current = next;
                if size < options.min_step && at_final {
                    return self.stop(Termination::Converged);
                }
            }
            None if at_final => return self.stop(Termination::Converged),
            None => {}
        }
        Ok(false)
    }

    /// The outcome: the best iterate (module docs). Call after [`Self::step`] returned true (or to
    /// stop early).
    pub fn finish(
        mut self,
        renderer: &mut Renderer,
        mesh: &Mesh,
        photo: &PhotoFeatures,
    ) -> RefineOutcome {
        let (w, h) = (photo.width, photo.height);
        let current = self.current;
        // Score the last iterate too.
        if self.local(mesh, &current, w, h)
            && let Some(cost) = full_cost(renderer, mesh, photo, &current, self.tau)
            && self.best.is_none_or(|(b, _)| cost < b)
        {
            self.best = Some((cost, current));
        }
        if self.best.is_none() {
            self.best =
                full_cost(renderer, mesh, photo, &self.start, self.tau).map(|c| (c, self.start));
        }
        let (cost_after, candidate) = self.best.unwrap_or((f64::NAN, self.start));
        RefineOutcome {
            candidate,
            cost_before: self.cost_before,
            cost_after,
            iterations: self.iterations,
            termination: self.termination.unwrap_or(Termination::MaxIterations),
        }
    }
}

/// [`refine_pose`], then the better of the start and the refined pose by the learnt global score
/// (Eq. 1 through `svm` on [`GlobalScorer::features`]): the edge cost alone can prefer a pose that
/// lies on background clutter, the SVM score ranks poses far better (see the report of
/// `finepose train svm`). Returns the outcome and the kept candidate's score.
#[allow(
    clippy::too_many_arguments,
    reason = "refine_pose's inputs plus the scorer, the SVM and the correspondence count of Eq. 1"
)]
pub fn refine_and_keep_better(
    renderer: &mut Renderer,
    scorer: &mut GlobalScorer,
    svm: &LinearSvm,
    mesh: &Mesh,
    photo: &PhotoFeatures,
    start: &Proposal,
    good_correspondences: u32,
    options: &RefineOptions,
) -> Result<(RefineOutcome, f64), ScoreError> {
    let mut out = refine_pose(renderer, mesh, photo, start, options)?;
    let s0 = svm.score(&scorer.features(mesh, photo, start, good_correspondences)?)?;
    let s1 = svm.score(&scorer.features(mesh, photo, &out.candidate, good_correspondences)?)?;
    if s1 >= s0 {
        Ok((out, s1))
    } else {
        out.candidate = *start;
        out.cost_after = out.cost_before;
        Ok((out, s0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::camera::ModelToCamera;
    use crate::geometry::{Matrix3, Vector3 as V3};

    #[test]
    fn the_normal_search_skips_nearer_edges_of_another_direction() {
        // A horizontal edge (gradient along y) on row 20 from x = 27 to 35, and a vertical edge
        // (gradient along x) on column 40.
        let (w, h) = (64u32, 48u32);
        let mut data = vec![0u8; (w * h) as usize];
        let (mut gx, mut gy) = (vec![0f32; data.len()], vec![0f32; data.len()]);
        for x in 27..=35 {
            let i = (20 * w + x) as usize;
            data[i] = 1;
            gy[i] = 50.0;
        }
        for y in 0..h {
            let i = (y * w + 40) as usize;
            data[i] = 1;
            gx[i] = -50.0;
        }
        let edges = EdgeMap::from_raw(w, h, data).unwrap();
        let from = Point2::new(26.5, 20.5);
        let (edge, normal) =
            search_edges_along(&edges, &gx, &gy, &from, &Vector2::new(1.0, 0.0), 24.0)
                .expect("the vertical edge");
        assert_eq!((edge.x, edge.y), (40.5, 20.5));
        assert_eq!((normal.x, normal.y), (-1.0, 0.0));
        // Along the vertical, the horizontal edge is the match (from below: the search goes both ways).
        let (edge, _) = search_edges_along(
            &edges,
            &gx,
            &gy,
            &Point2::new(30.5, 26.5),
            &Vector2::new(0.0, 1.0),
            24.0,
        )
        .expect("the horizontal edge");
        assert_eq!((edge.x, edge.y), (30.5, 20.5));
        // Nothing within a radius that does not reach the vertical edge.
        assert!(
            search_edges_along(&edges, &gx, &gy, &from, &Vector2::new(1.0, 0.0), 12.0).is_none()
        );
    }

    #[test]
    fn a_half_resolution_pixel_maps_to_where_the_photo_sees_the_point() {
        // Odd and even sides: the half camera's principal point is not the photo's halved when a
        // side is odd, and the mapping goes through both.
        for (w, h) in [(640, 480), (641, 427), (99, 1)] {
            let k = Intrinsics::new(700.0, w, h).unwrap();
            let pose =
                ModelToCamera::new(exp_so3(&V3::new(0.1, 0.3, -0.2)), V3::new(0.05, -0.1, 3.0))
                    .unwrap();
            let cam = Camera {
                intrinsics: k,
                pose,
            };
            let frame = Frame::half(&cam, [10, 20, w.min(101), h.min(77)]);
            let half = frame.camera.intrinsics;
            assert_eq!((half.width, half.height), (w.div_ceil(2), h.div_ceil(2)));
            assert!(frame.roi[2] <= half.width && frame.roi[3] <= half.height);
            assert_eq!([frame.roi[0], frame.roi[1]], [5, 10]);
            for p in [Point3::new(0.3, -0.2, 0.1), Point3::new(-0.4, 0.25, -0.3)] {
                let x = pose.apply(&p);
                let full = k.project(&x).unwrap();
                let mapped = frame.to_photo(half.project(&x).unwrap());
                assert!(
                    (full - mapped).norm() < 1e-9,
                    "{w} × {h}: {full} vs {mapped}"
                );
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let k = Intrinsics::new(650.0, 640, 480).unwrap();
        let pose = ModelToCamera::new(exp_so3(&V3::new(0.2, -0.4, 0.1)), V3::new(0.1, -0.05, 2.5))
            .unwrap();
        let cand = Proposal {
            pose,
            focal_px: k.focal_px,
        };
        let xm = Point3::new(0.2, 0.3, -0.1);
        let centre = pose.apply(&Point3::new(0.0, 0.2, 0.0)).coords;
        let edge = Point2::new(300.0, 200.0);
        let normal = Vector2::new(0.6, -0.8);
        let x = pose.apply(&xm);
        let (r0, j) = residual_jacobian(&x, &centre, &k, &edge, &normal);
        let res = |d: &[f64; 7]| {
            let c = apply_step(&cand, &centre, d, true);
            let kk = Intrinsics {
                focal_px: c.focal_px,
                ..k
            };
            normal.dot(&(kk.project_unchecked(&c.pose.apply(&xm)) - edge))
        };
        assert!((res(&[0.0; 7]) - r0).abs() < 1e-9);
        for i in 0..7 {
            let h = 1e-6;
            let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
            a[i] = h;
            b[i] = -h;
            let num = (res(&a) - res(&b)) / (2.0 * h);
            assert!(
                (num - j[i]).abs() < 1e-4 * (1.0 + num.abs()),
                "parameter {i}: numeric {num}, analytic {}",
                j[i]
            );
        }
        let _ = Matrix3::identity();
    }
}
