//! Stage 5, the candidates: one RANSAC search per seed group ([`Session::group_searches`]), the
//! priors a candidate must pass to be scored ([`Session::admissible`]) and RANSAC's candidates
//! ranked for the screening ([`Session::rank_candidates`]).

#[cfg(doc)]
use super::SessionOptions;
use super::{Session, SessionError};
use crate::detect::{TemplateHit, pyramid_params};
use crate::geometry::pnp::FocalRange;
use crate::geometry::{Point2, Point3};
use crate::model::mesh::Mesh;
use crate::rng::Pcg32;
use crate::score::Proposal;
use crate::search::{Correspondence, FocalMode, Search, SearchCamera, SearchConfig};

/// A candidate of RANSAC (or the given start) on its way to the scoring: the pose, its inlier
/// correspondences and D of Eq. 4 over them (pixels).
#[derive(Debug, Clone, Copy)]
pub(super) struct RawCandidate {
    pub(super) proposal: Proposal,
    pub(super) inliers: usize,
    pub(super) d_cost: f64,
}

/// A seed of RANSAC: a viewpoint cluster at the pyramid scale its templates fired at, weighed by
/// the summed best score of each of its distinct points ([`Session::group_searches`]).
struct SeedGroup {
    weight: f64,
    cluster: usize,
    scale: f32,
}

/// The cosine of the largest angle between the model's up axis (+Y) and the image's up direction,
/// [`upright`]. 0.34 ≈ cos 70°.
const MIN_UP_COS: f64 = 0.34;

/// The upright prior: furniture stands on its floor (y = 0 of the model) and is photographed by a
/// roughly upright camera from above that floor. So the model's up axis must point up in the image
/// within about 70° ([`MIN_UP_COS`]: camera elevation and roll together) and the camera centre
/// must lie above the floor plane. RANSAC on clutter and symmetric shapes proposes upside-down and
/// from-below poses that align edges as well as the truth does. (A quarter of the model's height
/// of tolerance below the floor was tried: on the end-to-end accuracy test it let a wrong pose win
/// one more scene, and no training or validation scene has its camera below the floor.) A start
/// the user gives ([`SessionOptions::initial`]) is exempt.
fn upright(p: &Proposal) -> bool {
    let r = p.pose.rotation;
    let camera_centre = -(r.transpose() * p.pose.translation);
    -r[(1, 1)] >= MIN_UP_COS && camera_centre.y > 0.0
}

/// Whether a candidate could be a view of the object in this photo: [`upright`], every corner of
/// the model's box in front of the camera, the projected box mostly (half its area) inside
/// the image. RANSAC on clutter proposes poses that fail this; the global score was never trained on
/// them.
fn plausible(mesh: &Mesh, p: &Proposal, w: u32, h: u32) -> bool {
    if !upright(p) {
        return false;
    }
    let Some(b) = p.projected_box(mesh, w, h) else {
        return false;
    };
    let (bw, bh) = (b[2] - b[0], b[3] - b[1]);
    if (bw * bw + bh * bh).sqrt() < MIN_DIAGONAL_PX || bh > 4.0 * h as f64 || bw > 4.0 * w as f64 {
        return false;
    }
    let ix = (b[2].min(w as f64) - b[0].max(0.0)).max(0.0);
    let iy = (b[3].min(h as f64) - b[1].max(0.0)).max(0.0);
    ix * iy >= 0.5 * bw * bh
}

/// The smallest projected box diagonal a candidate may have: the detectors' canonical views make the
/// model's bounding sphere 120 px across and the pyramid only shrinks the photo, so nothing much
/// smaller can have been matched.
const MIN_DIAGONAL_PX: f64 = 60.0;

/// Seed groups (cluster × scale) searched by RANSAC.
const MAX_SEED_GROUPS: usize = 32;

impl Session {
    /// One RANSAC search per seed: a viewpoint cluster at the scale its templates fired at.
    ///
    /// A template trained at the cluster's canonical view (the model [`ViewpointOptions::diameter_px`]
    /// across at focal length f_c) that fires at a pyramid level of scale s (level pixels per photo
    /// pixel) says the object is 1/s times the canonical size in the photo, i.e. at depth
    /// z_c · s · f / f_c. Correspondences of the cluster within ±1.5 pyramid levels of s form the group;
    /// the best [`MAX_SEED_GROUPS`] groups by summed per-point score are searched.
    pub(super) fn group_searches(&mut self) -> Result<(), SessionError> {
        let (w, h) = self.size();
        let range = FocalRange::for_image(w, h);
        let (focal, f_guess) = match self.known_focal() {
            Some(f) => (FocalMode::Known(f), f),
            None => (
                FocalMode::Unknown(range),
                (range.min_px * range.max_px).sqrt(),
            ),
        };
        let camera = SearchCamera {
            width: w,
            height: h,
            focal,
        };
        let vertices: Vec<Point3> = self.pose_points().to_vec();
        let config = SearchConfig {
            max_candidates: self.options.candidates_per_seed,
            max_iterations: self.options.iterations_per_seed,
            ..SearchConfig::default()
        };
        let step =
            crate::geometry::det::pow(2.0, 1.5 / pyramid_params().levels_per_octave as f64) as f32;
        let mut groups: Vec<SeedGroup> = Vec::new();
        for cluster in &self.clusters {
            let mine: Vec<&TemplateHit> = self
                .detections2d
                .iter()
                .filter(|d| d.cluster == cluster.id)
                .collect();
            let mut scales: Vec<f32> = mine.iter().map(|d| d.scale).collect();
            scales.sort_by(f32::total_cmp);
            scales.dedup();
            for &sc in &scales {
                let members: Vec<&&TemplateHit> = mine
                    .iter()
                    .filter(|d| d.scale >= sc / step && d.scale <= sc * step)
                    .collect();
                // Weight: the best score of each distinct point.
                let mut best: Vec<(usize, f32)> = Vec::new();
                for d in &members {
                    match best.iter_mut().find(|b| b.0 == d.point) {
                        Some(b) => b.1 = b.1.max(d.score),
                        None => best.push((d.point, d.score)),
                    }
                }
                if best.len() < 5 {
                    continue;
                }
                let weight: f64 = best.iter().map(|b| b.1 as f64).sum();
                groups.push(SeedGroup {
                    weight,
                    cluster: cluster.id,
                    scale: sc,
                });
            }
        }
        groups.sort_by(|a, b| {
            b.weight
                .total_cmp(&a.weight)
                .then(a.cluster.cmp(&b.cluster))
                .then(a.scale.total_cmp(&b.scale))
        });
        groups.truncate(MAX_SEED_GROUPS);
        self.searches.clear();
        for SeedGroup {
            cluster: cluster_id,
            scale: sc,
            ..
        } in groups
        {
            // Every template's detections at this scale may join (the seed's predicted layout
            // decides agreement), not only this cluster's: neighbouring clusters' templates fire
            // on the same corners.
            let corr = self
                .detections2d
                .iter()
                .filter(|d| d.scale >= sc / step && d.scale <= sc * step)
                .map(|d| Correspondence {
                    point: d.point,
                    model_xyz: d.model_xyz,
                    pixel: Point2::new(d.pixel.x, d.pixel.y),
                    score: d.score as f64,
                })
                .collect();
            let Some(cluster) = self.clusters.iter().find(|c| c.id == cluster_id) else {
                continue;
            };
            let target = self.rendered.bounds().centre();
            let z = cluster.pose.apply(&target).z;
            let k = sc as f64 * f_guess / cluster.focal_px();
            let mut seed = cluster.pose;
            seed.translation.z += z * (k - 1.0);
            let rng = Pcg32::new(
                self.options.seed ^ ((cluster_id as u64) << 20) ^ (sc.to_bits() as u64),
                0xc0ffee,
            );
            // A detection at a level of scale s is located to about a cell, 8/s photo pixels: the inlier
            // radius grows with it (10 px at full resolution).
            let config = SearchConfig {
                inlier_radius_px: (10.0 / sc as f64).clamp(6.0, 48.0),
                ..config
            };
            if let Ok(s) = Search::new(
                corr,
                Vec::new(),
                Some(seed),
                camera,
                vertices.clone(),
                config,
                rng,
            ) {
                self.searches.push(s);
            }
        }
        Ok(())
    }

    /// Whether a candidate may be scored or reported: [`plausible`], and with an unknown focal
    /// length one within half the sweep's minimum to twice its maximum.
    pub(super) fn admissible(&self, p: &Proposal) -> bool {
        let (w, h) = self.size();
        let range = FocalRange::for_image(w, h);
        plausible(&self.rendered, p, w, h)
            && (self.known_focal().is_some() || range.admits(p.focal_px))
    }

    /// All RANSAC candidates, best by (inliers, D) first, the top `score_top` kept.
    pub(super) fn rank_candidates(&mut self) {
        let mut all: Vec<RawCandidate> = self
            .searches
            .iter()
            .flat_map(|s| {
                s.candidates().iter().map(|c| RawCandidate {
                    proposal: Proposal {
                        pose: c.pose,
                        focal_px: c.focal_px,
                    },
                    inliers: c.inliers.len(),
                    d_cost: c.cost,
                })
            })
            .filter(|c| c.d_cost.is_finite() && self.admissible(&c.proposal))
            .collect();
        all.sort_by(|a, b| {
            b.inliers
                .cmp(&a.inliers)
                .then(a.d_cost.total_cmp(&b.d_cost))
        });
        self.searched = all.iter().map(|c| c.proposal).collect();
        all.truncate(self.options.score_top);
        if let Some((pose, focal_px)) = self.options.initial {
            all.insert(
                0,
                RawCandidate {
                    proposal: Proposal { pose, focal_px },
                    inliers: 0,
                    d_cost: 0.0,
                },
            );
        }
        self.raw = all;
        self.searches.clear();
    }
}
