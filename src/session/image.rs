//! Stage 1, the photo's features ([`Session::image_unit`]): grey, gradients, both Canny maps, the
//! distance transform, the fine HOG, superpixels, LBP and the HOG pyramid, a bounded part per unit.

use super::{Session, SessionError, stage_err};
use crate::detect::pyramid_params;
use crate::image::canny::{CannyParams, EdgeMap, canny_auto_from_gradients};
use crate::image::distance::{DistanceMap, distance_transform};
use crate::image::gradient::Gradients;
use crate::image::gray::{GrayF32, rgb_to_gray};
use crate::image::hog::{HogBuilder, HogFinisher, HogLevel, HogMap, HogPyramid, hog_pyramid_level};
use crate::image::lbp::{LbpCodes, LbpMethod, local_binary_pattern_rows};
use crate::image::superpixels::{Segmenter, SuperpixelParams, Superpixels};
use crate::score::PhotoFeatures;
use crate::score::contrast::ColourBins;
use crate::score::image_side::{FINE_SBIN, PhotoParams};

/// Photo features computed in separate units (each an indivisible step).
#[derive(Default)]
pub(super) struct ImageParts {
    gray: Option<GrayF32>,
    pub(super) edges: Option<EdgeMap>,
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

/// Units of [`Session::step`] in the image stage.
pub(super) const IMAGE_UNITS: usize = 11;

/// LBP neighbours (the f_texture codes, P = 8, R = 1).
const LBP_P: u32 = 8;

/// Rows of LBP codes per image unit.
pub(super) const LBP_ROWS: usize = 96;

/// Pixel rows of the fine edge HOG per image unit.
pub(super) const HOG_ROWS: usize = 120;

/// Rows of cells of the fine edge HOG's block normalisation per image unit (60 px).
pub(super) const HOG_CELL_ROWS: usize = 30;

impl Session {
    /// Image unit `i`; false when it needs more calls (the superpixels run in [`Segmenter`] steps,
    /// the fine HOG [`HOG_ROWS`] rows per call, the LBP codes [`LBP_ROWS`] rows per call, the HOG
    /// pyramid a level per call).
    pub(super) fn image_unit(&mut self, i: usize) -> Result<bool, SessionError> {
        let e = stage_err("image");
        let p = &mut self.parts;
        let canny = PhotoParams::default().canny;
        match i {
            0 => {
                p.gray = Some(rgb_to_gray(&self.photo.rgb).map_err(|x| e(&x))?);
                self.colour_bins = ColourBins::new(&self.photo.rgb);
            }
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
}
