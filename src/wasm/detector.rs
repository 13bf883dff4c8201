//! The detection session as a handle: [`Detector`] steps the pipeline in slices, stops it, gives
//! its result and every stage's and result's view (the page's pictures).

use super::*;

/// `performance.now()` in milliseconds (browsers and Node), or `Date.now()` when absent.
fn now_ms() -> f64 {
    let perf = js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str("performance")).ok();
    if let Some(perf) = perf.filter(|p| p.is_object()) {
        if let Ok(f) = js_sys::Reflect::get(&perf, &JsValue::from_str("now")) {
            if let Some(f) = f.dyn_ref::<js_sys::Function>() {
                if let Some(t) = f.call0(&perf).ok().and_then(|v| v.as_f64()) {
                    return t;
                }
            }
        }
    }
    js_sys::Date::now()
}

/// The options of `new Detector(model, photo, options)` (TypeScript: `DetectorOptions`). An unknown
/// field (a misspelt one, `focalPx`) throws, naming it.
#[derive(serde::Deserialize, Default)]
#[serde(default, deny_unknown_fields, rename_all = "camelCase")]
struct DetectorOptions {
    focal: Option<f64>,
    seed: Option<u64>,
    top: Option<usize>,
    /// A starting pose `{R, t, f}` (working pixels), e.g. the labelling tool's fit.
    initial: Option<PoseIn>,
    /// Without `focal`, take the focal length the photo's Exif states, when it states one (the
    /// native CLI's default); the result's `focal_source` is then `"exif"`.
    use_exif: Option<bool>,
}

/// Reads `new Detector`'s options, refusing unknown fields. serde-wasm-bindgen reads a struct by
/// looking up its known fields only, so `deny_unknown_fields` would never fire there: the object
/// goes through a JSON value (undefined fields become null, read as absent) and serde_json reads it.
fn detector_options(options: JsValue) -> Result<DetectorOptions, JsError> {
    if options.is_undefined() || options.is_null() {
        return Ok(DetectorOptions::default());
    }
    let value: serde_json::Value = serde_wasm_bindgen::from_value(options).map_err(js_error)?;
    serde_json::from_value(value)
        .map_err(|e| JsError::new(&format!("the Detector's options are not understood: {e}")))
}

/// The whole detection pipeline, run in slices (the page's worker, www/session-worker.js, or a slice per
/// animation frame on the main thread): `step(budgetMs)` does work until the budget is spent (at
/// least one indivisible unit) and returns `{stage, done, total, finished}`.
#[wasm_bindgen]
pub struct Detector {
    pub(super) session: crate::session::Session,
    pub(super) timings: std::collections::BTreeMap<String, f64>,
    /// The novel view of one reported detection (its rank and the render at its pose), kept while
    /// the slider turns it.
    pub(super) novel: Option<(usize, crate::render::NovelView)>,
    /// The photo's Hough segments, once asked for (computed once).
    pub(super) hough: Option<Vec<f32>>,
    /// Whether the focal length came from the photo's Exif (`useExif`): the result says `"exif"`.
    pub(super) exif_focal: bool,
}

/// The camera of reported detection `rank` at the photo's working size.
fn reported_camera(session: &crate::session::Session, rank: usize) -> Option<crate::Camera> {
    let c = session.reported(rank)?;
    let photo = session.photo();
    let intrinsics =
        crate::Intrinsics::new(c.proposal.focal_px, photo.rgb.width(), photo.rgb.height()).ok()?;
    Some(crate::Camera {
        intrinsics,
        pose: c.proposal.pose,
    })
}

#[derive(Serialize)]
struct ScoreTermsJs {
    /// `VERIFY_NAMES`, in order.
    names: Vec<&'static str>,
    /// The session's verification weights (`ScoreWeights::verify`), in order.
    weights: Vec<f64>,
    detections: Vec<DetectionTermsJs>,
}

#[derive(Serialize)]
struct DetectionTermsJs {
    rank: usize,
    /// The reported score (the sum of `terms`).
    score: f64,
    /// The verification features.
    features: Vec<f64>,
    /// weight × feature per term.
    terms: Vec<f64>,
}

/// The verification score of the first `n` reported detections broken down by term.
fn score_terms(session: &crate::session::Session, n: usize) -> ScoreTermsJs {
    use crate::session::VERIFY_NAMES;
    let weights = session.weights().verify;
    let count = session.result().map_or(0, |r| r.detections.len()).min(n);
    let detections = (0..count)
        .filter_map(|rank| {
            let c = session.reported(rank)?;
            let x = session.verification_features(c)?;
            let terms = x.iter().zip(&weights).map(|(a, w)| a * w).collect();
            Some(DetectionTermsJs {
                rank,
                score: c.coverage.unwrap_or(0.0),
                features: x.to_vec(),
                terms,
            })
        })
        .collect();
    ScoreTermsJs {
        names: VERIFY_NAMES.to_vec(),
        weights: weights.to_vec(),
        detections,
    }
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct StandInJs {
    model_triangles: usize,
    triangles: usize,
    error_rel: f64,
    regularized: bool,
    worst_iou: f64,
    edge_share: f64,
}

#[derive(Serialize)]
struct TemplateInfoJs {
    template: usize,
    cluster: usize,
    cells: u32,
    #[serde(rename = "selfScore")]
    self_score: f32,
    hits: usize,
}

/// Detections as `[x, y, point, score, ...]` (working pixels).
fn flat_hits(found: &[crate::detect::TemplateHit]) -> Vec<f32> {
    found
        .iter()
        .flat_map(|c| [c.pixel.x as f32, c.pixel.y as f32, c.point as f32, c.score])
        .collect()
}

impl Detector {
    /// The model rendered at the overview pose in an image `width × height`.
    fn overview_render(&self, width: u32, height: u32) -> Result<crate::render::Render, JsError> {
        check_view_size(width, height)?;
        let cam = crate::detect::views::overview_camera(self.session.mesh(), width, height)
            .map_err(js_error)?;
        Ok(crate::render::render(self.session.mesh(), &cam))
    }

    /// Point `point`'s template and its index, once the detectors are trained.
    fn point_template(&self, point: usize) -> Option<(usize, &crate::detect::Template)> {
        let bank = self.session.template_bank()?;
        let i = crate::detect::views::point_template(bank, self.session.correspondences(), point)?;
        Some((i, bank.templates.get(i)?))
    }
}

#[wasm_bindgen]
impl Detector {
    /// A detector for `model` in `photo`; `options` is `{focal?, seed?, top?, initial?, useExif?}`
    /// (`DetectorOptions`: focal in the photo's original pixels; absent = from Exif with `useExif`,
    /// else estimated). An unknown option throws, naming it.
    #[wasm_bindgen(constructor)]
    pub fn new(
        model: &Model,
        photo: &Photo,
        #[wasm_bindgen(unchecked_param_type = "DetectorOptions | undefined | null")]
        options: JsValue,
    ) -> Result<Detector, JsError> {
        let o = detector_options(options)?;
        let exif = if o.focal.is_none() && o.use_exif == Some(true) {
            photo.photo.exif_focal
        } else {
            None
        };
        let defaults = crate::session::SessionOptions::default();
        let options = crate::session::SessionOptions {
            model_name: model.name.clone(),
            focal_px: o.focal.or(exif.map(|e| e.focal_px)),
            seed: o.seed.unwrap_or(defaults.seed),
            report_top: o.top.unwrap_or(defaults.report_top),
            initial: match o.initial {
                Some(p) => Some((
                    crate::ModelToCamera::from_rows(p.r, p.t).map_err(js_error)?,
                    p.f,
                )),
                None => None,
            },
            ..defaults
        };
        let session =
            crate::session::Session::new(model.mesh.clone(), photo.photo.clone(), options)
                .map_err(js_error)?;
        Ok(Detector {
            session,
            timings: Default::default(),
            novel: None,
            hough: None,
            exif_focal: exif.is_some(),
        })
    }

    /// Works for about `budget_ms` milliseconds (at least one indivisible unit); returns
    /// `{stage, done, total, finished}`. The slice's time is counted to the stage it started in.
    #[wasm_bindgen(unchecked_return_type = "Progress")]
    pub fn step(&mut self, budget_ms: f64) -> Result<JsValue, JsError> {
        let start = now_ms();
        let stage = self.session.stage();
        let deadline = start + budget_ms.max(0.0);
        let mut clock = || now_ms() >= deadline;
        let p = self.session.step(&mut clock).map_err(js_error)?;
        // A step after the end does no work: it must not add a "done" timing to the result.
        if stage != crate::session::Stage::Done {
            *self.timings.entry(stage.name().to_owned()).or_default() += now_ms() - start;
        }
        to_js(&p)
    }

    /// Ends the run now and keeps what is verified ([`crate::session::Session::stop`]): the
    /// detections JSON of [`Self::result`] with `stopped: true` over the candidates verified so
    /// far; after the end, the result as it is; `undefined` (and the run can go on) while nothing
    /// is verified yet.
    pub fn stop(&mut self) -> Result<Option<String>, JsError> {
        if self.session.stop().is_none() {
            return Ok(None);
        }
        self.result()
    }

    /// The outline of the best verified detection so far (segments `[x0, y0, x1, y1, ...]`, working
    /// pixels), while the refinement runs and after; empty before anything is verified.
    #[wasm_bindgen(js_name = bestSoFarOutline)]
    pub fn best_so_far_outline(&self, model: &Model) -> Vec<f32> {
        let photo = self.session.photo();
        let (w, h) = (photo.rgb.width(), photo.rgb.height());
        let Some(c) = self.session.best_so_far() else {
            return Vec::new();
        };
        let Ok(intrinsics) = crate::Intrinsics::new(c.proposal.focal_px, w, h) else {
            return Vec::new();
        };
        outline_flat(
            &model.mesh,
            &model.edges,
            &mut Renderer::new(),
            &crate::Camera {
                intrinsics,
                pose: c.proposal.pose,
            },
        )
    }

    /// The detections JSON once finished (the native CLI's format, `Detections` in TypeScript, with
    /// `focal_source` `"given"`, `"exif"` or `"estimated"`), else `undefined`.
    pub fn result(&self) -> Result<Option<String>, JsError> {
        let Some(r) = self.session.result() else {
            return Ok(None);
        };
        let mut r = r.clone();
        r.timings_ms = self.timings.clone();
        if self.exif_focal {
            r.focal_source = Some("exif".to_owned());
        }
        crate::eval::contract::write_detections(&r)
            .map(Some)
            .map_err(js_error)
    }

    /// The simplified mesh the pipeline renders in place of a heavy model
    /// ([`crate::render::stand_in`]), once the model stage has run; `null` for a model rendered as
    /// it is (up to 2 000 triangles, or when no simplification looks like it).
    #[wasm_bindgen(js_name = standIn, unchecked_return_type = "StandIn | null")]
    pub fn stand_in(&self) -> Result<JsValue, JsError> {
        let Some((triangles, check)) = self.session.stand_in() else {
            return Ok(JsValue::NULL);
        };
        to_js(&StandInJs {
            model_triangles: self.session.mesh().triangles().len(),
            triangles,
            error_rel: check.error_rel,
            regularized: check.regularized,
            worst_iou: check.worst_iou,
            edge_share: check.edge_share,
        })
    }

    /// The verification score of the first `n` reported detections broken down by term, once
    /// finished: `{names, weights, detections: [{rank, score, features, terms}]}` with
    /// `terms[i] = weights[i] · features[i]` summing to `score` (the reported score).
    #[wasm_bindgen(js_name = scoreTerms, unchecked_return_type = "ScoreTerms")]
    pub fn score_terms(&self, n: usize) -> Result<JsValue, JsError> {
        to_js(&score_terms(&self.session, n))
    }

    /// The outline of reported detection `rank` (0 = best) as `[x0, y0, x1, y1, ...]` (working
    /// pixels); `null` before the result or for a rank not reported.
    #[wasm_bindgen(js_name = detectionOutline)]
    pub fn detection_outline(&self, model: &Model, rank: usize) -> Option<Vec<f32>> {
        let cam = reported_camera(&self.session, rank)?;
        Some(outline_flat(
            &model.mesh,
            &model.edges,
            &mut Renderer::new(),
            &cam,
        ))
    }

    /// The normal map of reported detection `rank` (0 = best) at its pose
    /// ([`crate::render::normals_rgba`]): RGBA bytes at the working size, transparent where the model
    /// is not; `null` before the result or for a rank not reported.
    #[wasm_bindgen(js_name = normalMap)]
    pub fn normal_map(&self, rank: usize) -> Option<Vec<u8>> {
        let cam = reported_camera(&self.session, rank)?;
        Some(crate::render::normals_rgba(
            &crate::render::render(self.session.mesh(), &cam),
            [0, 0, 0, 0],
        ))
    }

    /// Reported detection `rank` turned by `angle_deg` about the model's vertical axis, textured
    /// from the photo ([`crate::render::NovelView`]): RGBA bytes at the working size, transparent
    /// where the model is not; `null` before the result or for a rank not reported.
    #[wasm_bindgen(js_name = novelView)]
    pub fn novel_view(&mut self, rank: usize, angle_deg: f64) -> Option<Vec<u8>> {
        if self.novel.as_ref().is_none_or(|(r, _)| *r != rank) {
            let cam = reported_camera(&self.session, rank)?;
            self.novel = Some((
                rank,
                crate::render::NovelView::new(self.session.mesh(), &cam),
            ));
        }
        let (_, view) = self.novel.as_mut()?;
        Some(
            view.picture(
                self.session.mesh(),
                &self.session.photo().rgb,
                angle_deg,
                [0, 0, 0, 0],
            )
            .rgba,
        )
    }

    /// The photo's plain Canny map as 0/1 bytes (working size), once computed.
    #[wasm_bindgen(js_name = plainEdgeMap)]
    pub fn plain_edge_map(&self) -> Option<Vec<u8>> {
        self.session.plain_edge_map().map(|e| e.data.clone())
    }

    /// The edge map the pipeline reads (the photo's after surround inhibition: texture suppressed)
    /// as 0/1 bytes (working size), once computed.
    #[wasm_bindgen(js_name = inhibitedEdgeMap)]
    pub fn inhibited_edge_map(&self) -> Option<Vec<u8>> {
        self.session.inhibited_edge_map().map(|e| e.data.clone())
    }

    /// The orientation glyphs of the edge map's HOG (8-px cells, [`crate::image::views::hog_glyphs_rgba`])
    /// as RGBA bytes at the working size, once the pyramid is computed; else `null`.
    #[wasm_bindgen(js_name = hogGlyphs)]
    pub fn hog_glyphs(&self) -> Option<Vec<u8>> {
        let level = self.session.hog_pyramid()?.levels.first()?;
        let photo = self.session.photo();
        Some(crate::image::views::hog_glyphs_rgba(
            &level.map,
            photo.rgb.width(),
            photo.rgb.height(),
        ))
    }

    /// The distance transform of the edge map as a heat map ([`crate::image::views::distance_rgba`],
    /// pale at `cap_px` and beyond), RGBA bytes at the working size, once computed; else `null`.
    #[wasm_bindgen(js_name = distanceMap)]
    pub fn distance_map(&self, cap_px: f32) -> Option<Vec<u8>> {
        Some(crate::image::views::distance_rgba(
            &self.session.photo_features()?.distance,
            cap_px,
        ))
    }

    /// The superpixel boundaries in `[r, g, b, a]`, transparent elsewhere
    /// ([`crate::image::views::superpixel_boundaries_rgba`]), RGBA bytes at the working size, once
    /// computed; else `null`.
    #[wasm_bindgen(js_name = superpixelBoundaries)]
    pub fn superpixel_boundaries(&self, r: u8, g: u8, b: u8, a: u8) -> Option<Vec<u8>> {
        Some(crate::image::views::superpixel_boundaries_rgba(
            &self.session.photo_features()?.superpixels,
            [r, g, b, a],
        ))
    }

    /// The Hough lines of the edge map the pipeline reads (after surround inhibition) cut into their runs of edge pixels
    /// ([`crate::image::views::hough_segments`]) as `[x0, y0, x1, y1, ...]` (working pixels), once
    /// the edge map is computed; else `null`. Computed on the first call, then kept.
    #[wasm_bindgen(js_name = houghSegments)]
    pub fn hough_segments(&mut self) -> Result<Option<Vec<f32>>, JsError> {
        if self.hough.is_none() {
            let Some(edges) = self.session.inhibited_edge_map() else {
                return Ok(None);
            };
            self.hough = Some(crate::image::views::hough_segments(edges).map_err(js_error)?);
        }
        Ok(self.hough.clone())
    }

    /// The photo's LBP codes (uniform, P = 8, R = 1: the codes of the texture term) as a colour map
    /// ([`crate::image::views::lbp_rgba`]: red through green to violet by how many neighbours are
    /// at least as bright as the centre, grey where the pattern is not uniform), RGBA bytes at the
    /// working size, once computed; else `null`.
    #[wasm_bindgen(js_name = lbpMap)]
    pub fn lbp_map(&self) -> Option<Vec<u8>> {
        Some(crate::image::views::lbp_rgba(
            &self.session.photo_features()?.lbp,
        ))
    }

    /// The LDA detections as `[x, y, point, score, ...]` (working pixels).
    pub fn correspondences(&self) -> Vec<f32> {
        flat_hits(self.session.correspondences())
    }

    /// Each 3D point's best `k` detections over all its templates
    /// ([`crate::detect::views::hits_per_point`], the per-point ranking of Fig. 6) as
    /// `[x, y, point, score, ...]` (working pixels), point by point, best first; empty before the
    /// detectors are trained.
    #[wasm_bindgen(js_name = hitsPerPoint)]
    pub fn hits_per_point(&self, k: usize) -> Vec<f32> {
        let Some(bank) = self.session.template_bank() else {
            return Vec::new();
        };
        flat_hits(&crate::detect::views::hits_per_point(
            bank,
            self.session.correspondences(),
            k,
        ))
    }

    /// The number of 3D interest points (0 before the model stage).
    #[wasm_bindgen(js_name = pointCount)]
    pub fn point_count(&self) -> usize {
        self.session.interest_points().len()
    }

    /// The model shaded ([`crate::render::shaded_rgba`]) at the overview pose
    /// ([`crate::detect::views::overview_camera`]) in an image `width × height`, RGBA bytes on dark grey.
    #[wasm_bindgen(js_name = overviewShade)]
    pub fn overview_shade(&self, width: u32, height: u32) -> Result<Vec<u8>, JsError> {
        let render = self.overview_render(width, height)?;
        Ok(crate::render::shaded_rgba(&render, [34, 34, 34, 255]))
    }

    /// The 3D interest points at the overview pose of [`Detector::overview_shade`]:
    /// `[u, v, visible, ...]` (pixels, 1 when the model does not hide the point;
    /// [`crate::detect::views::points_in_view`]), point by point.
    #[wasm_bindgen(js_name = overviewPoints)]
    pub fn overview_points(&self, width: u32, height: u32) -> Result<Vec<f64>, JsError> {
        let render = self.overview_render(width, height)?;
        Ok(crate::detect::views::points_in_view(
            self.session.interest_points(),
            &render,
        ))
    }

    /// The template that stands for 3D point `point` ([`crate::detect::views::point_template`]:
    /// the one behind its best detection, else its best on its own patch) once the detectors are
    /// trained: `{template, cluster, cells, selfScore, hits}` (`hits`: the point's detections), or
    /// `null` when the point has no template.
    #[wasm_bindgen(js_name = templateInfo, unchecked_return_type = "TemplateInfo | null")]
    pub fn template_info(&self, point: usize) -> Result<JsValue, JsError> {
        let Some((i, t)) = self.point_template(point) else {
            return Ok(JsValue::NULL);
        };
        let hits = self
            .session
            .correspondences()
            .iter()
            .filter(|c| c.point == point)
            .count();
        to_js(&TemplateInfoJs {
            template: i,
            cluster: t.cluster,
            cells: t.cells,
            self_score: t.self_score,
            hits,
        })
    }

    /// The picture of point `point`'s template ([`crate::detect::views::template_picture_rgba`]:
    /// its training edge patch above the glyphs of its positive weights), RGBA bytes
    /// `cells·cell_px` wide and `2·cells·cell_px + 2` high (`cell_px` 1..=32), or `null` when the
    /// point has no template.
    #[wasm_bindgen(js_name = templatePicture)]
    pub fn template_picture(&self, point: usize, cell_px: u32) -> Option<Vec<u8>> {
        let (_, t) = self.point_template(point)?;
        Some(crate::detect::views::template_picture_rgba(t, cell_px.clamp(1, 32)).2)
    }

    /// Whether a detection is verified yet (the first answer or the refinement's): what
    /// `bestSoFarOutline` draws, without drawing it.
    #[wasm_bindgen(js_name = hasVerified)]
    pub fn has_verified(&self) -> bool {
        self.session.best_so_far().is_some()
    }

    /// The kernels' work so far per stage (`finepose::work`): `{stage: {renders, pixels_rasterised,
    /// edge_maps, distance_transforms, hog_cells, coverage_lookups, lm_iterations}}`, the same
    /// counts as the native CLI's `--work` for the same inputs.
    #[wasm_bindgen(unchecked_return_type = "Record<string, Record<string, number>>")]
    pub fn work(&self) -> Result<JsValue, JsError> {
        let table: std::collections::BTreeMap<&str, std::collections::BTreeMap<&str, u64>> = self
            .session
            .work()
            .map(|(stage, w)| (stage.name(), w.named().collect()))
            .collect();
        to_js(&table)
    }

    /// Number of candidates found so far (RANSAC, then scored).
    #[wasm_bindgen(js_name = candidateCount)]
    pub fn candidate_count(&self) -> usize {
        self.session
            .candidates()
            .len()
            .max(self.session.scored().len())
    }

    /// Outlines of up to `n` candidates (the best first once scored), each as a flat segment
    /// array, concatenated with a leading count per candidate: `[k, x0, y0, x1, y1, ... (k×4), k, ...]`.
    #[wasm_bindgen(js_name = candidateOutlines)]
    pub fn candidate_outlines(&mut self, model: &Model, n: usize) -> Vec<f32> {
        let photo = self.session.photo();
        let (w, h) = (photo.rgb.width(), photo.rgb.height());
        let mut poses: Vec<(crate::ModelToCamera, f64)> = if self.session.scored().is_empty() {
            self.session
                .candidates()
                .iter()
                .map(|(p, f, _)| (*p, *f))
                .collect()
        } else {
            let mut s: Vec<_> = self.session.scored().iter().collect();
            s.sort_by(|a, b| b.score.total_cmp(&a.score));
            s.iter()
                .map(|c| (c.proposal.pose, c.proposal.focal_px))
                .collect()
        };
        poses.truncate(n);
        let mut out = Vec::new();
        let mut renderer = Renderer::new();
        for (pose, f) in poses {
            let Ok(intrinsics) = crate::Intrinsics::new(f, w, h) else {
                continue;
            };
            let seg = outline_flat(
                &model.mesh,
                &model.edges,
                &mut renderer,
                &crate::Camera { intrinsics, pose },
            );
            out.push((seg.len() / 4) as f32);
            out.extend(seg);
        }
        out
    }
}
