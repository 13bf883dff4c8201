//! The incremental detection pipeline: one [`Session`] per (model, photo), advanced by
//! [`Session::step`] a bounded slice at a time, so that a browser runs it within its frame budget and
//! the CLI runs the very same code to the end. Same inputs and seed, same detections, everywhere.
//!
//! Stages (docs/METHOD.md, Algorithm 1 and Eq. 1), each resumable through a cursor, never by recursion:
//! 1. **image**: grey, smoothed gradients, the plain Canny map (auto thresholds; the page's view,
//!    and what a given start is refined on), the edge map every later stage reads (the same after
//!    surround inhibition, [`CannyParams::inhibited`]), its distance transform, the fine HOG of
//!    Eq. 6, superpixels (Eq. 7), LBP codes, the HOG pyramid of the edge map (Eqs. 2–3);
//! 2. **model**: mesh edges, 3D interest points, viewpoint clusters (the seed poses), the LDA solver;
//! 3. **detectors**: one LDA template per (interest point, cluster), one cluster per unit;
//! 4. **correspondences**: every template over the pyramid, top k per template (Eq. 2);
//! 5. **candidates**: RANSAC from each seed pose (Algorithm 1) with LM on Eq. 4;
//! 6. **scoring**: the best candidates by L + D get the global features G(P), the SVM score (Eq. 1)
//!    and their oriented edge coverage ([`oriented_coverage_counts`]: the fraction of the model's
//!    rendered edges that lie on a photo edge of the same direction, at 1.5, 3 and 5 px);
//!    non-maximum suppression by a learnt preselection score ([`ScoreWeights::preselect`]) that
//!    keeps two poses per image region;
//! 7. **refinement and verification**: the best [`SessionOptions::refine_top`] after NMS are refined
//!    on the photo's edges ([`Refiner`], one iteration per unit) and ranked by a verification score
//!    ([`ScoreWeights::verify`], a logistic regression learnt on refined candidates of training
//!    scenes) over the coverages, G(P), the covered edge pixels and the projected size. That score
//!    is the reported one (a logit, comparable across photos); refinement keeps its start when the
//!    start verifies better. Ranking by the SVM score of Eq. 1 picked a correct pose far less often
//!    (docs/history/RESULTS-log.md). Then the **turns**: the best verified poses are turned about the model's
//!    vertical axis in 30° steps where they stand ([`SessionOptions::turn_parents`]), the turns
//!    screened like RANSAC's candidates, and the best of each refined and verified beside the
//!    others: the commonest wrong answer is the object's place with the wrong front.
//!
//! The core never reads a clock: the caller passes a [`Budget`] (the facade checks
//! `performance.now()`, the CLI runs unbounded) and measures time per stage itself. The longest
//! indivisible units are short: measured in wasm (Node, `node scripts/bench/units.mjs`, the bundled
//! LACK photo, 640 × 480, on a loaded 2-core machine; session 12), about 3000 units, median 1–12 ms
//! per stage, and the longest about 20–50 ms: the first image units (grey, the smoothed gradients,
//! whose first call also pays wasm's baseline-compiled code and memory growth), the seed grouping
//! of RANSAC and one superpixel step (direction of the graph, a radix or merge chunk of
//! [`EDGE_CHUNK`] edges). G(P) runs in parts ([`GlobalScorer::begin`]: render, chamfer, the two
//! HOG cosines, region and texture, then the SVM score and coverages), the screening's refinement
//! one iteration per unit, the fine HOG [`HOG_ROWS`] rows per unit and its normalisation
//! [`HOG_CELL_ROWS`] rows of cells per unit, LBP [`LBP_ROWS`] rows per unit, the HOG pyramid a level
//! per unit, RANSAC [`SEARCH_UNIT`] samples per unit and the refinement one iteration per unit
//! (then its verification in G(P)'s parts).
//!
//! The code: this file holds the public types, the [`Session`] and its cursor ([`Session::step`]);
//! each stage of the work is a file of its own with its `impl Session` block: `image` (stage 1),
//! `model` (stages 2 and 3; stage 4, the matching, is the cursor's own), `search` (5: the seed
//! groups, which candidates are admissible), `screen` (the screening cascade of stage 6),
//! `scoring` (G(P), the NMS, the coverages), `refine` (7: refinement and verification), `turns`,
//! `results` (the end, stopping early, the stage views) and `weights` (the learnt scores over
//! [`Session::verification_features`], whose weights are `data/score_weights.json`).
//!
//! Length: the public types, the options (each with its meaning, default and the measurement behind
//! it) and the cursor, about 830 lines; each stage's work is a file of its own.

mod early;
mod image;
mod model;
mod refine;
mod results;
mod scoring;
mod screen;
mod search;
mod teach;
mod turns;
mod weights;

pub use self::early::EARLY_AFTER;
pub use self::model::POSE_POINTS;
pub use self::refine::{REFINE_DEPTH_STARTS, STOP_CONFIDENCE};
pub use self::screen::SCREEN_ITERATIONS;
pub use self::teach::{PENDING_TERMS, PoseScore, QuickPoseScore};
pub use self::weights::{
    LearntWeights, ScoreWeights, VERIFY_DIM, VERIFY_NAMES, known_focal_weights, screen_weights,
    unknown_focal_weights,
};

#[cfg(doc)]
use self::image::{HOG_CELL_ROWS, HOG_ROWS, LBP_ROWS};
use self::image::{IMAGE_UNITS, ImageParts};
use self::model::detect_options;
use self::scoring::ScoreJob;
use self::screen::{ScreenEvidence, Screened};
use self::search::RawCandidate;
use self::turns::{TURN_STEPS, Turn};
use crate::detect::lda::{LdaOptions, LdaSolver, Template, TemplateBank};
use crate::detect::viewpoints::ViewpointCluster;
use crate::detect::{BackgroundStats, Matcher, TemplateHit};
use crate::detection::Detections;
use crate::geometry::camera::ModelToCamera;
#[cfg(doc)]
use crate::image::canny::CannyParams;
use crate::image::canny::EdgeMap;
use crate::image::decode::Photo;
use crate::image::hog::HogPyramid;
#[cfg(doc)]
use crate::image::superpixels::EDGE_CHUNK;
use crate::model::edges::MeshEdges;
use crate::model::interest::InterestPoint;
use crate::model::mesh::Mesh;
use crate::render::Renderer;
use crate::render::stand_in::StandInCheck;
#[cfg(doc)]
use crate::score::RefineOptions;
#[cfg(doc)]
use crate::score::contrast::outline_contrast;
use crate::score::contrast::{CONTRAST_DIM, ColourBins};
use crate::score::refine::Refiner;
#[cfg(doc)]
use crate::score::refine::oriented_coverage_counts;
use crate::score::{Calibration, GlobalScorer, LinearSvm, PhotoFeatures, Proposal};
use crate::search::Search;

/// What a session can fail on. Each message is a sentence a person understands.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A stage failed.
    #[error("{stage}: {message}")]
    Stage {
        /// The stage.
        stage: &'static str,
        /// Why.
        message: String,
    },
    /// An option is out of range.
    #[error("bad option: {0}")]
    BadOption(String),
}

fn stage_err(stage: &'static str) -> impl Fn(&dyn std::fmt::Display) -> SessionError {
    move |e| SessionError::Stage {
        stage,
        message: e.to_string(),
    }
}

/// How a detection runs. `Default` is the project's setting.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOptions {
    /// The model's file name, as detections name it. Default: "model.glb".
    pub model_name: String,
    /// Known focal length in pixels of the ORIGINAL photo; `None` estimates it. Default: `None`.
    pub focal_px: Option<f64>,
    /// RNG seed of the candidate search. Default: 1.
    pub seed: u64,
    /// Distinct candidates RANSAC may keep per seed group. Default: 40.
    pub candidates_per_seed: usize,
    /// RANSAC samples per seed group. Default: 150.
    pub iterations_per_seed: usize,
    /// Candidates (best by inliers, then D) that are screened ([`SessionOptions::full_top`]).
    /// Default: 128 (session 15, `scripts/bench/curve.sh`, f known, RANSAC seeds 1 / 2: own
    /// validation batches clean, 1, 2 56 / 56 correct tops of 72 with 192, 58 / 57 with 128, 58 /
    /// 54 with 96; path-traced validation 19 / 22 of 30 with each; median time per image 0.85× and
    /// 0.80× of 192's on the two domains. Before: 192, from session 6, with three refinement starts, on 90 validation scenes with f known:
    /// 39 correct tops with 96, 43 with 192, 44 with 320; scoring 535 → 714 ms per image; before the
    /// screening cascade, when all of them got G(P): sym AP@0.1 0.40 / 0.56 with 64, 0.51 / 0.67 with
    /// 96, 0.43 / 0.61 with 160 on 36 scenes).
    pub score_top: usize,
    /// Of those, the candidates (best by the screening score, [`LearntWeights::screen`]: edge coverage,
    /// inliers, size, one render each) that get G(P) and the SVM score. Default: 32 (on the 36
    /// validation scenes a correct candidate among the 16 chosen for refinement in 21 scenes, 19
    /// with all 96; docs/history/RESULTS-log.md, session 5).
    pub full_top: usize,
    /// Refinement iterations each screened candidate gets before its edge coverage is measured
    /// ([`quick_refine`](crate::score::refine::quick_refine), silhouette only with the default schedule; the start is kept when it
    /// screens better): a rough correct candidate covers few of its edges at 1.5–5 px and was
    /// screened out before it could be refined. 0: the candidates as RANSAC gave them. Default:
    /// [`SCREEN_ITERATIONS`].
    pub screen_iterations: u32,
    /// Of the screening's refinement iterations, those after the first that render at half
    /// resolution ([`RefineOptions::coarse_iterations`]; the evidence the screening measures, at
    /// the start and the end, stays at full resolution). Default: 0. Session 16,
    /// `scripts/bench/curve.sh`, f known, RANSAC seeds 1 / 2, correct tops against 58 / 57 of the
    /// own validation batches' 72 and 20 / 22 of the path-traced split's 30 with 0: 2 → 58 / 57
    /// and 22 / 22; 3 → 56 / 57 and 21 / 22; 4 → 56 / 56 and 21 / 21; 5 → 55 / 56 and 20 / 19;
    /// user time 0.89× with 4 on 10 scenes. 2 (not timed: 2 of 7 renders at a quarter of the
    /// pixels) lost the golden LACK scene's confident correct top (tests/session.rs): not worth a
    /// gain that small.
    pub screen_coarse: u32,
    /// The screening's refinement iteration (counted from 0, the start's; at least 2, the first
    /// that renders every edge kind) after which a candidate is judged: it stops there when its
    /// screening score plus [`Self::screen_probe_margin`] is below the [`Self::full_top`]-th best
    /// of the candidates screened before it; 0: never.
    pub screen_probe_at: u32,
    /// See [`Self::screen_probe_at`].
    pub screen_probe_margin: f64,
    /// Candidates screened before the first answer: the best of them by the screening score is
    /// scored, refined from one start and verified while the screening goes on (the page's first
    /// verified outline; the final ranking does not see it, a stopped run keeps it; module
    /// `early`); 0: none. Default: [`EARLY_AFTER`].
    pub early_after: usize,
    /// Candidates refined on the global alignment after NMS; only refined candidates are
    /// reported. Default: 16.
    pub refine_top: usize,
    /// Refinement iterations per candidate and start. Default: 10.
    pub refine_iterations: u32,
    /// Of those, the iterations after the first that render at half resolution
    /// ([`RefineOptions::coarse_iterations`]). Default: 0 (5 lost tops on the path-traced
    /// domain, 20 / 22 → 20 / 18, for 0.92× the user time; session 16).
    pub refine_coarse: u32,
    /// Starts refined per candidate, of [`REFINE_DEPTH_STARTS`] (1: the candidate only). The
    /// refined pose with the best oriented edge coverage at 1.5 px is kept. Default: 3.
    pub refine_starts: usize,
    /// With f known, only the first this many candidates refined (in the preselection's order) get
    /// [`SessionOptions::refine_starts`] (the turns always do); the rest are refined from the candidate alone (with f
    /// estimated all get them). Default: 8 (90 validation scenes, f known: 43 correct tops with 8 or
    /// all 16, 42 with 4; refinement 1093 → 782 ms per image with 8; f unknown, 8 would give 13
    /// correct tops instead of 15).
    pub refine_starts_top: usize,
    /// Verified candidates (the best by the verification score) whose poses are turned about the
    /// model's vertical axis (eleven turns, 30° apart, through the model's box centre), screened,
    /// and the best [`SessionOptions::turn_keep`] turns of each refined (from
    /// [`SessionOptions::refine_starts`] starts) and verified beside them; 0: no turns.
    /// Default: 2 (216 validation scenes, f known, RANSAC seeds 1 / 2: 132 / 127 correct tops
    /// without turns, 139 / 138 with them, for 1.19× the time per image; docs/history/RESULTS-log.md, session 10).
    pub turn_parents: usize,
    /// Turns per parent refined and verified (the best by the screening score); 0: no turns.
    /// Default: 2 (all
    /// eleven gave the same correct tops on 72 validation scenes, 52, at five times the turns' cost).
    pub turn_keep: usize,
    /// Work that stops when the answer is clear: once at least [`SessionOptions::stop_after`]
    /// candidates are refined and verified, the rest of the refinement and the turns are skipped
    /// when the best verified detection so far has at least this calibrated confidence against the
    /// others verified so far ([`Calibration`](crate::score::confidence::Calibration)). `None`:
    /// never. Default: [`STOP_CONFIDENCE`] (session 16, measured as [`SessionOptions::screen_coarse`]:
    /// correct tops 58 / 57 and 20 / 22 with and without it; user time 0.91× on 10 scenes, a third
    /// of the refinement where the answer is clear).
    pub stop_confidence: Option<f64>,
    /// Refinements verified before [`SessionOptions::stop_confidence`] is asked. Default: 4.
    pub stop_after: usize,
    /// Render a heavy model (above [`STAND_IN_ABOVE`](crate::render::stand_in::STAND_IN_ABOVE)
    /// triangles) through a checked simplified stand-in up to the refinement
    /// ([`crate::render::stand_in`]); false renders the model itself everywhere (slower, for
    /// comparison). Default: true.
    pub stand_in: bool,
    /// Detections reported. Default: 5.
    pub report_top: usize,
    /// A starting pose and focal length (working pixels), e.g. from the labelling tool: it joins
    /// the candidates, is always refined (on the plain Canny map, where every edge helps a pose
    /// already close; the search's candidates on the inhibited one) and verified first, and the
    /// answer to it is reported first (the other detections follow): the best verified pose
    /// within Eq. 9 0.1 of the start, its own refinement or a candidate of the search beside it.
    /// Default: `None`.
    pub initial: Option<(ModelToCamera, f64)>,
}

impl Default for SessionOptions {
    fn default() -> Self {
        Self {
            model_name: "model.glb".to_owned(),
            focal_px: None,
            seed: 1,
            candidates_per_seed: 40,
            iterations_per_seed: 150,
            score_top: 128,
            full_top: 32,
            screen_iterations: SCREEN_ITERATIONS,
            screen_coarse: 0,
            screen_probe_at: 0,
            screen_probe_margin: 0.0,
            early_after: EARLY_AFTER,
            refine_top: 16,
            refine_iterations: 10,
            refine_coarse: 0,
            refine_starts: 3,
            refine_starts_top: 8,
            turn_parents: 2,
            turn_keep: 2,
            stop_confidence: Some(STOP_CONFIDENCE),
            stop_after: 4,
            stand_in: true,
            report_top: 5,
            initial: None,
        }
    }
}

/// The stages, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// Photo features.
    Image,
    /// Model analysis.
    Model,
    /// LDA template training.
    Detectors,
    /// Template matching.
    Correspondences,
    /// RANSAC + LM.
    Candidates,
    /// Global features and SVM score.
    Scoring,
    /// Fine refinement.
    Refinement,
    /// Finished.
    Done,
}

impl Stage {
    /// The stage's name (the keys of `timings_ms`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Image => "image",
            Stage::Model => "model",
            Stage::Detectors => "detectors",
            Stage::Correspondences => "correspondences",
            Stage::Candidates => "candidates",
            Stage::Scoring => "scoring",
            Stage::Refinement => "refinement",
            Stage::Done => "done",
        }
    }
}

/// Where a session is.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Progress {
    /// The stage the last unit of work belonged to.
    pub stage: Stage,
    /// Units done in that stage.
    pub done: usize,
    /// Units in that stage (may grow as it learns more).
    pub total: usize,
    /// Whether the whole session has finished.
    pub finished: bool,
}

/// When a slice of work should stop: asked before every unit after the first.
pub trait Budget {
    /// True when the slice is used up.
    fn exhausted(&mut self) -> bool;
}

/// Never exhausted: run to the end.
pub struct Unlimited;

impl Budget for Unlimited {
    fn exhausted(&mut self) -> bool {
        false
    }
}

/// At most `n` units of work.
pub struct Units(pub usize);

impl Budget for Units {
    fn exhausted(&mut self) -> bool {
        if self.0 == 0 {
            return true;
        }
        self.0 -= 1;
        false
    }
}

impl<F: FnMut() -> bool> Budget for F {
    fn exhausted(&mut self) -> bool {
        self()
    }
}

/// A scored candidate with the terms of its score.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScoredCandidate {
    /// Pose (working image) and focal length (working pixels).
    #[serde(skip)]
    pub proposal: Proposal,
    /// Inlier correspondences (L of Eq. 1 is finite for all of them).
    pub inliers: usize,
    /// D of Eq. 4 over the inliers, pixels.
    pub d_cost: f64,
    /// G(P) entries in [`crate::score::FEATURE_NAMES`] order.
    pub features: Vec<f64>,
    /// The SVM score (higher is better).
    pub score: f64,
    /// Whether the refinement produced it.
    pub refined: bool,
    /// The verification score after refinement ([`ScoreWeights::verify`] over
    /// [`Session::verification_features`]), the reported score; `None` until refined.
    pub coverage: Option<f64>,
    /// Edge evidence of the pose ([`Session::verification_features`]), of the scored pose until
    /// refinement, of the refined pose after: oriented edge coverage at 1.5, 3 and 5 px
    /// ([`oriented_coverage_counts`]), the rendered edge pixels it is a fraction of, and the
    /// projected box diagonal in pixels.
    #[serde(skip)]
    pub coverages: Option<[f64; 5]>,
    /// Colour evidence of the same pose's outline ([`outline_contrast`]): whether the photo's
    /// colours change where the rendered silhouette ends.
    #[serde(skip)]
    pub contrast: Option<[f64; CONTRAST_DIM]>,
}

enum Cursor {
    Image(usize),
    Model,
    Detectors(usize),
    Correspondences,
    Group,
    Candidates(usize),
    Screening(usize),
    /// The first answer, after screening this many candidates ([`Session::early_unit`]).
    Early(usize),
    Scoring(usize),
    Nms,
    Refinement(usize),
    /// Screening turn `i` of [`Session::turns`].
    Turning(usize),
    /// Refining and verifying the chosen turn `i` ([`Session::turn_refine`]).
    TurnRefinement(usize),
    Finish,
    Done,
}

/// A detection of one model in one photo, run in slices (module docs).
pub struct Session {
    /// The model as given: its interest points, its vertices for the pose distances of RANSAC and
    /// NMS, what the verifications render, what [`Session::mesh`] returns.
    mesh: Mesh,
    /// What the pipeline renders: the model, or for a heavy model its checked stand-in
    /// ([`crate::render::stand_in`], chosen in the model stage) through the detectors, the
    /// candidates, the screening, the scoring and the refinement; the verifications are rendered
    /// of the model itself, so that the reported scores are the model's (`scoring::Of`).
    rendered: Mesh,
    /// How the stand-in compares with the model and its triangles, when there is one.
    stand_in: Option<(StandInCheck, usize)>,
    photo: Photo,
    /// The photo's colour bins, which every pose's outline contrast reads (image unit 0).
    colour_bins: ColourBins,
    options: SessionOptions,
    cursor: Cursor,
    parts: ImageParts,
    features: Option<PhotoFeatures>,
    /// The refinement in progress (resumable, one iteration per unit).
    refiner: Option<Refiner>,
    /// Which of [`REFINE_DEPTH_STARTS`] the refinement in progress started from.
    refine_start: usize,
    /// The best refined pose of the current candidate so far, by coverage at 1.5 px.
    refine_best: Option<(f64, Proposal)>,
    /// The candidate being scored or verified, in parts.
    job: Option<ScoreJob>,
    pyramid: Option<HogPyramid>,
    /// The photo's plain Canny map (module docs, stage 1), once computed.
    plain_edges: Option<EdgeMap>,
    /// With a given start ([`SessionOptions::initial`]): the photo features with the plain map and
    /// its distance transform in place of the inhibited ones, for that start's refinement only.
    plain_features: Option<PhotoFeatures>,
    edges3d: Option<MeshEdges>,
    points: Vec<InterestPoint>,
    /// The model points of the pose distances inside the pipeline (RANSAC's duplicates and
    /// anchored seeds, NMS): its vertices, thinned above [`POSE_POINTS`] (the model stage).
    pose_points: Vec<crate::geometry::Point3>,
    clusters: Vec<ViewpointCluster>,
    solver: Option<LdaSolver>,
    templates: Vec<Template>,
    bank: Option<TemplateBank>,
    matcher: Option<Matcher>,
    detections2d: Vec<TemplateHit>,
    searches: Vec<Search>,
    /// RANSAC's candidates (a given start first), best by (inliers, D), each replaced by its
    /// screened pose as it is screened; after the screening, those kept for scoring.
    raw: Vec<RawCandidate>,
    /// The coverages and outline contrast of `raw[i]` ([`ScoredCandidate::coverages`],
    /// [`ScoredCandidate::contrast`]), measured by the screening.
    screen: Vec<ScreenEvidence>,
    /// How many candidates the screening measured.
    screened: usize,
    /// The outline contrast of the start of the screening's refinement in progress, from its
    /// first iteration's render ([`Session::screen_pose`]).
    screen_start_contrast: Option<[f64; CONTRAST_DIM]>,
    /// The first answer ([`SessionOptions::early_after`]).
    early: early::Early,
    /// The screening's refinement in progress (one iteration per unit).
    screener: Option<Refiner>,
    scored: Vec<ScoredCandidate>,
    kept: Vec<usize>,
    /// The turned poses of the verified parents ([`Session::turned`]), each replaced by its
    /// screened pose as it is screened.
    turns: Vec<Turn>,
    /// The screening scores of the turns screened so far, in `turns` order.
    turn_scores: Vec<f64>,
    /// The indices into `scored` of the turns chosen for refinement.
    turn_refine: Vec<usize>,
    renderer: Renderer,
    scorer: GlobalScorer,
    svm: LinearSvm,
    calibration: Calibration,
    /// The learnt weights of the screening, preselection and verification scores.
    learnt: &'static LearntWeights,
    stats: BackgroundStats,
    result: Option<Detections>,
    /// The indices into `scored` of the reported detections, in their order.
    reported: Vec<usize>,
    /// Every admissible candidate of the search as RANSAC made it, in its order (inliers, then D),
    /// before the cut to [`SessionOptions::score_top`] and the screening ([`Session::search_errors`]).
    searched: Vec<Proposal>,
    /// The kernels' work per stage so far ([`Session::work`]).
    work: std::collections::BTreeMap<Stage, crate::work::Work>,
}

/// Multiply-adds per correspondence unit (about 2–5 ms natively).
const MATCH_UNIT: u64 = 20_000_000;

/// RANSAC samples per candidate unit.
const SEARCH_UNIT: usize = 5;

impl Session {
    /// A session for `mesh` in `photo` (already decoded and capped to its working size).
    pub fn new(mesh: Mesh, photo: Photo, options: SessionOptions) -> Result<Self, SessionError> {
        if let Some(f) = options.focal_px {
            if !(f.is_finite() && f > 0.0 && f < 1e7) {
                return Err(SessionError::BadOption(format!(
                    "the focal length must be a positive number of pixels below 10⁷ (got {f:e})"
                )));
            }
        }
        if options.report_top == 0 {
            return Err(SessionError::BadOption(
                "at least one detection must be reported".into(),
            ));
        }
        let stats = BackgroundStats::embedded().map_err(|e| stage_err("model")(&e))?;
        let svm = LinearSvm::shipped().map_err(|e| stage_err("scoring")(&e))?;
        let calibration = Calibration::shipped_for(options.focal_px.is_some())
            .map_err(|e| stage_err("scoring")(&e))?;
        let learnt = LearntWeights::shipped()?;
        Ok(Self {
            rendered: mesh.clone(),
            mesh,
            stand_in: None,
            colour_bins: ColourBins::default(),
            photo,
            options,
            cursor: Cursor::Image(0),
            parts: ImageParts::default(),
            features: None,
            refiner: None,
            refine_start: 0,
            refine_best: None,
            job: None,
            pyramid: None,
            plain_edges: None,
            plain_features: None,
            edges3d: None,
            points: Vec::new(),
            pose_points: Vec::new(),
            clusters: Vec::new(),
            solver: None,
            templates: Vec::new(),
            bank: None,
            matcher: None,
            detections2d: Vec::new(),
            searches: Vec::new(),
            raw: Vec::new(),
            screen: Vec::new(),
            screened: 0,
            screen_start_contrast: None,
            early: early::Early::default(),
            screener: None,
            scored: Vec::new(),
            kept: Vec::new(),
            turns: Vec::new(),
            turn_scores: Vec::new(),
            turn_refine: Vec::new(),
            renderer: Renderer::new(),
            scorer: GlobalScorer::new(),
            svm,
            calibration,
            learnt,
            stats,
            result: None,
            reported: Vec::new(),
            searched: Vec::new(),
            work: std::collections::BTreeMap::new(),
        })
    }

    /// The working width and height.
    fn size(&self) -> (u32, u32) {
        (self.photo.rgb.width(), self.photo.rgb.height())
    }

    /// The known focal length in working pixels.
    fn known_focal(&self) -> Option<f64> {
        self.options.focal_px.map(|f| f * self.photo.scale)
    }

    /// Does work until `budget` is exhausted (at least one unit) or the session finishes.
    pub fn step(&mut self, budget: &mut dyn Budget) -> Result<Progress, SessionError> {
        let mut first = true;
        loop {
            if matches!(self.cursor, Cursor::Done) {
                return Ok(self.progress());
            }
            if !first && budget.exhausted() {
                return Ok(self.progress());
            }
            first = false;
            let (stage, before) = (self.stage(), crate::work::snapshot());
            let done = self.unit();
            *self.work.entry(stage).or_default() += crate::work::snapshot() - before;
            done?;
        }
    }

    /// The kernels' work so far per stage, in stage order ([`crate::work`]): the same inputs and
    /// options give the same counts natively and in wasm.
    pub fn work(&self) -> impl Iterator<Item = (Stage, crate::work::Work)> + '_ {
        self.work.iter().map(|(&s, &w)| (s, w))
    }

    /// Runs to the end; `on_unit` is called after every unit with the progress (the CLI times stages
    /// with it).
    pub fn run(&mut self, mut on_unit: impl FnMut(&Progress)) -> Result<&Detections, SessionError> {
        while !matches!(self.cursor, Cursor::Done) {
            let p = self.step(&mut Units(0))?;
            on_unit(&p);
        }
        self.result.as_ref().ok_or_else(|| SessionError::Stage {
            stage: "done",
            message: "no result".into(),
        })
    }

    /// The stage the next unit belongs to.
    pub fn stage(&self) -> Stage {
        match self.cursor {
            Cursor::Image(_) => Stage::Image,
            Cursor::Model => Stage::Model,
            Cursor::Detectors(_) => Stage::Detectors,
            Cursor::Correspondences => Stage::Correspondences,
            Cursor::Group | Cursor::Candidates(_) => Stage::Candidates,
            Cursor::Screening(_) | Cursor::Early(_) | Cursor::Scoring(_) | Cursor::Nms => {
                Stage::Scoring
            }
            Cursor::Refinement(_)
            | Cursor::Turning(_)
            | Cursor::TurnRefinement(_)
            | Cursor::Finish => Stage::Refinement,
            Cursor::Done => Stage::Done,
        }
    }

    /// Renders per screened candidate ([`Self::screen_unit`]).
    fn screen_renders(&self) -> usize {
        self.options.screen_iterations as usize + 1
    }

    /// Where the session is.
    pub fn progress(&self) -> Progress {
        let (done, total) = match self.cursor {
            Cursor::Image(i) => (i, IMAGE_UNITS),
            Cursor::Model => (0, 1),
            Cursor::Detectors(c) => (c, self.clusters.len()),
            Cursor::Correspondences => match (&self.matcher, &self.bank) {
                (Some(m), Some(b)) => {
                    let p = m.progress(b);
                    (p.done, p.total)
                }
                _ => (0, 1),
            },
            Cursor::Group => (0, 1),
            Cursor::Candidates(g) => (g, self.searches.len()),
            // A screened candidate (a render per refinement iteration and one more) counts a third
            // of a scored one (G(P)) per render; progress moves per candidate.
            Cursor::Screening(i) | Cursor::Early(i) => {
                let s = self.screen_renders();
                (
                    s * i,
                    s * self.raw.len() + 3 * self.raw.len().min(self.options.full_top),
                )
            }
            Cursor::Scoring(i) => {
                let s = self.screen_renders();
                (
                    s * self.screened + 3 * i,
                    s * self.screened + 3 * self.raw.len(),
                )
            }
            Cursor::Nms => (1, 1),
            // A refined candidate counts as much as a screening of all its turns.
            Cursor::Refinement(i) => (i, self.refinements() + self.turn_work()),
            Cursor::Turning(i) => (
                self.refinements() + i / (TURN_STEPS - 1),
                self.refinements() + self.turn_work(),
            ),
            Cursor::TurnRefinement(i) => (
                self.refinements() + self.turns.len().div_ceil(TURN_STEPS - 1) + i,
                self.refinements() + self.turn_work(),
            ),
            Cursor::Finish => (1, 1),
            Cursor::Done => (1, 1),
        };
        Progress {
            stage: self.stage(),
            done,
            total,
            finished: matches!(self.cursor, Cursor::Done),
        }
    }

    /// One indivisible unit of work.
    fn unit(&mut self) -> Result<(), SessionError> {
        self.cursor = match std::mem::replace(&mut self.cursor, Cursor::Done) {
            Cursor::Image(i) => {
                if !self.image_unit(i)? {
                    Cursor::Image(i)
                } else if i + 1 < IMAGE_UNITS {
                    Cursor::Image(i + 1)
                } else {
                    Cursor::Model
                }
            }
            Cursor::Model => {
                self.model_unit()?;
                Cursor::Detectors(0)
            }
            Cursor::Detectors(c) => {
                if c < self.clusters.len() {
                    self.train_cluster(c)?;
                    Cursor::Detectors(c + 1)
                } else {
                    let options = LdaOptions::default();
                    self.bank = Some(TemplateBank {
                        points: self.points.clone(),
                        clusters: self.clusters.clone(),
                        templates: std::mem::take(&mut self.templates),
                        options,
                    });
                    self.matcher = Some(Matcher::new(detect_options()));
                    Cursor::Correspondences
                }
            }
            Cursor::Correspondences => {
                let (Some(m), Some(b), Some(p)) = (
                    self.matcher.as_mut(),
                    self.bank.as_ref(),
                    self.pyramid.as_ref(),
                ) else {
                    return Err(stage_err("correspondences")(&"the detectors are missing"));
                };
                if m.step(b, p, MATCH_UNIT).finished {
                    self.detections2d = self
                        .matcher
                        .take()
                        .map(Matcher::into_correspondences)
                        .unwrap_or_default();
                    Cursor::Group
                } else {
                    Cursor::Correspondences
                }
            }
            Cursor::Group => {
                self.group_searches()?;
                Cursor::Candidates(0)
            }
            Cursor::Candidates(g) => {
                if g < self.searches.len() {
                    if self.searches[g].step(SEARCH_UNIT) {
                        Cursor::Candidates(g + 1)
                    } else {
                        Cursor::Candidates(g)
                    }
                } else {
                    self.rank_candidates();
                    Cursor::Screening(0)
                }
            }
            Cursor::Early(i) => {
                if self.early_unit(i)? {
                    Cursor::Screening(i)
                } else {
                    Cursor::Early(i)
                }
            }
            Cursor::Screening(i) => {
                if self.early_due(i) {
                    Cursor::Early(i)
                } else if i < self.raw.len() {
                    match self.screen_unit(i)? {
                        Some(evidence) => {
                            self.screen.push(evidence);
                            Cursor::Screening(i + 1)
                        }
                        None => Cursor::Screening(i),
                    }
                } else {
                    self.screen_candidates();
                    Cursor::Scoring(0)
                }
            }
            Cursor::Scoring(i) => {
                if i < self.raw.len() {
                    let RawCandidate {
                        proposal,
                        inliers,
                        d_cost,
                    } = self.raw[i];
                    let evidence = self.screen.get(i).copied();
                    let mut job = self.job.take().unwrap_or_else(|| ScoreJob {
                        coverages: evidence.map(|e| e.coverages),
                        contrast: evidence.map(|e| e.contrast),
                        ..ScoreJob::new(proposal, inliers, d_cost, false)
                    });
                    match self.score_unit(&mut job)? {
                        Some(s) => {
                            self.scored.push(s);
                            Cursor::Scoring(i + 1)
                        }
                        None => {
                            self.job = Some(job);
                            Cursor::Scoring(i)
                        }
                    }
                } else {
                    Cursor::Nms
                }
            }
            Cursor::Nms => {
                self.kept = self.suppress();
                Cursor::Refinement(0)
            }
            Cursor::Refinement(i) => {
                if i < self.refinements() {
                    if self.refine_unit(self.kept[i], i)? {
                        if self.answer_is_clear(i + 1) {
                            Cursor::Finish
                        } else {
                            Cursor::Refinement(i + 1)
                        }
                    } else {
                        Cursor::Refinement(i)
                    }
                } else {
                    self.turns = self.turned();
                    Cursor::Turning(0)
                }
            }
            Cursor::Turning(i) => {
                if i < self.turns.len() {
                    let Turn {
                        proposal, inliers, ..
                    } = self.turns[i];
                    match self.screen_pose(proposal, inliers, false)? {
                        Some(Screened {
                            pose: kept,
                            evidence,
                        }) => {
                            self.turns[i].proposal = kept;
                            self.turn_scores.push(self.screening_score_of(
                                kept,
                                inliers,
                                Some(evidence),
                            ));
                            Cursor::Turning(i + 1)
                        }
                        None => Cursor::Turning(i),
                    }
                } else {
                    self.choose_turns();
                    Cursor::TurnRefinement(0)
                }
            }
            Cursor::TurnRefinement(i) => match self.turn_refine.get(i).copied() {
                Some(index) => {
                    if self.refine_unit(index, 0)? {
                        Cursor::TurnRefinement(i + 1)
                    } else {
                        Cursor::TurnRefinement(i)
                    }
                }
                None => Cursor::Finish,
            },
            Cursor::Finish => {
                self.finish();
                Cursor::Done
            }
            Cursor::Done => Cursor::Done,
        };
        Ok(())
    }
}
