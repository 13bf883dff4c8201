//! Stages 2 and 3, the model and its detectors: the model's edges, interest points, viewpoint
//! clusters and stand-in ([`Session::model_unit`]), one cluster's LDA templates per unit
//! ([`Session::train_cluster`]), and the options their matching runs with.

use super::{Session, SessionError, stage_err};
use crate::detect::DetectOptions;
use crate::detect::lda::{LdaOptions, LdaSolver};
use crate::detect::viewpoints::{ViewpointOptions, viewpoint_clusters};
use crate::geometry::Point3;
use crate::model::edges::MeshEdges;
use crate::model::interest::{InterestOptions, interest_points};
use crate::render::stand_in::stand_in;

/// The detection options of the session.
/// Each template keeps its best [`DETECTIONS_PER_LEVEL`] on every pyramid level, not its best 10
/// over all levels: the finest level has the most windows, so a global top 10 falls almost wholly
/// on it and the level where the object's size matches the template is left with none
/// (docs/history/RESULTS-log.md, "per-level detections").
pub(super) fn detect_options() -> DetectOptions {
    DetectOptions {
        keep_per_level: DETECTIONS_PER_LEVEL,
        ..DetectOptions::default()
    }
}

/// Detections kept per template and pyramid level.
const DETECTIONS_PER_LEVEL: usize = 3;

/// The most model vertices a pose distance inside the pipeline is computed on (RANSAC's duplicate
/// test and its anchored seeds' projected box, NMS; Eq. 9 of the evaluation keeps every vertex).
/// Every catalog model has fewer (at most 1 088), so their detections are those of all vertices;
/// a CAD model of 100 000 triangles spent a third of a second of each run projecting its 50 000
/// vertices in RANSAC alone (docs/history/PERFORMANCE-log.md, session 19).
pub const POSE_POINTS: usize = 2048;

/// The vertices, every k-th of them when there are more than [`POSE_POINTS`] (k the smallest
/// that leaves at most that many): the order of a mesh's vertices follows its faces, so a stride
/// spreads the sample over the surface as the vertices are spread.
pub(super) fn pose_points(positions: &[Point3]) -> Vec<Point3> {
    let stride = positions.len().div_ceil(POSE_POINTS).max(1);
    positions.iter().step_by(stride).copied().collect()
}

impl Session {
    /// The model's interest points, viewpoint clusters and edges, and for a heavy model the stand-in
    /// the rest of the pipeline renders (one unit: 40–140 ms natively for models of 5 000–32 000
    /// triangles, nothing for lighter ones).
    pub(super) fn model_unit(&mut self) -> Result<(), SessionError> {
        let edges = MeshEdges::new(&self.mesh);
        self.points = interest_points(&self.mesh, &edges, &InterestOptions::default());
        self.clusters = viewpoint_clusters(&self.mesh, &ViewpointOptions::default());
        self.pose_points = pose_points(self.mesh.positions());
        if let Some((lighter, check)) = self
            .options
            .stand_in
            .then(|| stand_in(&self.mesh))
            .flatten()
        {
            self.stand_in = Some((check, lighter.triangles().len()));
            self.rendered = lighter;
        }
        let lda = LdaOptions::default();
        self.solver = Some(
            LdaSolver::new(&self.stats, lda.cells, lda.lambda)
                .map_err(|x| stage_err("model")(&x))?,
        );
        self.edges3d = Some(edges);
        Ok(())
    }

    /// The model points of the pipeline's pose distances ([`pose_points`]; the model's vertices
    /// before the model stage).
    pub(super) fn pose_points(&self) -> &[Point3] {
        if self.pose_points.is_empty() {
            self.mesh.positions()
        } else {
            &self.pose_points
        }
    }

    /// Trains the LDA templates of viewpoint cluster `c` (one unit).
    pub(super) fn train_cluster(&mut self, c: usize) -> Result<(), SessionError> {
        let solver = self
            .solver
            .as_ref()
            .ok_or_else(|| stage_err("detectors")(&"no LDA solver"))?;
        crate::detect::lda::train_cluster(
            &self.rendered,
            &self.points,
            &self.clusters[c],
            solver,
            &LdaOptions::default(),
            &mut self.renderer,
            &mut self.templates,
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_points_keep_light_models_whole_and_thin_heavy_ones() {
        let few: Vec<Point3> = (0..POSE_POINTS)
            .map(|i| Point3::new(i as f64, 0.0, 0.0))
            .collect();
        assert_eq!(pose_points(&few), few);
        let many: Vec<Point3> = (0..5 * POSE_POINTS + 1)
            .map(|i| Point3::new(i as f64, 0.0, 0.0))
            .collect();
        let thin = pose_points(&many);
        assert!(thin.len() <= POSE_POINTS && thin.len() > POSE_POINTS / 2);
        assert_eq!(thin[0], many[0]);
        assert_eq!(thin[1], many[6], "every sixth");
    }
}
