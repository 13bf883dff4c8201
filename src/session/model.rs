//! Stages 2 and 3, the model and its detectors: the model's edges, interest points, viewpoint
//! clusters and stand-in ([`Session::model_unit`]), one cluster's LDA templates per unit
//! ([`Session::train_cluster`]), and the options their matching runs with.

use super::{Session, SessionError, stage_err};
use crate::detect::DetectOptions;
use crate::detect::lda::{LdaOptions, LdaSolver};
use crate::detect::viewpoints::{ViewpointOptions, viewpoint_clusters};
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

impl Session {
    /// The model's interest points, viewpoint clusters and edges, and for a heavy model the stand-in
    /// the rest of the pipeline renders (one unit: 40–140 ms natively for models of 5 000–32 000
    /// triangles, nothing for lighter ones).
    pub(super) fn model_unit(&mut self) -> Result<(), SessionError> {
        let edges = MeshEdges::new(&self.mesh);
        self.points = interest_points(&self.mesh, &edges, &InterestOptions::default());
        self.clusters = viewpoint_clusters(&self.mesh, &ViewpointOptions::default());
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
