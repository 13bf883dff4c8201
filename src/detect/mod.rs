//! Local correspondences (PAPER.md, "L: local correspondence", Eqs. 2–3): LDA patch detectors for
//! the model's 3D interest points, trained at model load, run over the HOG pyramid of the photo's
//! edge map.
//!
//! - [`viewpoints`]: viewpoint clusters over the upper hemisphere, the seed poses of Algorithm 1.
//! - [`background`]: natural-image statistics of HOG-of-edge-map cells (μ and the stationary
//!   autocovariance Γ), computed once from real photographs and embedded in the library.
//! - [`lda`]: Σ assembled from Γ, factored once per template size; one template β = Σ⁻¹(Φ − μ)
//!   per (interest point, cluster).
//! - [`correspond`]: every template over the pyramid, non-maximum suppression, the top k per
//!   template → scored 2D↔3D [`Correspondence`]s; resumable ([`correspond::Matcher::step`]).
//! - [`harris`]: the Harris-corner baseline of Fig. 6.
//! - [`views`]: what the page shows of them (each point's top k, its template as a picture).
//!
//! Both the photograph and the rendered model go through one operator each, stated here so that
//! training ([`background`]), templates ([`lda`]) and detection ([`correspond`]) agree: the photo's
//! edge map is [`canny_auto`] with [`detector_canny`] (surround inhibition against texture); the render's
//! is its geometric edge map (silhouette, creases, depth discontinuities, [`crate::render::edges`]);
//! both are binary, one pixel wide, and become an image of 0/255 ([`EdgeMap::to_gray`]) whose
//! Felzenszwalb HOG (8-pixel cells) the detectors read.

pub mod background;
pub mod correspond;
pub mod harris;
pub mod lda;
pub mod viewpoints;
pub mod views;

pub use background::{BackgroundStats, BackgroundError};
pub use correspond::{Correspondence, DetectOptions, Matcher};
pub use lda::{LdaOptions, Template, TemplateBank};
pub use viewpoints::{ViewpointCluster, ViewpointOptions, viewpoint_clusters};

use crate::image::canny::{CannyParams, EdgeMap, canny_auto};
use crate::image::gray::{FeatureError, GrayF32};
use crate::image::hog::{HogPyramid, PyramidParams, hog_pyramid};

/// HOG cell side of the detectors, pixels. Default: 8.
pub const SBIN: u32 = 8;

/// The pyramid parameters the detectors and the background statistics share (8-px cells, 5 levels
/// per octave, at least 3 cells a side).
pub fn pyramid_params() -> PyramidParams {
    PyramidParams { sbin: SBIN, levels_per_octave: 5, min_cells: 3 }
}

/// The weight α of [`surround_inhibited`](crate::image::canny::surround_inhibited) in the
/// detectors' Canny: wood grain and patterned surfaces fade, outlines stay. On the 216 validation
/// scenes (f known) 139 / 138 → 159 / 138 correct tops (RANSAC seeds 1 / 2) with 2; held-out batch 14
/// 10 → 11 of 18 (docs/RESULTS.md, session 11).
pub const DETECTOR_SURROUND: f32 = 2.0;

/// The Gaussian σ in pixels of the surround of [`DETECTOR_SURROUND`] (grain lines lie 3–6 px apart
/// at the working size; the surround must hold several of them).
pub const DETECTOR_SURROUND_SIGMA_PX: f32 = 6.0;

/// Canny for the detectors' edge map: [`CannyParams::default`] (OpenCV's Canny with automatic
/// thresholds) after surround inhibition ([`DETECTOR_SURROUND`]). The HOG pyramid the LDA
/// detectors run over and the background statistics (`finepose train background`) read it; the
/// refinement and G(P) read the plain Canny map, whose every edge (a crease between two grained
/// panels, a thin leg against a pattern) helps align a pose already close (from a start 0.024 off,
/// refinement on the inhibited map ends at 0.10 on the session test's LACK, on the plain map 0.026).
pub fn detector_canny() -> CannyParams {
    CannyParams { surround: DETECTOR_SURROUND, surround_sigma: DETECTOR_SURROUND_SIGMA_PX, ..CannyParams::default() }
}

/// The photo's edge map for the detectors (module docs): [`canny_auto`] with [`detector_canny`].
pub fn photo_edges(gray: &GrayF32) -> Result<EdgeMap, FeatureError> {
    Ok(canny_auto(gray, &detector_canny())?.0)
}

/// The HOG pyramid of a photo's edge map ([`photo_edges`], then [`hog_pyramid`] with
/// [`pyramid_params`]): what the detectors run over and what the background statistics average.
pub fn photo_pyramid(gray: &GrayF32) -> Result<HogPyramid, FeatureError> {
    hog_pyramid(&photo_edges(gray)?.to_gray(), &pyramid_params())
}
