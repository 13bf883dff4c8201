//! Local correspondences (docs/METHOD.md, "L: local correspondence", Eqs. 2–3): LDA patch detectors for
//! the model's 3D interest points, trained at model load, run over the HOG pyramid of the photo's
//! edge map.
//!
//! - [`viewpoints`]: viewpoint clusters over the upper hemisphere, the seed poses of Algorithm 1.
//! - [`background`]: natural-image statistics of HOG-of-edge-map cells (μ and the stationary
//!   autocovariance Γ), computed once from real photographs and embedded in the library.
//! - [`lda`]: Σ assembled from Γ, factored once per template size; one template β = Σ⁻¹(Φ − μ)
//!   per (interest point, cluster).
//! - [`correspond`]: every template over the pyramid, non-maximum suppression, the top k per
//!   template → scored 2D↔3D [`TemplateHit`]s; resumable ([`correspond::Matcher::step`]).
//! - [`harris`]: the Harris-corner baseline of Fig. 6.
//! - [`views`]: what the page shows of them (each point's top k, its template as a picture).
//! - [`visibility`]: which interest points a render of the model sees.
//!
//! Both the photograph and the rendered model go through one operator each, stated here so that
//! training ([`background`]), templates ([`lda`]) and detection ([`correspond`]) agree: the photo's
//! edge map is [`canny_auto`] with [`CannyParams::inhibited`] (surround inhibition against texture); the render's
//! is its geometric edge map (silhouette, creases, depth discontinuities, [`crate::render::edges`]);
//! both are binary, one pixel wide, and become an image of 0/255 ([`EdgeMap::to_gray`]) whose
//! Felzenszwalb HOG (8-pixel cells) the detectors read.

pub mod background;
pub mod correspond;
pub mod harris;
pub mod lda;
pub mod viewpoints;
pub mod views;
pub mod visibility;

pub use background::{BackgroundError, BackgroundStats};
pub use correspond::{DetectOptions, Matcher, TemplateHit};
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
    PyramidParams {
        sbin: SBIN,
        levels_per_octave: 5,
        min_cells: 3,
    }
}

/// The photo's edge map for the detectors (module docs): [`canny_auto`] with [`CannyParams::inhibited`].
pub fn photo_edges(gray: &GrayF32) -> Result<EdgeMap, FeatureError> {
    Ok(canny_auto(gray, &CannyParams::inhibited())?.0)
}

/// The HOG pyramid of a photo's edge map ([`photo_edges`], then [`hog_pyramid`] with
/// [`pyramid_params`]): what the detectors run over and what the background statistics average.
pub fn photo_pyramid(gray: &GrayF32) -> Result<HogPyramid, FeatureError> {
    hog_pyramid(&photo_edges(gray)?.to_gray(), &pyramid_params())
}
