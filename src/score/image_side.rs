//! The image side of the global terms: everything G(P) (Eqs. 5–8) and the refinement read from the
//! photograph, computed once per photograph and shared by every candidate.
//!
//! - grey (BT.601, 0–255, [`crate::image::gray::rgb_to_gray`]);
//! - the auto-thresholded Canny edge map ([`crate::image::canny::canny_auto`], by default after
//!   surround inhibition, [`CannyParams::inhibited`]) — the photo side of the modality gap — and its
//!   exact distance transform with nearest-edge indices (Eq. 8, refinement correspondences);
//! - the Sobel gradient of the smoothed grey image (σ of the Canny step), whose direction at an edge
//!   pixel is the edge normal used by point-to-line residuals in [`super::refine`];
//! - the fine HOG (2 × 2-pixel cells, Eq. 6) of the edge map, over the whole image;
//! - Felzenszwalb–Huttenlocher superpixels of the colour photo (Eq. 7);
//! - uniform LBP codes, P = 8, R = 1 (f_texture).
//!
//! Each stage is a separate method call inside [`PhotoFeatures::new`]; a caller that wants per-stage
//! timings builds the parts itself with [`PhotoFeatures::from_parts`] (the library reads no clock).

use image::RgbImage;

use super::ScoreError;
use crate::image::canny::{CannyParams, EdgeMap, canny_auto};
use crate::image::distance::{DistanceMap, distance_transform};
use crate::image::gaussian::gaussian_blur;
use crate::image::gradient::{Gradients, sobel};
use crate::image::gray::{GrayF32, rgb_to_gray};
use crate::image::hog::{HogMap, hog};
use crate::image::lbp::{LbpCodes, LbpMethod, local_binary_pattern};
use crate::image::superpixels::{SuperpixelParams, Superpixels, felzenszwalb_rgb};

/// Cell side in pixels of the fine HOG of Eq. 6.
pub const FINE_SBIN: u32 = 2;

/// Parameters of the photo features.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoParams {
    /// Canny on the photo. Default: [`CannyParams::inhibited`] (σ 1.4, 90th percentile, after
    /// surround inhibition: the session's edge map).
    pub canny: CannyParams,
    /// Superpixels. Default: [`SuperpixelParams::default`] (scale 100, σ 0.8, min size 50).
    pub superpixels: SuperpixelParams,
    /// LBP neighbours. Default: 8.
    pub lbp_p: u32,
    /// LBP radius in pixels. Default: 1.
    pub lbp_r: f64,
}

impl Default for PhotoParams {
    fn default() -> Self {
        Self {
            canny: CannyParams::inhibited(),
            superpixels: SuperpixelParams::default(),
            lbp_p: 8,
            lbp_r: 1.0,
        }
    }
}

/// Everything computed once per photograph (module docs). All maps are row-major, image-sized.
#[derive(Debug, Clone)]
pub struct PhotoFeatures {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Grey image, 0–255.
    pub gray: GrayF32,
    /// Canny edges of the photo (with [`PhotoParams::canny`]: by default after surround inhibition).
    pub edges: EdgeMap,
    /// Distance transform of `edges` with nearest-edge indices.
    pub distance: DistanceMap,
    /// Sobel derivatives of the smoothed grey image (edge normals for the refinement).
    pub gradients: Gradients,
    /// Fine HOG ([`FINE_SBIN`]-pixel cells) of the edge map as a 0/255 image.
    pub edge_hog: HogMap,
    /// Superpixels of the colour photo.
    pub superpixels: Superpixels,
    /// Uniform LBP codes.
    pub lbp: LbpCodes,
}

impl PhotoFeatures {
    /// All features with default parameters.
    pub fn new(rgb: &RgbImage) -> Result<Self, ScoreError> {
        Self::with_params(rgb, &PhotoParams::default())
    }

    /// All features with `params`.
    pub fn with_params(rgb: &RgbImage, params: &PhotoParams) -> Result<Self, ScoreError> {
        let gray = rgb_to_gray(rgb)?;
        let (edges, _) = canny_auto(&gray, &params.canny)?;
        let distance = distance_transform(&edges);
        let gradients = Self::smoothed_gradients(&gray, params.canny.sigma)?;
        let edge_hog = hog(&edges.to_gray(), FINE_SBIN)?;
        let superpixels = felzenszwalb_rgb(rgb, &params.superpixels)?;
        let lbp = local_binary_pattern(&gray, params.lbp_p, params.lbp_r, LbpMethod::Uniform)?;
        Self::from_parts(gray, edges, distance, gradients, edge_hog, superpixels, lbp)
    }

    /// Sobel of the grey image smoothed with `sigma` (no smoothing when σ ≤ 0).
    pub fn smoothed_gradients(gray: &GrayF32, sigma: f32) -> Result<Gradients, ScoreError> {
        Ok(if sigma > 0.0 {
            sobel(&gaussian_blur(gray, sigma)?)
        } else {
            sobel(gray)
        })
    }

    /// Assembles precomputed parts, checking that they all have the grey image's size.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        gray: GrayF32,
        edges: EdgeMap,
        distance: DistanceMap,
        gradients: Gradients,
        edge_hog: HogMap,
        superpixels: Superpixels,
        lbp: LbpCodes,
    ) -> Result<Self, ScoreError> {
        let (w, h) = (gray.width, gray.height);
        let sizes = [
            (edges.width, edges.height),
            (distance.width, distance.height),
            (gradients.width, gradients.height),
            (superpixels.width, superpixels.height),
            (lbp.width, lbp.height),
        ];
        if sizes.iter().any(|&s| s != (w, h)) || edge_hog.sbin != FINE_SBIN {
            return Err(ScoreError::Inconsistent(format!(
                "photo feature maps of different sizes: {sizes:?} for a {w} × {h} image"
            )));
        }
        Ok(Self {
            width: w,
            height: h,
            gray,
            edges,
            distance,
            gradients,
            edge_hog,
            superpixels,
            lbp,
        })
    }
}
