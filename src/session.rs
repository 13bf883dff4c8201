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
//!    (docs/RESULTS.md). Then the **turns**: the best verified poses are turned about the model's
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

use crate::detect::lda::{LdaOptions, LdaSolver, Template, TemplateBank};
use crate::detect::viewpoints::{ViewpointCluster, ViewpointOptions, viewpoint_clusters};
use crate::detect::{BackgroundStats, DetectOptions, Matcher, TemplateHit, pyramid_params};
use crate::detection::{BBox, Detection, Detections};
use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use crate::geometry::pnp::FocalRange;
use crate::geometry::{Point2, Point3};
use crate::image::canny::{CannyParams, EdgeMap, canny_auto_from_gradients};
use crate::image::decode::Photo;
use crate::image::distance::{DistanceMap, distance_transform};
use crate::image::gradient::Gradients;
use crate::image::gray::{GrayF32, rgb_to_gray};
use crate::image::hog::{HogBuilder, HogFinisher, HogLevel, HogMap, HogPyramid, hog_pyramid_level};
use crate::image::lbp::{LbpCodes, LbpMethod, local_binary_pattern_rows};
#[cfg(doc)]
use crate::image::superpixels::EDGE_CHUNK;
use crate::image::superpixels::{Segmenter, SuperpixelParams, Superpixels};
use crate::model::edges::MeshEdges;
use crate::model::interest::{InterestOptions, InterestPoint, interest_points};
use crate::model::mesh::Mesh;
use crate::render::Renderer;
use crate::render::stand_in::{StandInCheck, stand_in};
use crate::rng::Pcg32;
use crate::score::contrast::{CONTRAST_DIM, outline_contrast, pose_contrast};
use crate::score::image_side::{FINE_SBIN, PhotoParams};
use crate::score::refine::{
    Refiner, diagonal, oriented_coverage_counts, oriented_coverages, render_coverage_counts,
};
use crate::score::{
    Calibration, GlobalScorer, LinearSvm, NmsOptions, PhotoFeatures, Proposal, RefineOptions,
    non_maximum_suppression,
};
use crate::search::{Correspondence, FocalMode, Search, SearchCamera, SearchConfig};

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
    /// Of those, the candidates (best by the screening score, [`SCREEN_WEIGHTS`]: edge coverage,
    /// inliers, size, one render each) that get G(P) and the SVM score. Default: 32 (on the 36
    /// validation scenes a correct candidate among the 16 chosen for refinement in 21 scenes, 19
    /// with all 96; docs/RESULTS.md, session 5).
    pub full_top: usize,
    /// Refinement iterations each screened candidate gets before its edge coverage is measured
    /// ([`quick_refine`](crate::score::refine::quick_refine), silhouette only with the default schedule; the start is kept when it
    /// screens better): a rough correct candidate covers few of its edges at 1.5–5 px and was
    /// screened out before it could be refined. 0: the candidates as RANSAC gave them. Default:
    /// [`SCREEN_ITERATIONS`].
    pub screen_iterations: u32,
    /// Of the screening's refinement iterations, those after the first that render at half
    /// resolution ([`RefineOptions::coarse_iterations`]; the evidence the screening measures, at
    /// the start and the end, stays at full resolution). Default: 0.
    pub screen_coarse: u32,
    /// Candidates refined on the global alignment after NMS; only refined candidates are
    /// reported. Default: 16.
    pub refine_top: usize,
    /// Refinement iterations per candidate and start. Default: 10.
    pub refine_iterations: u32,
    /// Of those, the iterations after the first that render at half resolution
    /// ([`RefineOptions::coarse_iterations`]). Default: 0.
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
    /// without turns, 139 / 138 with them, for 1.19× the time per image; docs/RESULTS.md, session 10).
    pub turn_parents: usize,
    /// Turns per parent refined and verified (the best by the screening score); 0: no turns.
    /// Default: 2 (all
    /// eleven gave the same correct tops on 72 validation scenes, 52, at five times the turns' cost).
    pub turn_keep: usize,
    /// Work that stops when the answer is clear: once at least [`SessionOptions::stop_after`]
    /// candidates are refined and verified, the rest of the refinement and the turns are skipped
    /// when the best verified detection so far has at least this calibrated confidence against the
    /// others verified so far ([`Calibration`](crate::score::confidence::Calibration)). `None`:
    /// never. Default: `None`.
    pub stop_confidence: Option<f64>,
    /// Refinements verified before [`SessionOptions::stop_confidence`] is asked. Default: 4.
    pub stop_after: usize,
    /// Detections reported. Default: 5.
    pub report_top: usize,
    /// A starting pose and focal length (working pixels), e.g. from the labelling tool: it joins
    /// the candidates, is always refined (on the plain Canny map, where every edge helps a pose
    /// already close; the search's candidates on the inhibited one) and verified first, and its
    /// refined pose is reported first (the other detections follow). Default: `None`.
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
            refine_top: 16,
            refine_iterations: 10,
            refine_coarse: 0,
            refine_starts: 3,
            refine_starts_top: 8,
            turn_parents: 2,
            turn_keep: 2,
            stop_confidence: None,
            stop_after: 4,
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

/// Photo features computed in separate units (each an indivisible step).
#[derive(Default)]
struct ImageParts {
    gray: Option<GrayF32>,
    edges: Option<EdgeMap>,
    distance: Option<DistanceMap>,
    gradients: Option<Gradients>,
    edge_hog: Option<HogMap>,
    superpixels: Option<Superpixels>,
    segmenter: Option<Segmenter>,
    lbp: Option<LbpCodes>,
    /// The LBP codes so far and the next row.
    lbp_codes: Option<Vec<u16>>,
    lbp_row: usize,
    /// The edge map as an image (for the fine HOG and the detectors' pyramid) and the pyramid's
    /// levels so far.
    edge_gray: Option<GrayF32>,
    levels: Vec<HogLevel>,
    /// The fine HOG of the edge map, a band of rows per unit, then its block normalisation.
    edge_hog_builder: Option<HogBuilder>,
    edge_hog_finisher: Option<HogFinisher>,
}

/// A candidate scored in parts: G(P) through [`GlobalScorer::begin`] and [`GlobalScorer::resume`] (a
/// part per unit), then the SVM score and the coverages (one unit).
struct ScoreJob {
    proposal: Proposal,
    inliers: usize,
    d_cost: f64,
    refined: bool,
    started: bool,
    features: Option<[f64; crate::score::FEATURE_DIM]>,
    /// The pose's coverages and outline contrast when the screening measured them already.
    coverages: Option<[f64; 5]>,
    contrast: Option<[f64; CONTRAST_DIM]>,
}

impl ScoreJob {
    fn new(proposal: Proposal, inliers: usize, d_cost: f64, refined: bool) -> Self {
        Self {
            proposal,
            inliers,
            d_cost,
            refined,
            started: false,
            features: None,
            coverages: None,
            contrast: None,
        }
    }
}

enum Cursor {
    Image(usize),
    Model,
    Detectors(usize),
    Correspondences,
    Group,
    Candidates(usize),
    Screening(usize),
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

/// The detection options of the session.
/// Each template keeps its best [`DETECTIONS_PER_LEVEL`] on every pyramid level, not its best 10
/// over all levels: the finest level has the most windows, so a global top 10 falls almost wholly
/// on it and the level where the object's size matches the template is left with none
/// (docs/RESULTS.md, "per-level detections").
fn detect_options() -> DetectOptions {
    DetectOptions {
        keep_per_level: DETECTIONS_PER_LEVEL,
        ..DetectOptions::default()
    }
}

/// Detections kept per template and pyramid level.
const DETECTIONS_PER_LEVEL: usize = 3;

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

/// A rendered edge pixel is covered when a photo edge of its direction lies this close, pixels
/// (three radii: the verification score weighs them, [`ScoreWeights::verify`]).
const COVERAGE_RADII_PX: [f32; 3] = [1.5, 3.0, 5.0];

/// Length of [`Session::verification_features`].
pub const VERIFY_DIM: usize = 19;

/// The learnt weights over [`Session::verification_features`], one set per focal-length mode (the
/// candidates' errors differ: with f unknown a pose is only as good as its focal length). Learnt by
/// `scripts/train_verify.py` (logistic regression, λ = 0.01; `--kind pre` for the preselection)
/// from `examples/collect_verify.rs` runs over 168 training scenes (seeds 101 and 102 over the
/// training photos); validation batches clean, 1 and 2: verification top-1 45 → 48 of 72 with the
/// outline's colour evidence, preselection top-16 49 → 50 (docs/RESULTS.md, session 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreWeights {
    /// The preselection score over unrefined candidates: it orders them (and their NMS) for
    /// refinement. Positives: Eq. 9 below 0.1 before refinement.
    pub preselect: [f64; VERIFY_DIM],
    /// The verification score over refined candidates: the reported score (a logit, higher is
    /// better). Positives: Eq. 9 below 0.1.
    pub verify: [f64; VERIFY_DIM],
}

/// [`ScoreWeights`] with the focal length known.
pub const KNOWN_FOCAL_WEIGHTS: ScoreWeights = ScoreWeights {
    preselect: [
        2.28946, -6.55581, 3.61954, -2.86372, 9.15396, 2.13416, 2.35224, -7.04009, 5.69744,
        -2.75479, -9.95009, 0.419053, 0.274621, 2.81203, 0.788407, -2.70596, 5.10423, -0.387346,
        -5.35181,
    ],
    verify: [
        -0.590506, -1.76176, -0.360391, -0.979493, 8.28363, 1.27342, -0.0502743, 0.32502, 0.694848,
        -1.95469, -3.33976, -0.355949, 0.356278, 1.91474, 1.11654, 0.713369, 3.37727, 1.37521,
        -4.4192,
    ],
};

/// The screening score over the entries of [`Session::verification_features`] known before G(P)
/// (oriented coverage at 1.5/3/5 px, inliers, covered edge pixels, projected size, the outline's
/// colour evidence; the others weigh 0): which of the [`SessionOptions::score_top`] candidates get
/// G(P). Learnt by `scripts/train_verify.py --kind pre --k 32 --lambda 0.001 --columns
/// 0,1,2,11,13,14,15,16,17` over the screened candidates (after the screening's refinement,
/// `examples/collect_screen.rs`) of 120 training scenes (positive: Eq. 9 below 0.1):
/// validation scenes with a positive among their top 32, 52 of 72 without the colour evidence, 53
/// with it (train 82 → 85 of 120; 91 have one among all 192); docs/RESULTS.md, session 9.
pub const SCREEN_WEIGHTS: [f64; VERIFY_DIM] = [
    3.50508, -1.69379, 2.55508, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.251489, 0.0, 3.43361,
    -0.521078, -5.41247, 4.78157, -1.22368, -3.76376,
];

/// The default of [`SessionOptions::screen_iterations`]. Correct tops over the 216 validation
/// scenes with f known (`scripts/eval-batches.sh`, RANSAC seeds 1 / 2): 0 iterations 100 / 103, 2
/// 112, 4 119 / 116, 6 122 / 120, 8 122; f estimated, 0 → 6: 33 → 49 (seed 1). Native time per image
/// with f known 1.37 → 2.53 s (docs/RESULTS.md, session 8).
pub const SCREEN_ITERATIONS: u32 = 6;

/// [`ScoreWeights`] with the focal length estimated.
pub const UNKNOWN_FOCAL_WEIGHTS: ScoreWeights = KNOWN_FOCAL_WEIGHTS;

/// Before refinement, NMS suppresses a candidate by box overlap only once this many kept ones overlap
/// it ([`NmsOptions::max_overlapping`]): several poses per image region reach refinement, so a wrong
/// pose scored first cannot remove the right one before verification (known-f sym AP@0.1 on the
/// second validation batch 0.25 → 0.48 with 2, the same with 3; session 6, on the 36 clean
/// validation scenes: a correct refined candidate in 19 with 2, 21 with 4, the same with 8, where
/// the pose NMS binds).
const PRE_NMS_OVERLAPPING: usize = 4;

/// The starts of a candidate's refinement: its translation scaled by these factors (the model moved
/// along the ray through its origin: the same place in the image, 6 % nearer or farther). ICP on
/// edges converges to the true pose from a start on one side of it in depth and stalls from the
/// other (a start too near lays its outline over the background's edges); of the three refined
/// poses the one whose edges the photo covers best is kept. From nudged true poses of the 36 clean
/// validation scenes (rotation ~6°, depth ±8 %, `examples/refine_conv.rs`, FP_NUDGE=2): Eq. 9 below
/// 0.01 after refinement for 47 of 144 with one start, 72 with these three (58 with one start and
/// 30 iterations instead of 10).
pub const REFINE_DEPTH_STARTS: [f64; 3] = [1.0, 1.06, 0.94];

/// The coverage entries of [`ScoredCandidate::coverages`] from oriented coverage counts (zeros when
/// nothing renders): the fractions covered at [`COVERAGE_RADII_PX`], the rendered edge pixels, the
/// projected box diagonal.
fn coverage_entries(
    mesh: &Mesh,
    pose: &Proposal,
    counts: Option<&(Vec<usize>, usize)>,
    w: u32,
    h: u32,
) -> [f64; 5] {
    let (hits, n) = counts.map_or((&[][..], 1), |(hits, n)| (&hits[..], *n));
    let frac = |i: usize| hits.get(i).copied().unwrap_or(0) as f64 / n.max(1) as f64;
    [
        frac(0),
        frac(1),
        frac(2),
        n as f64,
        diagonal(mesh, pose, w, h).unwrap_or(0.0),
    ]
}

/// Short names of the entries of [`Session::verification_features`], in order (for reports and the
/// page's score bars).
pub const VERIFY_NAMES: [&str; VERIFY_DIM] = [
    "coverage 1.5 px",
    "coverage 3 px",
    "coverage 5 px",
    "HOG cosine",
    "HOG cosine (in proposal)",
    "region",
    "chamfer τ=10",
    "chamfer τ=25",
    "chamfer τ=50",
    "chamfer τ=∞",
    "texture",
    "inliers / 20",
    "SVM score (Eq. 1)",
    "covered edge pixels (log)",
    "projected size (log)",
    "colour χ² 3 px",
    "colour χ² wide",
    "colour steps",
    "bias",
];

/// A detection of one model in one photo, run in slices (module docs).
pub struct Session {
    /// The model as given: its interest points, its vertices for the pose distances of RANSAC and
    /// NMS, what [`Session::mesh`] returns.
    mesh: Mesh,
    /// What the pipeline renders: the model, or for a heavy model its checked stand-in
    /// ([`crate::render::stand_in`], chosen in the model stage) through the detectors, the
    /// candidates, the screening and the scoring; the model itself from the refinement on, so that
    /// the reported poses and scores are the model's.
    rendered: Mesh,
    /// How the stand-in compares with the model and its triangles, when there is one.
    stand_in: Option<(StandInCheck, usize)>,
    photo: Photo,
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
    clusters: Vec<ViewpointCluster>,
    solver: Option<LdaSolver>,
    templates: Vec<Template>,
    bank: Option<TemplateBank>,
    matcher: Option<Matcher>,
    detections2d: Vec<TemplateHit>,
    searches: Vec<Search>,
    raw: Vec<(Proposal, usize, f64)>,
    /// The coverages and outline contrast of `raw[i]` ([`ScoredCandidate::coverages`],
    /// [`ScoredCandidate::contrast`]), measured by the screening.
    screen: Vec<([f64; 5], [f64; CONTRAST_DIM])>,
    /// How many candidates the screening measured.
    screened: usize,
    /// The outline contrast of the start of the screening's refinement in progress, from its
    /// first iteration's render ([`Session::screen_pose`]).
    screen_start_contrast: Option<[f64; CONTRAST_DIM]>,
    /// The screening's refinement in progress (one iteration per unit).
    screener: Option<Refiner>,
    scored: Vec<ScoredCandidate>,
    kept: Vec<usize>,
    /// The turned poses of the verified parents ([`Session::turned`]): pose, the parent's inliers,
    /// D and index in `scored`; each replaced by its screened pose as it is screened.
    turns: Vec<(Proposal, usize, f64, usize)>,
    /// The screening scores of the turns screened so far, in `turns` order.
    turn_scores: Vec<f64>,
    /// The indices into `scored` of the turns chosen for refinement.
    turn_refine: Vec<usize>,
    renderer: Renderer,
    scorer: GlobalScorer,
    svm: LinearSvm,
    calibration: Calibration,
    stats: BackgroundStats,
    result: Option<Detections>,
}

/// Positions of a turn about the model's vertical axis ([`Session::turned`]): the parent and
/// TURN_STEPS − 1 turns, 30° apart.
const TURN_STEPS: usize = 12;

/// Units of [`Session::step`] in the image stage.
const IMAGE_UNITS: usize = 11;
/// LBP neighbours (the f_texture codes, P = 8, R = 1).
const LBP_P: u32 = 8;
/// Rows of LBP codes per image unit.
const LBP_ROWS: usize = 96;
/// Pixel rows of the fine edge HOG per image unit.
const HOG_ROWS: usize = 120;
/// Rows of cells of the fine edge HOG's block normalisation per image unit (60 px).
const HOG_CELL_ROWS: usize = 30;
/// Multiply-adds per correspondence unit (about 2–5 ms natively).
const MATCH_UNIT: u64 = 20_000_000;
/// Seed groups (cluster × scale) searched by RANSAC.
const MAX_SEED_GROUPS: usize = 32;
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
        let calibration = Calibration::shipped().map_err(|e| stage_err("scoring")(&e))?;
        Ok(Self {
            rendered: mesh.clone(),
            mesh,
            stand_in: None,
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
            stats,
            result: None,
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
            self.unit()?;
        }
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
            Cursor::Screening(_) | Cursor::Scoring(_) | Cursor::Nms => Stage::Scoring,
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
            Cursor::Screening(i) => {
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
            Cursor::Screening(i) => {
                if i < self.raw.len() {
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
                    let (proposal, inliers, d_cost) = self.raw[i];
                    let (coverages, contrast) = self.screen.get(i).copied().unzip();
                    let mut job = self.job.take().unwrap_or_else(|| ScoreJob {
                        coverages,
                        contrast,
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
                // The refinement and the verification work on the model itself: the stand-in
                // only chooses which candidates get there.
                if self.stand_in.is_some() {
                    self.rendered = self.mesh.clone();
                }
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
                    let (pose, inliers, _, _) = self.turns[i];
                    match self.screen_pose(pose, inliers)? {
                        Some((kept, evidence)) => {
                            self.turns[i].0 = kept;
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

    /// Image unit `i`; false when it needs more calls (the superpixels run in [`Segmenter`] steps,
    /// the fine HOG [`HOG_ROWS`] rows per call, the LBP codes [`LBP_ROWS`] rows per call, the HOG
    /// pyramid a level per call).
    fn image_unit(&mut self, i: usize) -> Result<bool, SessionError> {
        let e = stage_err("image");
        let p = &mut self.parts;
        let canny = PhotoParams::default().canny;
        match i {
            0 => p.gray = Some(rgb_to_gray(&self.photo.rgb).map_err(|x| e(&x))?),
            1 => {
                // The Sobel gradients of the smoothed grey image serve both Canny and the refinement.
                let g = p.gray.as_ref().ok_or_else(|| e(&"no grey image"))?;
                p.gradients =
                    Some(PhotoFeatures::smoothed_gradients(g, canny.sigma).map_err(|x| e(&x))?);
            }
            2 => {
                let g = p.gradients.as_ref().ok_or_else(|| e(&"no gradients"))?;
                let plain = CannyParams {
                    surround: 0.0,
                    ..canny
                };
                self.plain_edges = Some(canny_auto_from_gradients(g, &plain).map_err(|x| e(&x))?.0);
            }
            3 => {
                // The same gradients after surround inhibition (a unit of its own: the surround's
                // blur costs about as much as Canny).
                let g = p.gradients.as_ref().ok_or_else(|| e(&"no gradients"))?;
                p.edges = Some(canny_auto_from_gradients(g, &canny).map_err(|x| e(&x))?.0);
            }
            4 => {
                p.distance = Some(distance_transform(
                    p.edges.as_ref().ok_or_else(|| e(&"no edges"))?,
                ))
            }
            5 => {
                if p.edge_hog_finisher.is_none() {
                    let edges = p.edges.as_ref().ok_or_else(|| e(&"no edges"))?;
                    let gray = p.edge_gray.get_or_insert_with(|| edges.to_gray());
                    let builder = match p.edge_hog_builder.as_mut() {
                        Some(b) => b,
                        None => p
                            .edge_hog_builder
                            .insert(HogBuilder::new(gray, FINE_SBIN).map_err(|x| e(&x))?),
                    };
                    if !builder.is_done() {
                        builder.rows(gray, HOG_ROWS).map_err(|x| e(&x))?;
                        return Ok(false);
                    }
                    // Then the block normalisation, HOG_CELL_ROWS rows of cells per call.
                    p.edge_hog_finisher = p.edge_hog_builder.take().map(|b| b.finisher(None));
                    return Ok(false);
                }
                let finisher = p.edge_hog_finisher.as_mut().ok_or_else(|| e(&"no HOG"))?;
                if !finisher.rows(HOG_CELL_ROWS) {
                    return Ok(false);
                }
                p.edge_hog = p.edge_hog_finisher.take().map(HogFinisher::into_map);
            }
            6 => {
                let seg = match p.segmenter.as_mut() {
                    Some(seg) => seg,
                    None => p.segmenter.insert(
                        Segmenter::rgb(&self.photo.rgb, &SuperpixelParams::default())
                            .map_err(|x| e(&x))?,
                    ),
                };
                match seg.step().map_err(|x| e(&x))? {
                    Some(sp) => {
                        p.superpixels = Some(sp);
                        p.segmenter = None;
                    }
                    None => return Ok(false),
                }
            }
            7 => {
                let g = p.gray.as_ref().ok_or_else(|| e(&"no grey image"))?;
                let (w, h) = (g.w(), g.h());
                let codes = p.lbp_codes.get_or_insert_with(|| vec![0; w * h]);
                let row = p.lbp_row;
                local_binary_pattern_rows(
                    g,
                    LBP_P,
                    1.0,
                    LbpMethod::Uniform,
                    row..row + LBP_ROWS,
                    codes,
                )
                .map_err(|x| e(&x))?;
                p.lbp_row += LBP_ROWS;
                if p.lbp_row < h {
                    return Ok(false);
                }
                let codes = p.lbp_codes.take().unwrap_or_default();
                p.lbp = Some(LbpCodes {
                    width: g.width,
                    height: g.height,
                    p: LBP_P,
                    method: LbpMethod::Uniform,
                    codes,
                });
            }
            8 => {
                let edges = p.edges.as_ref().ok_or_else(|| e(&"no edges"))?;
                let gray = p.edge_gray.get_or_insert_with(|| edges.to_gray());
                match hog_pyramid_level(gray, &pyramid_params(), p.levels.len())
                    .map_err(|x| e(&x))?
                {
                    Some(level) => {
                        p.levels.push(level);
                        return Ok(false);
                    }
                    None => {
                        p.edge_gray = None;
                        self.pyramid = Some(HogPyramid {
                            levels: std::mem::take(&mut p.levels),
                        });
                    }
                }
            }
            9 => {
                let missing = || e(&"a photo feature is missing");
                let f = PhotoFeatures::from_parts(
                    p.gray.take().ok_or_else(missing)?,
                    p.edges.take().ok_or_else(missing)?,
                    p.distance.take().ok_or_else(missing)?,
                    p.gradients.take().ok_or_else(missing)?,
                    p.edge_hog.take().ok_or_else(missing)?,
                    p.superpixels.take().ok_or_else(missing)?,
                    p.lbp.take().ok_or_else(missing)?,
                )
                .map_err(|x| e(&x))?;
                self.features = Some(f);
            }
            10 => {
                // A given start is already close: every edge of the plain map (a crease between
                // two grained panels, a thin leg before a pattern) helps align it, where the
                // inhibited map fades an outline beside a dense pattern (tests/session.rs: from a
                // start 0.024 off on LACK before a checked background, 0.026 refined on the plain
                // map, 0.10 on the inhibited one). A copy of the features, made only then.
                if self.options.initial.is_some() {
                    let f = self
                        .features
                        .as_ref()
                        .ok_or_else(|| e(&"no photo features"))?;
                    let edges = self
                        .plain_edges
                        .clone()
                        .ok_or_else(|| e(&"no plain edges"))?;
                    let mut plain = f.clone();
                    plain.distance = distance_transform(&edges);
                    plain.edges = edges;
                    self.plain_features = Some(plain);
                }
            }
            _ => return Err(e(&format!("no image unit {i}"))),
        }
        Ok(true)
    }

    /// The model's interest points, viewpoint clusters and edges, and for a heavy model the stand-in
    /// the rest of the pipeline renders (one unit: 40–140 ms natively for models of 5 000–32 000
    /// triangles, nothing for lighter ones).
    fn model_unit(&mut self) -> Result<(), SessionError> {
        let edges = MeshEdges::new(&self.mesh);
        self.points = interest_points(&self.mesh, &edges, &InterestOptions::default());
        self.clusters = viewpoint_clusters(&self.mesh, &ViewpointOptions::default());
        if let Some((lighter, check)) = stand_in(&self.mesh) {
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

    fn train_cluster(&mut self, c: usize) -> Result<(), SessionError> {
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

    /// One RANSAC search per seed: a viewpoint cluster at the scale its templates fired at.
    ///
    /// A template trained at the cluster's canonical view (the model [`ViewpointOptions::diameter_px`]
    /// across at focal length f_c) that fires at a pyramid level of scale s (level pixels per photo
    /// pixel) says the object is 1/s times the canonical size in the photo, i.e. at depth
    /// z_c · s · f / f_c. Correspondences of the cluster within ±1.5 pyramid levels of s form the group;
    /// the best [`MAX_SEED_GROUPS`] groups by summed per-point score are searched.
    fn group_searches(&mut self) -> Result<(), SessionError> {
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
        let vertices: Vec<Point3> = self.mesh.positions().to_vec();
        let config = SearchConfig {
            max_candidates: self.options.candidates_per_seed,
            max_iterations: self.options.iterations_per_seed,
            ..SearchConfig::default()
        };
        let step =
            crate::geometry::det::pow(2.0, 1.5 / pyramid_params().levels_per_octave as f64) as f32;
        let mut groups: Vec<(f64, usize, f32)> = Vec::new();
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
                groups.push((weight, cluster.id, sc));
            }
        }
        groups.sort_by(|a, b| {
            b.0.total_cmp(&a.0)
                .then(a.1.cmp(&b.1))
                .then(a.2.total_cmp(&b.2))
        });
        groups.truncate(MAX_SEED_GROUPS);
        self.searches.clear();
        for (_, cluster_id, sc) in groups {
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
    fn admissible(&self, p: &Proposal) -> bool {
        let (w, h) = self.size();
        let range = FocalRange::for_image(w, h);
        plausible(&self.rendered, p, w, h)
            && (self.known_focal().is_some() || range.admits(p.focal_px))
    }

    /// All RANSAC candidates, best by (inliers, D) first, the top `score_top` kept.
    fn rank_candidates(&mut self) {
        let mut all: Vec<(Proposal, usize, f64)> = self
            .searches
            .iter()
            .flat_map(|s| {
                s.candidates().iter().map(|c| {
                    (
                        Proposal {
                            pose: c.pose,
                            focal_px: c.focal_px,
                        },
                        c.inliers.len(),
                        c.cost,
                    )
                })
            })
            .filter(|(p, _, c)| c.is_finite() && self.admissible(p))
            .collect();
        all.sort_by(|a, b| b.1.cmp(&a.1).then(a.2.total_cmp(&b.2)));
        all.truncate(self.options.score_top);
        if let Some((pose, focal_px)) = self.options.initial {
            all.insert(0, (Proposal { pose, focal_px }, 0, 0.0));
        }
        self.raw = all;
        self.searches.clear();
    }

    /// The screening score of `raw[i]`: [`SCREEN_WEIGHTS`] over the features known before G(P).
    fn screening_score(&self, i: usize) -> f64 {
        let (proposal, inliers, _) = self.raw[i];
        self.screening_score_of(proposal, inliers, self.screen.get(i).copied())
    }

    /// [`Self::screening_score`] of a pose with `inliers` and its coverages.
    fn screening_score_of(
        &self,
        proposal: Proposal,
        inliers: usize,
        evidence: Option<([f64; 5], [f64; CONTRAST_DIM])>,
    ) -> f64 {
        let (coverages, contrast) = evidence.unzip();
        let probe = ScoredCandidate {
            proposal,
            inliers,
            d_cost: 0.0,
            features: Vec::new(),
            score: 0.0,
            refined: false,
            coverage: None,
            coverages,
            contrast,
        };
        self.weighted(&probe, &SCREEN_WEIGHTS)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// Screens `raw[i]`: [`SessionOptions::screen_iterations`] of refinement ([`quick_refine`](crate::score::refine::quick_refine)),
    /// the refined pose replacing the candidate when it is admissible and screens better, and the
    /// coverages and outline contrast of the pose kept (the end's from the render that measured its
    /// coverage, the start's from the first iteration's). A unit per refinement iteration, the
    /// last also rendering the end for its evidence and making the choice: no unit holds more than
    /// two renders (the whole refinement in one unit took up to 58 ms in wasm); `None` until the
    /// last. A given start (always kept)
    /// is measured as it is: its refinement is on the plain map ([`Self::image_unit`] 10).
    fn screen_unit(
        &mut self,
        i: usize,
    ) -> Result<Option<([f64; 5], [f64; CONTRAST_DIM])>, SessionError> {
        let (pose, inliers, _) = self.raw[i];
        if i == 0 && self.options.initial.is_some() {
            let coverages = self.coverages(&pose, false)?;
            return Ok(Some((coverages, self.pose_contrast(&pose))));
        }
        Ok(self.screen_pose(pose, inliers)?.map(|(kept, evidence)| {
            self.raw[i].0 = kept;
            evidence
        }))
    }

    /// [`Self::screen_unit`] of any pose with `inliers`: the pose kept (the start or the refined
    /// end) and its evidence, `None` until its last unit. The start's contrast is taken from the
    /// first iteration's render (made at the start over its window), the end's from the render
    /// that measures the end's coverage: no render of its own.
    fn screen_pose(
        &mut self,
        pose: Proposal,
        inliers: usize,
    ) -> Result<Option<(Proposal, ([f64; 5], [f64; CONTRAST_DIM]))>, SessionError> {
        if self.options.screen_iterations == 0 {
            let coverages = self.coverages(&pose, false)?;
            return Ok(Some((pose, (coverages, self.pose_contrast(&pose)))));
        }
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| stage_err("scoring")(&"no photo features"))?;
        let refiner = match self.screener.take() {
            Some(r) => Ok(r),
            None => {
                self.screen_start_contrast = None;
                let options = RefineOptions {
                    refine_focal: self.known_focal().is_none(),
                    max_iterations: self.options.screen_iterations,
                    coarse_iterations: self.options.screen_coarse,
                    ..RefineOptions::default()
                };
                Refiner::quick(
                    &self.rendered,
                    features,
                    &pose,
                    &options,
                    &COVERAGE_RADII_PX,
                )
            }
        };
        // One refinement iteration per unit; the refinement's end is judged in the unit of its
        // last iteration.
        let q = refiner.and_then(|mut r| {
            let done = r.step(&mut self.renderer, &self.rendered, features)? || r.is_spent();
            if r.iterations() == 1 {
                // The renderer's last render is the first iteration's, of the start (when the
                // first iteration rendered at all: `pose_contrast` checks).
                self.screen_start_contrast = Some(pose_contrast(
                    &mut self.renderer,
                    &self.rendered,
                    &self.photo.rgb,
                    &pose,
                ));
            }
            if done {
                return Ok(Some(r.finish_quick(
                    &mut self.renderer,
                    &self.rendered,
                    features,
                )));
            }
            self.screener = Some(r);
            Ok(None)
        });
        let start_contrast = |s: &mut Self| match s.screen_start_contrast.take() {
            Some(k) => k,
            None => s.pose_contrast(&pose),
        };
        let q = match q {
            Ok(Some(q)) => q,
            Ok(None) => return Ok(None),
            Err(_) => {
                let coverages = self.coverages(&pose, false)?;
                return Ok(Some((pose, (coverages, start_contrast(self)))));
            }
        };
        let (w, h) = self.size();
        let start = (
            coverage_entries(&self.rendered, &pose, q.start_counts.as_ref(), w, h),
            start_contrast(self),
        );
        if q.end == pose || !self.admissible(&q.end) {
            return Ok(Some((pose, start)));
        }
        // The end's render is the renderer's last.
        let end = (
            coverage_entries(&self.rendered, &q.end, q.end_counts.as_ref(), w, h),
            self.pose_contrast(&q.end),
        );
        if self.screening_score_of(q.end, inliers, Some(end))
            > self.screening_score_of(pose, inliers, Some(start))
        {
            return Ok(Some((q.end, end)));
        }
        Ok(Some((pose, start)))
    }

    /// The outline contrast of `pose` ([`pose_contrast`]: the renderer's last render when it was
    /// made at `pose` over its window).
    fn pose_contrast(&mut self, pose: &Proposal) -> [f64; CONTRAST_DIM] {
        pose_contrast(&mut self.renderer, &self.rendered, &self.photo.rgb, pose)
    }

    /// Keeps the [`SessionOptions::full_top`] candidates best by the screening score (a given start
    /// always), in their (inliers, D) order.
    fn screen_candidates(&mut self) {
        self.screened = self.raw.len();
        let given = usize::from(self.options.initial.is_some());
        let mut order: Vec<(usize, f64)> = (given..self.raw.len())
            .map(|i| (i, self.screening_score(i)))
            .collect();
        order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        order.truncate(self.options.full_top.saturating_sub(given));
        let mut keep: Vec<usize> = (0..given)
            .chain(order.into_iter().map(|(i, _)| i))
            .collect();
        keep.sort_unstable();
        self.raw = keep.iter().map(|&i| self.raw[i]).collect();
        self.screen = keep.iter().map(|&i| self.screen[i]).collect();
    }

    /// One unit of scoring `job`: the render of G(P), a part of G(P), or (last) the SVM score of
    /// Eq. 1 and the coverages; the scored candidate after the last.
    fn score_unit(&mut self, job: &mut ScoreJob) -> Result<Option<ScoredCandidate>, SessionError> {
        let e = stage_err("scoring");
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| e(&"no photo features"))?;
        if !job.started {
            job.started = true;
            job.features = self
                .scorer
                .begin(&self.rendered, features, &job.proposal, job.inliers as u32)
                .map_err(|x| e(&x))?;
            return Ok(None);
        }
        let Some(x) = job.features else {
            job.features = self.scorer.resume(features).map_err(|x| e(&x))?;
            return Ok(None);
        };
        let score = self.svm.score(&x).map_err(|x| e(&x))?;
        let coverages = Some(match job.coverages {
            Some(c) => c,
            None => self.coverages(&job.proposal, true)?,
        });
        let (w, h) = self.size();
        let contrast = Some(
            match (job.contrast, self.scorer.render_at(&job.proposal, w, h)) {
                (Some(k), _) => k,
                (None, Some(render)) => {
                    outline_contrast(&self.photo.rgb, &render.mask(), render.origin)
                }
                (None, None) => self.pose_contrast(&job.proposal),
            },
        );
        Ok(Some(ScoredCandidate {
            proposal: job.proposal,
            inliers: job.inliers,
            d_cost: job.d_cost,
            features: x.to_vec(),
            score,
            refined: job.refined,
            coverage: None,
            coverages,
            contrast,
        }))
    }

    /// Non-maximum suppression over `indices` of the scored candidates by `key` (higher first).
    fn suppress_by(
        &self,
        indices: &[usize],
        key: impl Fn(&ScoredCandidate) -> f64,
        options: &NmsOptions,
    ) -> Vec<usize> {
        let (w, h) = self.size();
        let items: Vec<crate::score::nms::Scored> = indices
            .iter()
            .map(|&i| {
                let s = &self.scored[i];
                crate::score::nms::Scored {
                    candidate: s.proposal,
                    score: key(s),
                    bbox: s
                        .proposal
                        .projected_box(&self.rendered, w, h)
                        .unwrap_or([0.0; 4]),
                }
            })
            .collect();
        non_maximum_suppression(&items, self.mesh.positions(), options)
            .into_iter()
            .map(|k| indices[k])
            .collect()
    }

    /// NMS by the SVM score (poses and boxes, [`NmsOptions::default`]) before refinement. (Merging
    /// only near-duplicate poses here, so that a wrong pose over the same region could not suppress
    /// the correct one before verification, was tried: known-f AP rose slightly, unknown-f AP fell
    /// from 0.15 to 0.07 on 36 validation scenes; docs/RESULTS.md.)
    fn suppress(&mut self) -> Vec<usize> {
        let all: Vec<usize> = (0..self.scored.len()).collect();
        let options = NmsOptions {
            max_overlapping: PRE_NMS_OVERLAPPING,
            ..NmsOptions::default()
        };
        let mut kept = self.suppress_by(&all, |s| self.preselection_score(s), &options);
        if self.options.initial.is_some() && !self.scored.is_empty() {
            // The given start (scored first) is refined first, whatever its score.
            kept.retain(|&i| i != 0);
            kept.insert(0, 0);
        }
        kept
    }

    /// One unit of the refinement of candidate `index`: the start (its cost), one iteration of
    /// [`Refiner`], the end (the best iterate), then the units of its verification (scoring the
    /// refined pose, [`Session::score_unit`]); true when it is done.
    fn refine_unit(&mut self, index: usize, position: usize) -> Result<bool, SessionError> {
        let Some(start) = self.scored.get(index).cloned() else {
            return Ok(true);
        };
        if let Some(mut job) = self.job.take() {
            return match self.score_unit(&mut job)? {
                Some(s) => {
                    self.verified(index, s);
                    Ok(true)
                }
                None => {
                    self.job = Some(job);
                    Ok(false)
                }
            };
        }
        // The user's start is theirs to judge: only RANSAC's candidates must look plausible. It is
        // refined on the plain map (image unit 10).
        let given = index == 0 && self.options.initial.is_some();
        let features = if given {
            self.plain_features.as_ref()
        } else {
            self.features.as_ref()
        };
        let features = features.ok_or_else(|| {
            stage_err("refinement")(&if given {
                "no plain-map features"
            } else {
                "no photo features"
            })
        })?;
        let Some(refiner) = self.refiner.as_mut() else {
            let options = RefineOptions {
                refine_focal: self.known_focal().is_none(),
                max_iterations: self.options.refine_iterations,
                coarse_iterations: self.options.refine_coarse,
                ..RefineOptions::default()
            };
            let mut from = start.proposal;
            from.pose.translation *= REFINE_DEPTH_STARTS
                .get(self.refine_start)
                .copied()
                .unwrap_or(1.0);
            self.refiner = Refiner::new(&self.rendered, features, &from, &options).ok();
            if self.refiner.is_none() {
                // The start cannot be refined (no camera): verified as it is.
                self.refine_start = 0;
                self.refine_best = None;
                self.job = Some(ScoreJob::new(
                    start.proposal,
                    start.inliers,
                    start.d_cost,
                    true,
                ));
            }
            return Ok(false);
        };
        let finished = refiner
            .step(&mut self.renderer, &self.rendered, features)
            .unwrap_or(true);
        if !finished {
            return Ok(false);
        }
        let Some(refiner) = self.refiner.take() else {
            return Ok(true);
        };
        let out = refiner.finish(&mut self.renderer, &self.rendered, features);
        // With f estimated every refined candidate gets the starts (the first 8 only: 15 → 13 of 90).
        let top = if self.known_focal().is_some() {
            self.options.refine_starts_top
        } else {
            usize::MAX
        };
        let starts = if position < top {
            self.options
                .refine_starts
                .clamp(1, REFINE_DEPTH_STARTS.len())
        } else {
            1
        };
        if given || self.admissible(&out.candidate) {
            // One start leaves nothing to choose between: no render for its coverage.
            let coverage = if starts > 1 {
                oriented_coverages(
                    &mut self.renderer,
                    &self.rendered,
                    features,
                    &out.candidate,
                    &COVERAGE_RADII_PX[..1],
                )
                .and_then(|c| c.first().copied())
                .unwrap_or(0.0)
            } else {
                0.0
            };
            if self.refine_best.is_none_or(|(best, _)| coverage > best) {
                self.refine_best = Some((coverage, out.candidate));
            }
        }
        self.refine_start += 1;
        if self.refine_start < starts {
            return Ok(false);
        }
        self.refine_start = 0;
        if given {
            // Only the given start reads the plain map's features.
            self.plain_features = None;
        }
        let refined = self.refine_best.take().map_or(start.proposal, |(_, p)| p);
        self.job = Some(ScoreJob::new(refined, start.inliers, start.d_cost, true));
        Ok(false)
    }

    /// The edge evidence of `pose` ([`ScoredCandidate::coverages`]; zeros when nothing renders),
    /// from the render G(P) just made of it when `after_g` and there is one, else from its own render.
    fn coverages(&mut self, pose: &Proposal, after_g: bool) -> Result<[f64; 5], SessionError> {
        let (w, h) = self.size();
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| stage_err("scoring")(&"no photo features"))?;
        let counts = match self.scorer.render_at(pose, w, h).filter(|_| after_g) {
            Some(render) => render_coverage_counts(render, features, &COVERAGE_RADII_PX),
            None => oriented_coverage_counts(
                &mut self.renderer,
                &self.rendered,
                features,
                pose,
                &COVERAGE_RADII_PX,
            ),
        };
        Ok(coverage_entries(
            &self.rendered,
            pose,
            counts.as_ref(),
            w,
            h,
        ))
    }

    /// The candidates refined in the refinement proper (before the turns).
    fn refinements(&self) -> usize {
        self.kept.len().min(self.options.refine_top)
    }

    /// The turns' work in refined candidates, for [`Session::progress`]: per parent, the screening
    /// of its turns and the turns refined.
    fn turn_work(&self) -> usize {
        self.options.turn_parents.min(self.refinements())
            * (1 + self.options.turn_keep.min(TURN_STEPS - 1))
    }

    /// The parents' turned poses: the first [`SessionOptions::turn_parents`] verified candidates
    /// by their verification score (no NMS: two poses of the object's place that differ in more
    /// than the turn are both worth turning; with the final NMS the same 216 validation scenes gave
    /// 138 correct tops against 139), each turned by k · 360° / [`TURN_STEPS`] (k = 1, …, TURN_STEPS − 1)
    /// about the model's vertical axis (glTF +Y) through its box centre
    /// ([`ModelToCamera::turned_about_vertical`]: upright and where it was in the photo), the
    /// admissible ones.
    fn turned(&self) -> Vec<(Proposal, usize, f64, usize)> {
        if self.options.turn_keep == 0 {
            return Vec::new();
        }
        let mut parents: Vec<usize> = self
            .kept
            .iter()
            .copied()
            .filter(|&i| self.scored[i].coverage.is_some())
            .collect();
        parents.sort_by(|&a, &b| {
            self.scored[b]
                .coverage
                .unwrap_or(0.0)
                .total_cmp(&self.scored[a].coverage.unwrap_or(0.0))
                .then(a.cmp(&b))
        });
        let centre = self.rendered.bounds().centre();
        let mut turns = Vec::new();
        for &i in parents.iter().take(self.options.turn_parents) {
            let c = &self.scored[i];
            for k in 1..TURN_STEPS {
                let angle = std::f64::consts::TAU * k as f64 / TURN_STEPS as f64;
                let turned = Proposal {
                    pose: c.proposal.pose.turned_about_vertical(&centre, angle),
                    focal_px: c.proposal.focal_px,
                };
                if self.admissible(&turned) {
                    turns.push((turned, c.inliers, c.d_cost, i));
                }
            }
        }
        turns
    }

    /// The best [`SessionOptions::turn_keep`] screened turns of each parent join the scored
    /// candidates to be refined, without G(P) (their verification scores them; until then they
    /// carry the parent's SVM score).
    fn choose_turns(&mut self) {
        let mut parents: Vec<usize> = self.turns.iter().map(|t| t.3).collect();
        parents.dedup();
        for parent in parents {
            let mut mine: Vec<usize> = (0..self.turns.len())
                .filter(|&j| self.turns[j].3 == parent)
                .collect();
            mine.sort_by(|&a, &b| {
                self.turn_scores[b]
                    .total_cmp(&self.turn_scores[a])
                    .then(a.cmp(&b))
            });
            for &j in mine.iter().take(self.options.turn_keep) {
                let (proposal, inliers, d_cost, _) = self.turns[j];
                let score = self.scored[parent].score;
                self.turn_refine.push(self.scored.len());
                self.scored.push(ScoredCandidate {
                    proposal,
                    inliers,
                    d_cost,
                    features: Vec::new(),
                    score,
                    refined: false,
                    coverage: None,
                    coverages: None,
                    contrast: None,
                });
            }
        }
    }

    /// Candidate `index` verified as `s` (scored at its refined pose, [`Session::refine_unit`]):
    /// sets its coverage (the reported score).
    fn verified(&mut self, index: usize, mut s: ScoredCandidate) {
        let Some(start) = self.scored.get(index).cloned() else {
            return;
        };
        s.coverage = self.verification_score(&s);
        // Refinement must not lower the verification score: the start (its coverages measured at
        // scoring) is kept when it verifies better.
        if let (Some(before), Some(after)) = (self.verification_score(&start), s.coverage)
            && start.coverage.is_none()
            && before > after
        {
            s = ScoredCandidate {
                coverage: Some(before),
                ..start
            };
        }
        self.scored[index] = s;
    }

    /// Whether the run may end after `refined` refinements ([`SessionOptions::stop_confidence`]):
    /// the confidence the end would report for the best of the verified so far (after their
    /// NMS), against the best other.
    fn answer_is_clear(&self, refined: usize) -> bool {
        let Some(threshold) = self.options.stop_confidence else {
            return false;
        };
        if refined < self.options.stop_after.max(1) || self.options.initial.is_some() {
            return false;
        }
        let verified: Vec<usize> = self.kept[..refined.min(self.kept.len())]
            .iter()
            .copied()
            .filter(|&i| self.scored[i].coverage.is_some())
            .collect();
        let order = self.suppress_by(
            &verified,
            |s| s.coverage.unwrap_or(0.0),
            &NmsOptions::default(),
        );
        let scores: Vec<f64> = order
            .iter()
            .take(2)
            .map(|&i| self.scored[i].coverage.unwrap_or(0.0))
            .collect();
        self.calibration
            .confidences(&scores)
            .first()
            .is_some_and(|&c| c >= threshold)
    }

    fn finish(&mut self) {
        let (w, h) = self.size();
        let s = self.photo.scale;
        // The final NMS (poses and boxes) over the verified candidates, best coverage first.
        let verified: Vec<usize> = self
            .kept
            .iter()
            .chain(&self.turn_refine)
            .copied()
            .filter(|&i| self.scored[i].coverage.is_some())
            .collect();
        let mut order = self.suppress_by(
            &verified,
            |s| s.coverage.unwrap_or(0.0),
            &NmsOptions::default(),
        );
        if self.options.initial.is_some()
            && self.scored.first().is_some_and(|s| s.coverage.is_some())
        {
            // The user's start, refined, is the answer they asked for: reported first.
            order.retain(|&i| i != 0);
            order.insert(0, 0);
        }
        // Each reported detection's confidence compares it with the best of the others; the
        // runner-up counts even when only the top is reported.
        let scores: Vec<f64> = order
            .iter()
            .take(self.options.report_top.max(2))
            .map(|&i| self.scored[i].coverage.unwrap_or(0.0))
            .collect();
        let confidences = self.calibration.confidences(&scores);
        let detections = order
            .iter()
            .zip(confidences)
            .take(self.options.report_top)
            .filter_map(|(&i, confidence)| {
                let c = &self.scored[i];
                let cam = Camera {
                    intrinsics: Intrinsics::new(c.proposal.focal_px, w, h).ok()?,
                    pose: c.proposal.pose,
                };
                let r = self.renderer.render(&self.rendered, &cam);
                let b = r.image_bbox()?;
                // Report in the original photo's pixels: the pose is unchanged, f and boxes scale.
                Some(Detection {
                    model: self.options.model_name.clone(),
                    score: c.coverage.unwrap_or(0.0),
                    pose: c.proposal.pose,
                    focal_px: c.proposal.focal_px / s,
                    bbox: BBox {
                        x0: b[0] as f64 / s,
                        y0: b[1] as f64 / s,
                        x1: b[2] as f64 / s,
                        y1: b[3] as f64 / s,
                    },
                    confidence: Some(confidence),
                })
            })
            .collect();
        let focal_source = Some(
            if self.options.focal_px.is_some() {
                "given"
            } else {
                "estimated"
            }
            .to_owned(),
        );
        self.result = Some(Detections {
            detections,
            timings_ms: Default::default(),
            focal_source,
            stopped: false,
        });
    }

    /// The best verified detection so far (by the verification score), while the refinement runs
    /// and after: what the page draws before the end.
    pub fn best_so_far(&self) -> Option<&ScoredCandidate> {
        self.kept
            .iter()
            .chain(&self.turn_refine)
            .filter_map(|&i| self.scored.get(i))
            .filter(|c| c.coverage.is_some())
            .max_by(|a, b| {
                a.coverage
                    .unwrap_or(0.0)
                    .total_cmp(&b.coverage.unwrap_or(0.0))
            })
    }

    /// Ends the run now, keeping what is verified: the detections are those of the end
    /// (the final NMS, the confidences) over the candidates verified so far, marked
    /// [`Detections::stopped`]; after the end, the result as it is. `None` (and the session goes on)
    /// while nothing is verified yet.
    pub fn stop(&mut self) -> Option<&Detections> {
        if self.result.is_none() {
            self.best_so_far()?;
            self.job = None;
            self.refiner = None;
            self.finish();
            if let Some(r) = self.result.as_mut() {
                r.stopped = true;
            }
            self.cursor = Cursor::Done;
        }
        self.result.as_ref()
    }

    /// The detections, once finished (timings are the caller's to fill in).
    pub fn result(&self) -> Option<&Detections> {
        self.result.as_ref()
    }

    // Stage views (for the page and for teaching): borrowed, never copied.

    /// The photo's plain Canny map (OpenCV's, automatic thresholds), once computed: the page's
    /// view, and the map a given start is refined on; everything else reads
    /// [`Self::inhibited_edge_map`].
    pub fn plain_edge_map(&self) -> Option<&EdgeMap> {
        self.plain_edges.as_ref()
    }
    /// The edge map after surround inhibition ([`CannyParams::inhibited`]): what the detectors,
    /// the refinement, the coverages and G(P) read, once computed.
    pub fn inhibited_edge_map(&self) -> Option<&EdgeMap> {
        self.features
            .as_ref()
            .map(|f| &f.edges)
            .or(self.parts.edges.as_ref())
    }
    /// The HOG pyramid of the edge map (8-px cells, level 0 at the working size), once computed.
    pub fn hog_pyramid(&self) -> Option<&HogPyramid> {
        self.pyramid.as_ref()
    }
    /// The 3D interest points, once chosen.
    pub fn interest_points(&self) -> &[InterestPoint] {
        &self.points
    }
    /// The 2D detections of the LDA templates, once matched.
    pub fn correspondences(&self) -> &[TemplateHit] {
        &self.detections2d
    }
    /// The LDA templates with their points and clusters, once all are trained (from the
    /// correspondences stage on).
    pub fn template_bank(&self) -> Option<&TemplateBank> {
        self.bank.as_ref()
    }
    /// Scored candidates so far, in scoring order.
    pub fn scored(&self) -> &[ScoredCandidate] {
        &self.scored
    }
    /// Candidates from RANSAC waiting for scoring (pose, inliers, D).
    pub fn candidates(&self) -> Vec<(ModelToCamera, f64, usize)> {
        if !self.raw.is_empty() {
            return self
                .raw
                .iter()
                .map(|(p, n, _)| (p.pose, p.focal_px, *n))
                .collect();
        }
        self.searches
            .iter()
            .flat_map(|s| {
                s.candidates()
                    .iter()
                    .map(|c| (c.pose, c.focal_px, c.inliers.len()))
            })
            .collect()
    }
    /// The features of the verification score of a candidate (`None` before its coverages are
    /// measured, at scoring; after refinement they describe the refined pose):
    /// oriented coverage at 1.5, 3 and 5 px; G(P)'s HOG cosines, region (capped at 2), chamfers
    /// over their τ (τ = ∞ over 100 px), texture; inliers / 20; the SVM score of Eq. 1; the covered
    /// rendered edge pixels at 3 px, `ln(1 + covered / D)`, and the projected box diagonal,
    /// `ln(diagonal / D)`, with D the photo's diagonal (how much of the photo's evidence the pose
    /// explains: a small pose on a part of the object covers its few edges as well as the whole
    /// object's pose covers its many); the outline's colour evidence ([`outline_contrast`]: colour
    /// χ² across thin and wide bands, the fraction of outline pixels with a colour step); 1 (bias).
    pub fn verification_features(&self, c: &ScoredCandidate) -> Option<[f64; VERIFY_DIM]> {
        let cov = c.coverages?;
        let contrast = c.contrast.unwrap_or([0.0; CONTRAST_DIM]);
        let (w, h) = self.size();
        let photo_diagonal = ((w as f64).powi(2) + (h as f64).powi(2)).sqrt();
        let g = &c.features;
        let at = |i: usize| g.get(i).copied().unwrap_or(0.0);
        Some([
            cov[0],
            cov[1],
            cov[2],
            at(0),
            at(1),
            at(2).min(2.0),
            at(3) / 10.0,
            at(4) / 25.0,
            at(5) / 50.0,
            (at(6) / 100.0).min(2.0),
            at(7),
            c.inliers as f64 / 20.0,
            c.score,
            crate::geometry::det::ln(1.0 + cov[1] * cov[3] / photo_diagonal),
            crate::geometry::det::ln(cov[4].max(1.0) / photo_diagonal),
            contrast[0],
            contrast[1],
            contrast[2],
            1.0,
        ])
    }

    /// The weights of this session's scores (by whether the focal length is known).
    pub fn weights(&self) -> &'static ScoreWeights {
        if self.known_focal().is_some() {
            &KNOWN_FOCAL_WEIGHTS
        } else {
            &UNKNOWN_FOCAL_WEIGHTS
        }
    }

    /// The verification score ([`ScoreWeights::verify`] over [`Session::verification_features`]).
    pub fn verification_score(&self, c: &ScoredCandidate) -> Option<f64> {
        self.weighted(c, &self.weights().verify)
    }

    /// `weights` · [`Session::verification_features`] of `c`.
    fn weighted(&self, c: &ScoredCandidate, weights: &[f64; VERIFY_DIM]) -> Option<f64> {
        self.verification_features(c)
            .map(|x| x.iter().zip(weights).map(|(a, b)| a * b).sum())
    }

    /// The score that picks the candidates to refine ([`ScoreWeights::preselect`] over
    /// [`Session::verification_features`] of the unrefined pose).
    pub fn preselection_score(&self, c: &ScoredCandidate) -> f64 {
        self.weighted(c, &self.weights().preselect)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// The photo's features (edges, distance transform, fine HOG, superpixels, LBP), once computed.
    pub fn photo_features(&self) -> Option<&PhotoFeatures> {
        self.features.as_ref()
    }
    /// The model as given.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }
    /// What the pipeline renders in place of a heavy model up to the refinement, once the model
    /// stage has run: its triangles and how it compares with the model
    /// ([`crate::render::stand_in`]); `None` for a model rendered as it is.
    pub fn stand_in(&self) -> Option<(usize, &StandInCheck)> {
        self.stand_in.as_ref().map(|(c, n)| (*n, c))
    }
    /// The working photo.
    pub fn photo(&self) -> &Photo {
        &self.photo
    }
}
