//! Viewpoint clusters: the seed poses of Algorithm 1 (docs/METHOD.md, "Search and learning") and the
//! views the LDA templates are rendered from.
//!
//! Views lie on a grid over the upper hemisphere: `elevations_deg × azimuth_steps` (azimuths evenly
//! spaced from 0°, the model's +Z face) `× rolls_deg`, all looking at the centre of the model's
//! bounding box ([`ModelToCamera::look_at`]). Each view is placed at the canonical distance that makes
//! the bounding sphere's diameter project to `diameter_px` pixels with the canonical focal length
//! `focal_px`; its camera is a square image just large enough for the model plus a margin.
//! A grid rather than k-means over sampled views: the grid is already the clustering the paper's
//! "templates within a cluster look alike" asks for (neighbouring views differ by one step), and it is
//! deterministic and cheap. Default: 3 elevations × 8 azimuths × 1 roll = 24 clusters.

use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
use crate::geometry::{Point3, Real};
use crate::model::mesh::Mesh;

/// How the viewpoint grid is laid out. `Default` is the project's setting.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewpointOptions {
    /// Elevations above the floor, degrees. Default: [10, 25, 40] (the scenes draw 5–45°).
    pub elevations_deg: Vec<Real>,
    /// Azimuths per elevation, evenly spaced over 360° from 0°. Default: 8 (45° apart).
    pub azimuth_steps: u32,
    /// In-plane rolls, degrees. Default: [0].
    pub rolls_deg: Vec<Real>,
    /// Projected diameter of the model's bounding sphere at the canonical distance, pixels. The
    /// smallest object the pyramid (which only shrinks the photo) can match. Default: 120.
    pub diameter_px: Real,
    /// Canonical focal length, pixels: with [`Self::diameter_px`] it sets the perspective the
    /// templates see (the canonical distance is about `2 · focal_px / diameter_px` bounding-sphere
    /// radii: 13 at the default, nearly affine). Default: 800. 400 (6.7 radii) was tried in session 7
    /// and not adopted: close-ups gained (f known, 7 → 10 of 36 correct), far objects lost (the
    /// correspondence recall of `render_then_detect_finds_correct_correspondences_on_a_clean_scene`
    /// 0.35 → 0.24), and overall it was a wash (216 scenes, three RANSAC seeds: 300 → 316 correct
    /// tops, but 84 → 73 on the 54 of them generated last; docs/history/RESULTS-log.md, session 7).
    pub focal_px: Real,
    /// Empty border around the projected sphere in the cluster's image, pixels. Default: 32.
    pub margin_px: u32,
}

impl Default for ViewpointOptions {
    fn default() -> Self {
        Self {
            elevations_deg: vec![10.0, 25.0, 40.0],
            azimuth_steps: 8,
            rolls_deg: vec![0.0],
            diameter_px: 120.0,
            focal_px: 800.0,
            margin_px: 32,
        }
    }
}

impl ViewpointOptions {
    /// These options with another number of azimuths. Default: 8.
    #[must_use]
    pub fn azimuth_steps(mut self, n: u32) -> Self {
        self.azimuth_steps = n;
        self
    }
    /// These options with other elevations (degrees). Default: [10, 25, 40].
    #[must_use]
    pub fn elevations_deg(mut self, e: Vec<Real>) -> Self {
        self.elevations_deg = e;
        self
    }
    /// The number of clusters these options give.
    pub fn count(&self) -> usize {
        self.elevations_deg.len() * self.azimuth_steps as usize * self.rolls_deg.len().max(1)
    }
}

/// One viewpoint cluster: its seed pose and the camera its templates are rendered with.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewpointCluster {
    /// Index in the list [`viewpoint_clusters`] returns.
    pub id: usize,
    /// The view on the hemisphere (degrees, metres).
    pub orbit: Orbit,
    /// The seed pose `X_cam = R·X_model + t` ([`crate::geometry::camera`]).
    pub pose: ModelToCamera,
    /// Canonical camera: focal length [`ViewpointOptions::focal_px`], square image around the model.
    pub camera: Camera,
}

impl ViewpointCluster {
    /// The seed's canonical focal length, pixels.
    pub fn focal_px(&self) -> Real {
        self.camera.intrinsics.focal_px
    }
}

/// The viewpoint clusters of `mesh` (module docs), elevation-major, then azimuth, then roll.
/// Options out of range are clamped to something usable (at least one azimuth, a diameter of at
/// least 16 px, a positive focal length).
pub fn viewpoint_clusters(mesh: &Mesh, o: &ViewpointOptions) -> Vec<ViewpointCluster> {
    let b = mesh.bounds();
    let centre = Point3::from((b.min.coords + b.max.coords) * 0.5);
    let diameter_m = b.size().norm().max(1e-6);
    let diameter_px = if o.diameter_px.is_finite() {
        o.diameter_px.max(16.0)
    } else {
        120.0
    };
    let focal = if o.focal_px.is_finite() && o.focal_px > 0.0 {
        o.focal_px
    } else {
        800.0
    };
    // A sphere of radius ρ at distance d subtends 2·f·ρ/sqrt(d² − ρ²) pixels; solve for d.
    let rho = diameter_m / 2.0;
    let half_px = diameter_px / 2.0;
    let distance = rho * (1.0 + (focal / half_px) * (focal / half_px)).sqrt();
    let side = (diameter_px.ceil() as u32 + 2 * o.margin_px).max(16);
    let rolls: &[Real] = if o.rolls_deg.is_empty() {
        &[0.0]
    } else {
        &o.rolls_deg
    };
    let steps = o.azimuth_steps.max(1);
    let mut out = Vec::with_capacity(o.count());
    for &e in &o.elevations_deg {
        for k in 0..steps {
            for &roll in rolls {
                let orbit = Orbit {
                    elevation_deg: e,
                    azimuth_deg: 360.0 * k as Real / steps as Real,
                    roll_deg: roll,
                    distance_m: distance,
                    target: centre,
                };
                let pose = ModelToCamera::look_at(&orbit);
                let intrinsics = Intrinsics {
                    focal_px: focal,
                    width: side,
                    height: side,
                };
                out.push(ViewpointCluster {
                    id: out.len(),
                    orbit,
                    pose,
                    camera: Camera { intrinsics, pose },
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_grid_has_24_views_and_the_stated_projected_size() {
        let m = crate::model::catalog::by_name("lack").unwrap().mesh;
        let v = viewpoint_clusters(&m, &ViewpointOptions::default());
        assert_eq!(v.len(), 24);
        let b = m.bounds();
        let centre = Point3::from((b.min.coords + b.max.coords) * 0.5);
        let rho = b.size().norm() / 2.0;
        for c in &v {
            // The centre projects to the image centre; the sphere's silhouette radius is 60 px.
            let pc = c.pose.apply(&centre);
            let uv = c.camera.intrinsics.project(&pc).unwrap();
            assert!(
                (uv.x - 92.0).abs() < 1e-9 && (uv.y - 92.0).abs() < 1e-9,
                "{uv:?}"
            );
            let d = pc.z;
            let r_px = 800.0 * rho / (d * d - rho * rho).sqrt();
            assert!((r_px - 60.0).abs() < 1e-9);
            // Every vertex lands inside the image.
            for p in m.positions() {
                let q = c.camera.intrinsics.project(&c.pose.apply(p)).unwrap();
                assert!(q.x > 0.0 && q.y > 0.0 && q.x < 184.0 && q.y < 184.0);
            }
        }
        // Cluster 1 is 45° round from cluster 0 at the same elevation.
        let (a, b2) = (
            v[0].pose.camera_centre() - centre,
            v[1].pose.camera_centre() - centre,
        );
        let (ha, hb) = (
            crate::geometry::Vector3::new(a.x, 0.0, a.z),
            crate::geometry::Vector3::new(b2.x, 0.0, b2.z),
        );
        assert!((ha.angle(&hb).to_degrees() - 45.0).abs() < 1e-9);
        assert!(a.y > 0.0 && (a.y / a.norm() - 10f64.to_radians().sin()).abs() < 1e-9);
    }
}
