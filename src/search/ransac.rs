//! Algorithm 1 (docs/METHOD.md, "Search and learning"): RANSAC over scored 2D↔3D correspondences.
//!
//! One iteration: pick a random 3D interest point and one of its detections; up to
//! [`SearchConfig::extra_correspondences`] times add a random detection of a *different* 3D point
//! that agrees with those chosen — with the current solution once ≥ 4 are chosen, else with the seed
//! pose's predicted layout (the seed translated so that the first point lands on its detection), else
//! any; solve the pose ([`crate::geometry::pnp`]); gather every 3D point's best-agreeing detection
//! within [`SearchConfig::inlier_radius_px`] and every image line whose both projected end points lie
//! within [`SearchConfig::line_radius_px`]; re-estimate by Levenberg–Marquardt on D (Eq. 4, points and
//! lines, Huber); gather again. A candidate equal to an earlier one by Eq. 9 (below
//! [`SearchConfig::duplicate_threshold`]) replaces it only if it is better (more inliers, then lower D).
//!
//! **Voting** (with a seed pose; an addition to the paper's sampling, after the implicit shape
//! model of Leibe, Leonardis and Schiele, IJCV 2008): under the seed's rotation each detection of a
//! point predicts where the model's centre projects (its pixel minus the point's offset from the
//! centre in the seed's projection). Detections of one object agree on that centre up to the seed's
//! rotation error; clutter does not. The distinct points voting in each cell of a grid (cell = half
//! the seed agreement tolerance) are counted, the strongest peaks kept
//! ([`SearchConfig::vote_peaks`]), and each iteration draws from one peak's detections (round robin),
//! so a sample is mostly inliers even when one detection in thirty is correct. Inliers are still
//! gathered from every detection.
//!
//! The search is resumable ([`Search::step`]) so a browser can run a slice per frame; it owns its
//! seeded [`Pcg32`], so the same seed gives the same candidates natively and in wasm.
//!
//! Length: about 750 lines of code (the search and its resumable steps) and its tests after them.

use crate::geometry::camera::{Intrinsics, ModelToCamera};
use crate::geometry::lm::{LineMatch, LmOptions, PointMatch, Robust, Termination, d_cost, refine};
use crate::geometry::pnp::{FocalRange, PoseError, focal_sweep_start, solve_pnp};
use crate::geometry::{Point2, Point3, Real};
use crate::rng::Pcg32;

use super::pose_distance;

/// One scored detection of a 3D interest point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correspondence {
    /// Id of the 3D interest point (several correspondences may share it).
    pub point: usize,
    /// The interest point, model coordinates (metres).
    pub model_xyz: Point3,
    /// The detection, pixels.
    pub pixel: Point2,
    /// The detector's score (higher is better; not used by the geometry, carried for L).
    pub score: Real,
}

/// Whether the focal length is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FocalMode {
    /// Known focal length, pixels.
    Known(Real),
    /// Unknown, searched in this range.
    Unknown(FocalRange),
}

/// The image the correspondences live in, and its focal mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchCamera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length, known or a range.
    pub focal: FocalMode,
}

/// Parameters of the search. Use `SearchConfig::default()` and the setters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchConfig {
    /// Stop after this many distinct candidates. Default: 2000.
    pub max_candidates: usize,
    /// Stop after this many iterations (samples). Default: 50 000.
    pub max_iterations: usize,
    /// A point correspondence agrees with a pose within this reprojection distance, pixels. Default: 4.
    pub inlier_radius_px: Real,
    /// An image line agrees when both projected end points are this close, pixels. Default: 4.
    pub line_radius_px: Real,
    /// Fewest inlier 3D points for a candidate. Default: 5.
    pub min_inliers: usize,
    /// Correspondences added to the first one (Algorithm 1: 5). Default: 5.
    pub extra_correspondences: usize,
    /// Random draws tried for each added correspondence. Default: 20.
    pub draws_per_addition: usize,
    /// With a seed pose, an added detection agrees when within this fraction of the model's projected
    /// diagonal of the seed's prediction. Default: 0.15.
    pub seed_agreement: Real,
    /// Candidates closer than this by Eq. 9 are duplicates. Default: 0.01.
    pub duplicate_threshold: Real,
    /// Robust loss of the LM polish. Default: Huber at 2 px.
    pub robust: Robust,
    /// With a seed pose, the most centre-vote peaks whose detections are sampled (module docs,
    /// "Voting"); 0 samples from all detections. Default: 8.
    pub vote_peaks: usize,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            max_candidates: 2000,
            max_iterations: 50_000,
            inlier_radius_px: 4.0,
            line_radius_px: 4.0,
            min_inliers: 5,
            extra_correspondences: 5,
            draws_per_addition: 20,
            seed_agreement: 0.15,
            duplicate_threshold: 0.01,
            robust: Robust::Huber { scale_px: 2.0 },
            vote_peaks: 8,
        }
    }
}

impl SearchConfig {
    /// Distinct candidates to stop at. Default: 2000.
    #[must_use]
    pub fn max_candidates(mut self, n: usize) -> Self {
        self.max_candidates = n;
        self
    }
    /// Iterations to stop at. Default: 50 000.
    #[must_use]
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    /// Inlier radius, pixels. Default: 4.
    #[must_use]
    pub fn inlier_radius_px(mut self, r: Real) -> Self {
        self.inlier_radius_px = r;
        self
    }
    /// Fewest inlier points. Default: 5.
    #[must_use]
    pub fn min_inliers(mut self, n: usize) -> Self {
        self.min_inliers = n;
        self
    }
    /// Duplicate threshold on Eq. 9. Default: 0.01.
    #[must_use]
    pub fn duplicate_threshold(mut self, t: Real) -> Self {
        self.duplicate_threshold = t;
        self
    }
}

/// Why a search could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// Fewer than four distinct 3D points have detections.
    #[error("the search needs detections of at least 4 distinct 3D points, but only {0} have any")]
    TooFewPoints(usize),
    /// A correspondence or line holds a NaN or infinity.
    #[error("a correspondence or line holds a NaN or infinite number")]
    NotFinite,
    /// The camera is unusable.
    #[error("the image size or focal length is invalid: {0}")]
    Camera(String),
    /// The focal range is unusable.
    #[error(transparent)]
    Pose(#[from] PoseError),
}

/// A candidate pose with its support.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The pose (model to camera).
    pub pose: ModelToCamera,
    /// The focal length, pixels.
    pub focal_px: Real,
    /// Indices (into the search's correspondences) of the inliers, at most one per 3D point.
    pub inliers: Vec<usize>,
    /// Indices (into the search's lines) of the agreeing lines.
    pub lines: Vec<usize>,
    /// D of Eq. 4 over the inliers and lines, pixels.
    pub cost: Real,
    /// How the LM polish ended.
    pub termination: Termination,
}

impl Candidate {
    /// Better = more inlier points, then lower D.
    fn better_than(&self, other: &Candidate) -> bool {
        self.inliers.len() > other.inliers.len()
            || (self.inliers.len() == other.inliers.len() && self.cost < other.cost)
    }
}

/// The resumable candidate generator of Algorithm 1.
#[derive(Debug, Clone)]
pub struct Search {
    correspondences: Vec<Correspondence>,
    /// Correspondence indices grouped by 3D point id.
    groups: Vec<Vec<usize>>,
    lines: Vec<LineMatch>,
    seed: Option<ModelToCamera>,
    camera: SearchCamera,
    /// Points for Eq. 9 (model frame).
    vertices: Vec<Point3>,
    config: SearchConfig,
    rng: Pcg32,
    candidates: Vec<Candidate>,
    /// Sampling pools (module docs, "Voting"): correspondence indices grouped by 3D point; empty
    /// when every iteration samples from [`Self::groups`].
    pools: Vec<Vec<Vec<usize>>>,
    /// Eq. 9 denominators `Σᵢ ‖E Xᵢ‖` of the candidates, cached for the duplicate test.
    denominators: Vec<Real>,
    iterations: usize,
}

impl Search {
    /// A search over `correspondences` (several per 3D point allowed) and optional `lines` (3D
    /// segments matched to image lines), from an optional `seed` pose, in `camera`. `vertices` are the
    /// model points Eq. 9 is computed on (the correspondences' points when empty).
    pub fn new(
        correspondences: Vec<Correspondence>,
        lines: Vec<LineMatch>,
        seed: Option<ModelToCamera>,
        camera: SearchCamera,
        vertices: Vec<Point3>,
        config: SearchConfig,
        rng: Pcg32,
    ) -> Result<Self, SearchError> {
        let finite = |p: &Point3| p.iter().all(|x| x.is_finite());
        if !correspondences
            .iter()
            .all(|c| finite(&c.model_xyz) && c.pixel.iter().all(|x| x.is_finite()))
            || !lines.iter().all(|l| {
                finite(&l.model_a) && finite(&l.model_b) && l.theta.is_finite() && l.rho.is_finite()
            })
        {
            return Err(SearchError::NotFinite);
        }
        match camera.focal {
            FocalMode::Known(f) => {
                Intrinsics::new(f, camera.width, camera.height)
                    .map_err(|e| SearchError::Camera(e.to_string()))?;
            }
            FocalMode::Unknown(r) => {
                FocalRange::new(r.min_px, r.max_px)?;
                Intrinsics::new(r.min_px, camera.width, camera.height)
                    .map_err(|e| SearchError::Camera(e.to_string()))?;
            }
        }
        let mut ids: Vec<usize> = correspondences.iter().map(|c| c.point).collect();
        ids.sort_unstable();
        ids.dedup();
        if ids.len() < 4 {
            return Err(SearchError::TooFewPoints(ids.len()));
        }
        let mut groups = vec![Vec::new(); ids.len()];
        for (i, c) in correspondences.iter().enumerate() {
            if let Ok(g) = ids.binary_search(&c.point) {
                groups[g].push(i);
            }
        }
        let vertices = if vertices.is_empty() {
            groups
                .iter()
                .filter_map(|g| g.first().map(|&i| correspondences[i].model_xyz))
                .collect()
        } else {
            vertices
        };
        let mut search = Self {
            correspondences,
            groups,
            lines,
            seed,
            camera,
            vertices,
            config,
            rng,
            candidates: Vec::new(),
            pools: Vec::new(),
            denominators: Vec::new(),
            iterations: 0,
        };
        search.pools = search.vote_pools();
        Ok(search)
    }

    /// The seed translated so that model point `anchor` lands on `pixel`, and the agreement
    /// tolerance in pixels for the layout it predicts (a fraction of its projected diagonal).
    fn anchored_seed(
        &self,
        seed: &ModelToCamera,
        anchor: &Point3,
        pixel: &Point2,
    ) -> (ModelToCamera, Real) {
        let k = self.intrinsics(self.nominal_focal());
        let anchored = seed.shifted_to_pixel(&k, anchor, pixel);
        let (mut lo, mut hi) = (
            Point2::new(Real::INFINITY, Real::INFINITY),
            Point2::new(Real::NEG_INFINITY, Real::NEG_INFINITY),
        );
        for x in &self.vertices {
            if let Some(p) = k.project(&anchored.apply(x)) {
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
        }
        let diag = if lo.x <= hi.x { (hi - lo).norm() } else { 0.0 };
        (
            anchored,
            (self.config.seed_agreement * diag).max(2.0 * self.config.inlier_radius_px),
        )
    }

    /// The sampling pools of the centre votes (module docs, "Voting").
    fn vote_pools(&self) -> Vec<Vec<Vec<usize>>> {
        let Some(seed) = self.seed else {
            return Vec::new();
        };
        if self.config.vote_peaks == 0 || self.vertices.is_empty() {
            return Vec::new();
        }
        let k = self.intrinsics(self.nominal_focal());
        let n = self.vertices.len() as Real;
        let centre = Point3::from(
            self.vertices
                .iter()
                .fold(Point3::origin().coords, |a, v| a + v.coords)
                / n,
        );
        let Some(pc) = k.project(&seed.apply(&centre)) else {
            return Vec::new();
        };
        let (_, tol) = self.anchored_seed(&seed, &centre, &pc);
        let cell = (0.5 * tol).max(1.0);
        // The grid spans the image and half an image beyond each side (a centre may lie outside).
        let (w, h) = (self.camera.width as Real, self.camera.height as Real);
        let (x0, y0) = (-0.5 * w, -0.5 * h);
        let (nx, ny) = (
            ((2.0 * w) / cell).ceil() as usize + 1,
            ((2.0 * h) / cell).ceil() as usize + 1,
        );
        let mut votes: Vec<(usize, usize, Point2)> = Vec::with_capacity(self.correspondences.len());
        for (i, c) in self.correspondences.iter().enumerate() {
            let Some(p) = k.project(&seed.apply(&c.model_xyz)) else {
                continue;
            };
            let v = c.pixel - (p - pc);
            let (bx, by) = ((v.x - x0) / cell, (v.y - y0) / cell);
            if bx < 0.0 || by < 0.0 || bx >= nx as Real || by >= ny as Real {
                continue;
            }
            votes.push((by as usize * nx + bx as usize, i, Point2::new(v.x, v.y)));
        }
        // Distinct points per cell, then summed over each cell's 3 × 3 neighbourhood.
        let mut keyed: Vec<(usize, usize)> = votes
            .iter()
            .map(|&(b, i, _)| (b, self.correspondences[i].point))
            .collect();
        keyed.sort_unstable();
        keyed.dedup();
        let mut count = vec![0u32; nx * ny];
        for &(b, _) in &keyed {
            count[b] += 1;
        }
        let mut smooth = vec![0u32; nx * ny];
        for y in 0..ny {
            for x in 0..nx {
                let mut s = 0;
                for yy in y.saturating_sub(1)..(y + 2).min(ny) {
                    for xx in x.saturating_sub(1)..(x + 2).min(nx) {
                        s += count[yy * nx + xx];
                    }
                }
                smooth[y * nx + x] = s;
            }
        }
        let mut cells: Vec<usize> = (0..nx * ny)
            .filter(|&b| smooth[b] as usize >= self.config.min_inliers)
            .collect();
        cells.sort_by(|&a, &b| smooth[b].cmp(&smooth[a]).then(a.cmp(&b)));
        let mut pools = Vec::new();
        let mut taken: Vec<(usize, usize)> = Vec::new();
        for b in cells {
            if pools.len() >= self.config.vote_peaks {
                break;
            }
            let (bx, by) = (b % nx, b / nx);
            if taken
                .iter()
                .any(|&(tx, ty)| tx.abs_diff(bx) <= 2 && ty.abs_diff(by) <= 2)
            {
                continue;
            }
            taken.push((bx, by));
            let q = Point2::new(
                x0 + (bx as Real + 0.5) * cell,
                y0 + (by as Real + 0.5) * cell,
            );
            let mut members: Vec<usize> = votes
                .iter()
                .filter(|v| (v.2 - q).norm() <= tol)
                .map(|v| v.1)
                .collect();
            members.sort_by_key(|&i| (self.correspondences[i].point, i));
            let mut pool: Vec<Vec<usize>> = Vec::new();
            let mut last = usize::MAX;
            for i in members {
                let p = self.correspondences[i].point;
                if p != last {
                    pool.push(Vec::new());
                    last = p;
                }
                if let Some(g) = pool.last_mut() {
                    g.push(i);
                }
            }
            if pool.len() >= self.config.min_inliers.max(4) {
                pools.push(pool);
            }
        }
        pools
    }

    /// Run at most `max_iterations` more iterations; true when the search is finished (enough
    /// candidates or the iteration budget spent).
    pub fn step(&mut self, max_iterations: usize) -> bool {
        for _ in 0..max_iterations {
            if self.is_finished() {
                break;
            }
            self.iterations += 1;
            if let Some(c) = self.iteration() {
                self.insert(c);
            }
        }
        self.is_finished()
    }

    /// Whether the search has stopped.
    pub fn is_finished(&self) -> bool {
        self.candidates.len() >= self.config.max_candidates
            || self.iterations >= self.config.max_iterations
    }

    /// The distinct candidates so far, in the order found.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// The candidates, consumed.
    pub fn into_candidates(self) -> Vec<Candidate> {
        self.candidates
    }

    /// The candidate with the most inliers (then the lowest D).
    pub fn best(&self) -> Option<&Candidate> {
        self.candidates
            .iter()
            .fold(None, |b: Option<&Candidate>, c| match b {
                Some(b) if !c.better_than(b) => Some(b),
                _ => Some(c),
            })
    }

    /// Iterations run so far.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// The correspondences, as given.
    pub fn correspondences(&self) -> &[Correspondence] {
        &self.correspondences
    }

    fn insert(&mut self, c: Candidate) {
        let threshold = self.config.duplicate_threshold;
        // Lower bound of Eq. 9 from the centroid: Σ‖ΔXᵢ‖ ≥ N‖Δc̄‖ (triangle inequality).
        let n = self.vertices.len().max(1) as Real;
        let centroid = Point3::from(
            self.vertices
                .iter()
                .fold(Point3::origin().coords, |a, v| a + v.coords)
                / n,
        );
        let denominator = |pose: &ModelToCamera| -> Real {
            self.vertices
                .iter()
                .map(|x| pose.apply(x).coords.norm())
                .sum()
        };
        for i in 0..self.candidates.len() {
            let old = &self.candidates[i];
            let lower = n * (c.pose.apply(&centroid) - old.pose.apply(&centroid)).norm()
                / self.denominators[i];
            if lower >= threshold || pose_distance(&self.vertices, &old.pose, &c.pose) >= threshold
            {
                continue;
            }
            if c.better_than(old) {
                self.denominators[i] = denominator(&c.pose);
                self.candidates[i] = c;
            }
            return;
        }
        self.denominators.push(denominator(&c.pose));
        self.candidates.push(c);
    }

    fn intrinsics(&self, f: Real) -> Intrinsics {
        Intrinsics {
            focal_px: f,
            width: self.camera.width,
            height: self.camera.height,
        }
    }

    /// The focal length used for seed predictions and as LM start when f is unknown.
    fn nominal_focal(&self) -> Real {
        match self.camera.focal {
            FocalMode::Known(f) => f,
            FocalMode::Unknown(r) => (r.min_px * r.max_px).sqrt(),
        }
    }

    /// The pose of the `chosen` correspondences. With a known focal length: P3P and LM
    /// ([`solve_pnp`]). With an unknown one, the first solve of an iteration is the focal sweep
    /// alone ([`focal_sweep_start`], no LM: the agreement test of the next additions is coarse, and
    /// an LM follows), and each later one (a `start`, the solution on fewer of the chosen points)
    /// continues from there by LM over the pose and ln f instead of sweeping again: one sweep and
    /// no wasted LM per iteration instead of three sweeps with two LMs each. On the validation
    /// scenes (36, f unknown) sym AP@0.1 0.167/0.029 → 0.204/0.333, candidate search 9.4 → 4.1 s
    /// per image (median, loaded machine).
    fn solve(
        &self,
        chosen: &[usize],
        start: Option<(ModelToCamera, Real)>,
    ) -> Result<(ModelToCamera, Real), PoseError> {
        let m: Vec<PointMatch> = chosen.iter().map(|&i| self.point_match(i)).collect();
        match (self.camera.focal, start) {
            (FocalMode::Known(f), _) => {
                solve_pnp(&m, &self.intrinsics(f), Robust::None).map(|s| (s.pose, s.focal_px))
            }
            (FocalMode::Unknown(r), None) => {
                focal_sweep_start(&m, self.camera.width, self.camera.height, &r)
            }
            (FocalMode::Unknown(r), Some((pose, f))) => {
                let out = refine(
                    &m,
                    &[],
                    &pose,
                    &self.intrinsics(f),
                    &LmOptions::default().free_focal(true),
                );
                match out.termination {
                    Termination::Converged | Termination::MaxIterations
                        if r.admits(out.focal_px) =>
                    {
                        Ok((out.pose, out.focal_px))
                    }
                    Termination::BehindCamera => Err(PoseError::NoSolution),
                    _ => Err(PoseError::DidNotConverge),
                }
            }
        }
    }

    fn point_match(&self, i: usize) -> PointMatch {
        let c = &self.correspondences[i];
        PointMatch {
            model_xyz: c.model_xyz,
            pixel: c.pixel,
        }
    }

    /// Reprojection error of correspondence `i`, or infinity when behind the camera.
    fn error(&self, i: usize, pose: &ModelToCamera, f: Real) -> Real {
        let c = &self.correspondences[i];
        match self.intrinsics(f).project(&pose.apply(&c.model_xyz)) {
            Some(p) => (p - c.pixel).norm(),
            None => Real::INFINITY,
        }
    }

    /// For each 3D point, its best detection if within the radius; and the agreeing lines.
    fn gather(&self, pose: &ModelToCamera, f: Real) -> (Vec<usize>, Vec<usize>) {
        let mut inliers = Vec::new();
        for g in &self.groups {
            let best = g.iter().map(|&i| (i, self.error(i, pose, f))).fold(
                (usize::MAX, Real::INFINITY),
                |b, x| if x.1 < b.1 { x } else { b },
            );
            if best.1 <= self.config.inlier_radius_px {
                inliers.push(best.0);
            }
        }
        let k = self.intrinsics(f);
        let lines = (0..self.lines.len())
            .filter(|&j| {
                let l = &self.lines[j];
                [l.model_a, l.model_b]
                    .iter()
                    .all(|x| match k.project(&pose.apply(x)) {
                        Some(p) => l.distance(&p).abs() <= self.config.line_radius_px,
                        None => false,
                    })
            })
            .collect();
        (inliers, lines)
    }

    /// A random detection of a random 3D point of the sampling pool `pool` (None: all groups) whose
    /// group is not excluded: (group index in that pool, correspondence index).
    fn random_pick(
        &mut self,
        pool: Option<usize>,
        exclude_groups: &[usize],
    ) -> Option<(usize, usize)> {
        let groups = match pool {
            Some(p) => &self.pools[p],
            None => &self.groups,
        };
        if exclude_groups.len() >= groups.len() {
            return None;
        }
        let g = loop {
            let g = self.rng.below(groups.len() as u32) as usize;
            if !exclude_groups.contains(&g) {
                break g;
            }
        };
        let group = &groups[g];
        let i = group[self.rng.below(group.len() as u32) as usize];
        Some((g, i))
    }

    /// One iteration of Algorithm 1; a candidate when it found a supported pose.
    fn iteration(&mut self) -> Option<Candidate> {
        // 1. A random 3D point and one of its detections (from one vote peak's pool, round robin).
        let pool = (!self.pools.is_empty()).then(|| self.iterations % self.pools.len());
        let (g0, i0) = self.random_pick(pool, &[])?;
        let mut chosen = vec![i0];
        let mut chosen_groups = vec![g0];
        // The seed translated so that the first point lands on its detection.
        let f_nominal = self.nominal_focal();
        let seed = self.seed.map(|s| {
            let c = &self.correspondences[i0];
            self.anchored_seed(&s, &c.model_xyz, &c.pixel)
        });
        // 2. Up to `extra` agreeing correspondences of other 3D points.
        let mut current: Option<(ModelToCamera, Real)> = None;
        for _ in 0..self.config.extra_correspondences {
            let mut added = false;
            for _ in 0..self.config.draws_per_addition.max(1) {
                let Some((g, i)) = self.random_pick(pool, &chosen_groups) else {
                    break;
                };
                let agrees = match (&current, &seed) {
                    (Some((p, f)), _) => self.error(i, p, *f) <= 2.0 * self.config.inlier_radius_px,
                    (None, Some((p, tol))) => self.error(i, p, f_nominal) <= *tol,
                    (None, None) => true,
                };
                if agrees {
                    chosen.push(i);
                    chosen_groups.push(g);
                    added = true;
                    break;
                }
            }
            if !added {
                break;
            }
            if chosen.len() >= 4 && chosen.len() < 1 + self.config.extra_correspondences {
                current = self.solve(&chosen, current).ok();
                current?;
            }
        }
        if chosen.len() < 4 {
            return None;
        }
        // 3. Solve with all chosen.
        let (pose, f) = self.solve(&chosen, current).ok()?;
        // 4. Gather, re-estimate with all (LM on Eq. 4, points and lines), gather again.
        let (mut inliers, mut lines) = self.gather(&pose, f);
        if inliers.len() < self.config.min_inliers.max(4) {
            return None;
        }
        let options = LmOptions::default()
            .free_focal(matches!(self.camera.focal, FocalMode::Unknown(_)))
            .robust(self.config.robust);
        let (mut pose, mut f) = (pose, f);
        let mut termination = Termination::Converged;
        for _ in 0..2 {
            let pts: Vec<PointMatch> = inliers.iter().map(|&i| self.point_match(i)).collect();
            let ls: Vec<LineMatch> = lines.iter().map(|&j| self.lines[j]).collect();
            let out = refine(&pts, &ls, &pose, &self.intrinsics(f), &options);
            if matches!(
                out.termination,
                Termination::Numerical | Termination::Underdetermined | Termination::BehindCamera
            ) {
                break;
            }
            if !(out.focal_px > 0.0 && out.focal_px.is_finite()) {
                break;
            }
            pose = out.pose;
            f = out.focal_px;
            termination = out.termination;
            let (again, again_lines) = self.gather(&pose, f);
            let same = again == inliers && again_lines == lines;
            inliers = again;
            lines = again_lines;
            if same {
                break;
            }
        }
        if inliers.len() < self.config.min_inliers.max(4) {
            return None;
        }
        let pts: Vec<PointMatch> = inliers.iter().map(|&i| self.point_match(i)).collect();
        let ls: Vec<LineMatch> = lines.iter().map(|&j| self.lines[j]).collect();
        let (cost, _) = d_cost(&pts, &ls, &pose, f, &self.intrinsics(f).principal());
        Some(Candidate {
            pose,
            focal_px: f,
            inliers,
            lines,
            cost,
            termination,
        })
    }
}

/// Run a search to the end in one call (native convenience; the page uses [`Search::step`]).
pub fn search_all(
    correspondences: Vec<Correspondence>,
    lines: Vec<LineMatch>,
    seed: Option<ModelToCamera>,
    camera: SearchCamera,
    vertices: Vec<Point3>,
    config: SearchConfig,
    rng: &mut Pcg32,
) -> Result<Vec<Candidate>, SearchError> {
    let mut s = Search::new(
        correspondences,
        lines,
        seed,
        camera,
        vertices,
        config,
        rng.clone(),
    )?;
    while !s.step(1024) {}
    *rng = s.rng.clone();
    Ok(s.into_candidates())
}

#[cfg(test)]
mod tests {
    //! In the style of OpenCV's `solvePnPRansac` accuracy tests: random poses and point sets, some
    //! near-planar, gross outliers and pixel noise, fixed seeds so the rates are stable.
    use super::*;
    use crate::geometry::{Vector3, exp_so3, rotation_angle_between};

    const W: u32 = 640;
    const H: u32 = 480;

    struct Scene {
        pose: ModelToCamera,
        focal: Real,
        corr: Vec<Correspondence>,
        points: Vec<Point3>,
    }

    /// 30 points in a 1 m box (a quarter of the scenes near-planar: 1 cm thick), 2.5–6 m away,
    /// 0.5 px Gaussian noise, `outliers` of the detections replaced by uniform pixels.
    fn scene(rng: &mut Pcg32, focal: Real, outliers: Real, detections_per_point: usize) -> Scene {
        let pose = ModelToCamera {
            rotation: exp_so3(
                &(Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize()
                    * rng.uniform(0.0, 3.1)),
            ),
            translation: Vector3::new(
                rng.uniform(-0.4, 0.4),
                rng.uniform(-0.3, 0.3),
                rng.uniform(2.5, 6.0),
            ),
        };
        let planar = rng.chance(0.25);
        let k = Intrinsics::new(focal, W, H).unwrap();
        let points: Vec<Point3> = (0..30)
            .map(|_| {
                Point3::new(
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                    if planar {
                        rng.uniform(-0.005, 0.005)
                    } else {
                        rng.uniform(-0.5, 0.5)
                    },
                )
            })
            .collect();
        let mut corr = Vec::new();
        for (id, x) in points.iter().enumerate() {
            let truth = k.project_unchecked(&pose.apply(x));
            for d in 0..detections_per_point {
                let pixel = if d == 0 && !rng.chance(outliers) {
                    truth + nalgebra::Vector2::new(rng.normal(), rng.normal()) * 0.5
                } else {
                    Point2::new(rng.uniform(0.0, W as Real), rng.uniform(0.0, H as Real))
                };
                corr.push(Correspondence {
                    point: id,
                    model_xyz: *x,
                    pixel,
                    score: 1.0,
                });
            }
        }
        Scene {
            pose,
            focal,
            corr,
            points,
        }
    }

    fn recovered(c: &Candidate, s: &Scene) -> bool {
        rotation_angle_between(&c.pose.rotation, &s.pose.rotation) < 1e-2
            && (c.pose.translation - s.pose.translation).norm() / s.pose.translation.norm() < 1e-2
    }

    fn run(s: &Scene, focal: FocalMode, config: SearchConfig, seed: u64) -> Option<Candidate> {
        let camera = SearchCamera {
            width: W,
            height: H,
            focal,
        };
        let mut search = Search::new(
            s.corr.clone(),
            Vec::new(),
            None,
            camera,
            s.points.clone(),
            config,
            Pcg32::new(seed, 17),
        )
        .unwrap();
        // Stop early, as a confidence-based RANSAC would, once a candidate holds 80 % of the points.
        while !search.step(1) && search.best().is_none_or(|b| b.inliers.len() < 24) {}
        search.best().cloned()
    }

    #[test]
    fn known_focal_1000_trials_recover_at_least_95_percent() {
        let mut rng = Pcg32::new(2024, 1);
        let config = SearchConfig::default().max_candidates(3).max_iterations(30);
        let mut ok = 0;
        for trial in 0..1000 {
            let s = scene(&mut rng, 800.0, 0.05, 1);
            if run(&s, FocalMode::Known(800.0), config, trial).is_some_and(|c| recovered(&c, &s)) {
                ok += 1;
            }
        }
        eprintln!("known f: recovered {ok} / 1000");
        assert!(ok >= 950, "known f: recovered only {ok} of 1000");
    }

    #[test]
    fn unknown_focal_1000_trials_rate_and_focal_error() {
        let mut rng = Pcg32::new(2025, 1);
        let range = FocalRange::for_image(W, H);
        let config = SearchConfig::default().max_candidates(3).max_iterations(30);
        let (mut ok, mut rotation_ok, mut loose_ok, mut focal_errors) = (0, 0, 0, Vec::new());
        for trial in 0..1000 {
            let f = rng.uniform(500.0, 1200.0);
            let s = scene(&mut rng, f, 0.05, 1);
            if let Some(c) = run(&s, FocalMode::Unknown(range), config, trial) {
                focal_errors.push((c.focal_px - s.focal).abs() / s.focal);
                let angle = rotation_angle_between(&c.pose.rotation, &s.pose.rotation);
                let rel_t =
                    (c.pose.translation - s.pose.translation).norm() / s.pose.translation.norm();
                ok += usize::from(recovered(&c, &s));
                rotation_ok += usize::from(angle < 1e-2);
                loose_ok += usize::from(angle < 5e-2 && rel_t < 5e-2);
            }
        }
        focal_errors.sort_by(|a, b| a.total_cmp(b));
        let median = focal_errors
            .get(focal_errors.len() / 2)
            .copied()
            .unwrap_or(Real::INFINITY);
        let p90 = focal_errors
            .get(focal_errors.len() * 9 / 10)
            .copied()
            .unwrap_or(Real::INFINITY);
        eprintln!(
            "unknown f: within 1e-2 {ok} / 1000, rotation within 1e-2 {rotation_ok} / 1000, within 5e-2 {loose_ok} / 1000; \
             relative focal error median {median:.2e}, 90th percentile {p90:.2e}"
        );
        assert!(
            ok >= UNKNOWN_F_RATE,
            "unknown f: recovered only {ok} of 1000 within 1e-2"
        );
        assert!(
            rotation_ok >= UNKNOWN_F_ROTATION_RATE,
            "unknown f: rotation within 1e-2 in only {rotation_ok} of 1000"
        );
        assert!(
            loose_ok >= UNKNOWN_F_LOOSE_RATE,
            "unknown f: within 5e-2 in only {loose_ok} of 1000"
        );
        assert!(median < 2e-2, "median relative focal error {median}");
    }

    // The stated pass rates for unknown f (out of 1000). Far below the known-f 950 at 1e-2 because
    // f and depth trade off in these weak-perspective scenes (a 1 m object 2.5–6 m away, 0.5 px
    // noise): the relative translation error follows the relative focal error (median ≈ 1.4 %).
    const UNKNOWN_F_RATE: usize = 370;
    const UNKNOWN_F_ROTATION_RATE: usize = 930;
    const UNKNOWN_F_LOOSE_RATE: usize = 870;

    #[test]
    fn several_detections_per_point_with_a_seed_pose() {
        let mut rng = Pcg32::new(77, 1);
        let mut ok = 0;
        for trial in 0..100 {
            let s = scene(&mut rng, 800.0, 0.05, 4);
            // A coarse seed: the true rotation off by ~10°, at the wrong distance.
            let seed = ModelToCamera {
                rotation: exp_so3(&Vector3::new(0.1, -0.12, 0.05)) * s.pose.rotation,
                translation: s.pose.translation * 1.2,
            };
            let camera = SearchCamera {
                width: W,
                height: H,
                focal: FocalMode::Known(800.0),
            };
            let config = SearchConfig::default()
                .max_candidates(5)
                .max_iterations(200);
            let mut search = Search::new(
                s.corr.clone(),
                Vec::new(),
                Some(seed),
                camera,
                s.points.clone(),
                config,
                Pcg32::new(trial, 3),
            )
            .unwrap();
            while !search.step(16) {}
            let best = search.best().cloned();
            if best.as_ref().is_some_and(|c| recovered(c, &s)) {
                ok += 1;
                // At most one detection per 3D point among the inliers.
                let c = best.unwrap();
                let mut ids: Vec<usize> = c
                    .inliers
                    .iter()
                    .map(|&i| search.correspondences()[i].point)
                    .collect();
                ids.sort_unstable();
                let n = ids.len();
                ids.dedup();
                assert_eq!(ids.len(), n);
            }
        }
        eprintln!("4 detections per point, seeded: recovered {ok} / 100");
        assert!(ok >= 90, "recovered only {ok} of 100");
    }

    #[test]
    fn lines_join_the_polish_and_the_same_seed_gives_the_same_candidates() {
        let mut rng = Pcg32::new(5, 5);
        let s = scene(&mut rng, 800.0, 0.05, 1);
        let k = Intrinsics::new(800.0, W, H).unwrap();
        let edges = [(0usize, 1usize), (2, 3), (4, 5), (6, 7)];
        let lines: Vec<LineMatch> = edges
            .iter()
            .map(|&(a, b)| {
                let (pa, pb) = (
                    k.project_unchecked(&s.pose.apply(&s.points[a])),
                    k.project_unchecked(&s.pose.apply(&s.points[b])),
                );
                let (theta, rho) = LineMatch::polar_through(&pa, &pb).unwrap();
                LineMatch {
                    model_a: s.points[a],
                    model_b: s.points[b],
                    theta,
                    rho,
                }
            })
            .collect();
        let camera = SearchCamera {
            width: W,
            height: H,
            focal: FocalMode::Known(800.0),
        };
        let config = SearchConfig::default()
            .max_candidates(20)
            .max_iterations(60);
        let a = search_all(
            s.corr.clone(),
            lines.clone(),
            None,
            camera,
            s.points.clone(),
            config,
            &mut Pcg32::new(9, 9),
        )
        .unwrap();
        let b = search_all(
            s.corr.clone(),
            lines.clone(),
            None,
            camera,
            s.points.clone(),
            config,
            &mut Pcg32::new(9, 9),
        )
        .unwrap();
        assert_eq!(a, b);
        let best = a.iter().max_by_key(|c| c.inliers.len()).unwrap();
        assert_eq!(
            best.lines.len(),
            4,
            "all four true lines must agree with the best candidate"
        );
        assert!(rotation_angle_between(&best.pose.rotation, &s.pose.rotation) < 1e-2);
        // Duplicates were removed: every pair of candidates differs by Eq. 9.
        for (i, x) in a.iter().enumerate() {
            for y in &a[i + 1..] {
                assert!(pose_distance(&s.points, &x.pose, &y.pose) >= config.duplicate_threshold);
            }
        }
    }

    #[test]
    fn too_few_points_is_a_typed_error() {
        let c = |id| Correspondence {
            point: id,
            model_xyz: Point3::new(id as Real, 0.0, 1.0),
            pixel: Point2::new(1.0, 1.0),
            score: 0.0,
        };
        let camera = SearchCamera {
            width: W,
            height: H,
            focal: FocalMode::Known(800.0),
        };
        let err = Search::new(
            vec![c(0), c(1), c(2), c(2)],
            Vec::new(),
            None,
            camera,
            Vec::new(),
            SearchConfig::default(),
            Pcg32::new(1, 1),
        );
        assert_eq!(err.err(), Some(SearchError::TooFewPoints(3)));
    }
}
