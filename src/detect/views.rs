//! What the page's hits view shows of the detectors (issue 5, "On the page"): each 3D point's best
//! k detections, the model at an overview pose with its interest points, and each point's template
//! as a picture (the rendered edge patch it was trained on above the glyphs of its positive
//! weights β⁺, [`crate::image::views::filter_glyphs_rgba`]).

use super::SBIN;
use super::correspond::{DetectOptions, TemplateHit, per_point};
use super::lda::{Template, TemplateBank};
use super::visibility::visible_in;
use crate::geometry::camera::{Camera, CameraError, Intrinsics, ModelToCamera, Orbit};
use crate::image::views::filter_glyphs_rgba;
use crate::model::interest::InterestPoint;
use crate::model::mesh::Mesh;
use crate::render::Render;

/// Each point's best `k` detections over all its templates (clusters), merged by the NMS that
/// Fig. 6 counts with ([`per_point`], the template window, [`DetectOptions::default`]'s
/// fraction): point by point, best first within a point.
pub fn hits_per_point(bank: &TemplateBank, found: &[TemplateHit], k: usize) -> Vec<TemplateHit> {
    let window_px = (bank.options.cells * SBIN) as f32;
    per_point(
        found,
        bank.points.len(),
        window_px,
        k,
        DetectOptions::default().nms_fraction,
    )
    .into_iter()
    .flatten()
    .collect()
}

/// The template that stands for point `point` on the page: the one behind the point's
/// best-scoring detection in `found` (its best viewpoint cluster in this photo), else the point's
/// template that scores highest on its own patch; `None` when the point has no template.
pub fn point_template(bank: &TemplateBank, found: &[TemplateHit], point: usize) -> Option<usize> {
    let best_hit = found
        .iter()
        .filter(|c| c.point == point && c.template < bank.templates.len())
        .max_by(|a, b| a.score.total_cmp(&b.score));
    best_hit.map(|c| c.template).or_else(|| {
        bank.templates
            .iter()
            .enumerate()
            .filter(|(_, t)| t.point == point)
            .max_by(|a, b| a.1.self_score.total_cmp(&b.1.self_score))
            .map(|(i, _)| i)
    })
}

/// Rows of mid grey between the patch and the glyphs of [`template_picture_rgba`].
pub const PICTURE_GAP_PX: u32 = 2;

/// A template as a picture `side × (2·side + PICTURE_GAP_PX)` with `side = cells · cell_px`
/// (returned with the RGBA bytes, opaque): on top the rendered edge patch it was trained on (white
/// edges on black, 8 px per cell scaled to `cell_px` by nearest neighbour), below the glyphs of its
/// positive weights ([`filter_glyphs_rgba`]): the edges the template rewards, in the same frame.
pub fn template_picture_rgba(t: &Template, cell_px: u32) -> (u32, u32, Vec<u8>) {
    let cell_px = cell_px.max(1);
    let side = t.cells * cell_px;
    let (w, h) = (side, 2 * side + PICTURE_GAP_PX);
    let mut out = Vec::with_capacity((4 * w * h) as usize);
    let patch_side = t.cells * SBIN;
    for y in 0..side {
        for x in 0..side {
            let (px, py) = (x * SBIN / cell_px, y * SBIN / cell_px);
            let on = t
                .patch
                .get((py * patch_side + px) as usize)
                .is_some_and(|&v| v != 0);
            let l = if on { 255 } else { 0 };
            out.extend_from_slice(&[l, l, l, 255]);
        }
    }
    for _ in 0..PICTURE_GAP_PX * w {
        out.extend_from_slice(&[128, 128, 128, 255]);
    }
    out.extend(filter_glyphs_rgba(&t.weights, t.cells, cell_px));
    (w, h, out)
}

/// Azimuth of [`overview_camera`], degrees (0 sees the model's +Z face).
pub const OVERVIEW_AZIMUTH_DEG: f64 = 35.0;
/// Elevation of [`overview_camera`], degrees.
pub const OVERVIEW_ELEVATION_DEG: f64 = 25.0;
/// Fraction of the smaller image side the model's bounding sphere spans in [`overview_camera`].
pub const OVERVIEW_FILL: f64 = 0.9;

/// A camera that shows the whole model in a `width × height` image from above its front-right
/// corner ([`OVERVIEW_AZIMUTH_DEG`], [`OVERVIEW_ELEVATION_DEG`]), looking at its bounding-box
/// centre, the bounding sphere spanning [`OVERVIEW_FILL`] of the smaller side, f = the image width.
pub fn overview_camera(mesh: &Mesh, width: u32, height: u32) -> Result<Camera, CameraError> {
    let intrinsics = Intrinsics::new(width as f64, width, height)?;
    let b = mesh.bounds();
    let target = b.centre();
    let radius = 0.5 * b.size().norm();
    // A sphere of radius r at distance d spans about 2·f·r/d pixels; solve for d.
    let distance_m =
        (2.0 * intrinsics.focal_px * radius / (OVERVIEW_FILL * width.min(height) as f64)).max(1e-6);
    let orbit = Orbit {
        elevation_deg: OVERVIEW_ELEVATION_DEG,
        azimuth_deg: OVERVIEW_AZIMUTH_DEG,
        roll_deg: 0.0,
        distance_m,
        target,
    };
    Ok(Camera {
        intrinsics,
        pose: ModelToCamera::look_at(&orbit),
    })
}

/// Where each point lands in `render` and whether the model hides it there (relative depth
/// tolerance 0.02, as the templates' visibility test): `[u, v, visible, ...]`, pixels and 1/0;
/// NaN for a point behind the camera.
pub fn points_in_view(points: &[InterestPoint], render: &Render) -> Vec<f64> {
    let visible = visible_in(points, render, 0.02);
    points
        .iter()
        .zip(visible)
        .flat_map(|(p, v)| match render.camera.project(&p.position) {
            Some(uv) => [uv.x, uv.y, f64::from(u8::from(v))],
            None => [f64::NAN, f64::NAN, 0.0],
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::background::BackgroundStats;
    use crate::detect::lda::{LdaOptions, train_for_mesh};
    use crate::detect::viewpoints::ViewpointOptions;

    fn lack_bank() -> TemplateBank {
        let mesh = crate::model::catalog::by_name("lack").unwrap().mesh;
        let stats = BackgroundStats::embedded().unwrap();
        train_for_mesh(
            &mesh,
            &stats,
            &ViewpointOptions::default(),
            &LdaOptions::default(),
        )
        .unwrap()
    }

    #[test]
    fn template_pictures_show_the_patch_and_the_weights() {
        let bank = lack_bank();
        let t = &bank.templates[0];
        let (w, h, rgba) = template_picture_rgba(t, 12);
        assert_eq!((w, h), (36, 74));
        assert_eq!(rgba.len(), (4 * w * h) as usize);
        let lit = |rows: std::ops::Range<u32>| {
            rows.flat_map(|y| (0..w).map(move |x| (y * w + x) as usize))
                .filter(|&i| rgba[4 * i] > 40)
                .count()
        };
        // The patch has at least the template's minimum of edge pixels (scaled up 1.5²).
        assert!(lit(0..36) >= LdaOptions::default().min_edge_pixels, "patch");
        assert!(lit(38..74) > 20, "glyphs");
    }

    #[test]
    fn fewer_hits_per_point_at_smaller_k() {
        let bank = lack_bank();
        // Synthetic detections: 12 far-apart hits per template, scores by position.
        let found: Vec<TemplateHit> = bank
            .templates
            .iter()
            .enumerate()
            .flat_map(|(ti, t)| {
                (0..12).map(move |j| TemplateHit {
                    point: t.point,
                    model_xyz: t.model_xyz,
                    cluster: t.cluster,
                    template: ti,
                    pixel: crate::geometry::Point2::new(40.0 * j as f64, 7.0 * ti as f64),
                    scale: 1.0,
                    score: j as f32 + 0.001 * ti as f32,
                })
            })
            .collect();
        let points_with_hits = (0..bank.points.len())
            .filter(|&p| found.iter().any(|c| c.point == p))
            .count();
        let one = hits_per_point(&bank, &found, 1);
        let ten = hits_per_point(&bank, &found, 10);
        assert_eq!(one.len(), points_with_hits);
        assert!(ten.len() > one.len() && ten.len() <= 10 * points_with_hits);
        // The one kept per point is that point's best.
        for c in &one {
            let best = found
                .iter()
                .filter(|d| d.point == c.point)
                .map(|d| d.score)
                .fold(f32::MIN, f32::max);
            assert_eq!(c.score, best);
            assert_eq!(point_template(&bank, &found, c.point), Some(c.template));
        }
    }

    #[test]
    fn the_overview_shows_every_point() {
        let bank = lack_bank();
        let mesh = crate::model::catalog::by_name("lack").unwrap().mesh;
        let cam = overview_camera(&mesh, 240, 180).unwrap();
        let render = crate::render::render(&mesh, &cam);
        let uv = points_in_view(&bank.points, &render);
        assert_eq!(uv.len(), 3 * bank.points.len());
        assert!(
            uv.chunks_exact(3)
                .all(|p| p[0] > 0.0 && p[0] < 240.0 && p[1] > 0.0 && p[1] < 180.0)
        );
        // From above a front corner, most of a table's corners are in sight.
        assert!(uv.chunks_exact(3).filter(|p| p[2] == 1.0).count() * 2 > bank.points.len());
    }
}
