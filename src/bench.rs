//! The fixed inputs and the units of work of the benchmarks (issues 2, 4, 5 and 10), shared by the
//! native bench programs (`src/bin/bench_render.rs`, `src/bin/bench_features.rs`,
//! `src/bin/bench_train.rs`, `--json`) and the
//! wasm bench exports (`src/wasm/bench.rs`, driven by `scripts/bench/*.mjs`), so that both
//! sides time exactly the same work on exactly the same inputs.
//!
//! Nothing here reads a clock: each method does its work once and returns a small figure (a
//! pixel or segment count) that the caller can print or compare, and the caller times it
//! (`std::time::Instant` natively, `performance.now()` in JS).

use crate::Camera;
use crate::detect::background::BackgroundStats;
use crate::detect::lda::{LdaOptions, LdaSolver, train_cluster};
use crate::detect::viewpoints::{ViewpointCluster, ViewpointOptions, viewpoint_clusters};
use crate::error::Error;
use crate::geometry::det;
use crate::image::canny::{CannyParams, EdgeMap, canny, canny_auto};
use crate::image::distance::distance_transform;
use crate::image::gaussian::gaussian_blur;
use crate::image::gradient::sobel;
use crate::image::gray::{GrayF32, rgb_to_gray};
use crate::image::hog::{PyramidParams, hog, hog_pyramid};
use crate::image::hough::{HoughParams, PolarLine, hough_lines, line_segments};
use crate::image::lbp::{LbpMethod, local_binary_pattern};
use crate::image::superpixels::{SuperpixelParams, felzenszwalb_rgb};
use crate::model::edges::MeshEdges;
use crate::model::interest::{InterestOptions, InterestPoint, interest_points};
use crate::model::mesh::Mesh;
use crate::preview::{PreviewView, preview_camera};
use crate::render::{EdgeOptions, OUTLINE_CREASE_DEG, Renderer, outline_segments};
use image::RgbImage;

/// Width of every benchmark render, pixels.
pub const RENDER_WIDTH: u32 = 640;
/// Height of every benchmark render, pixels.
pub const RENDER_HEIGHT: u32 = 480;
/// Focal length of every benchmark render, pixels (a 56° horizontal field of view at 640 px).
pub const RENDER_FOCAL_PX: f64 = 600.0;
/// The (azimuth, elevation) pairs of the benchmark views, degrees: eight directions around the
/// model, from slightly above to well above, as a photographer would stand.
pub const RENDER_VIEWS_DEG: [(f64, f64); 8] = [
    (0.0, 10.0),
    (45.0, 20.0),
    (90.0, 30.0),
    (135.0, 15.0),
    (180.0, 25.0),
    (225.0, 35.0),
    (270.0, 10.0),
    (315.0, 20.0),
];
/// Fraction of the image height the model's bounding sphere spans in every view.
pub const RENDER_FILL: f64 = 0.8;

/// One model rendered from the benchmark views, with the renderer's buffers reused across calls.
#[derive(Debug, Clone)]
pub struct RenderBench {
    mesh: Mesh,
    edges: MeshEdges,
    renderer: Renderer,
    cameras: Vec<Camera>,
}

impl RenderBench {
    /// The benchmark views of `mesh`: [`RENDER_VIEWS_DEG`] around its bounding-box centre, at the
    /// distance where its bounding sphere spans [`RENDER_FILL`] of a 640 × 480 image (f = 600 px).
    pub fn new(mesh: Mesh) -> Result<Self, Error> {
        let radius = 0.5 * mesh.bounds().size().norm();
        // Sphere of radius r at distance d spans 2·f·r/d pixels (small-angle); solve for d.
        let distance = 2.0 * RENDER_FOCAL_PX * radius / (RENDER_FILL * RENDER_HEIGHT as f64);
        let cameras = RENDER_VIEWS_DEG
            .iter()
            .map(|&(azimuth, elevation)| {
                preview_camera(
                    &mesh,
                    &PreviewView {
                        azimuth,
                        elevation,
                        roll: 0.0,
                        distance,
                        focal: RENDER_FOCAL_PX,
                        width: RENDER_WIDTH,
                        height: RENDER_HEIGHT,
                        x: RENDER_WIDTH as f64 / 2.0,
                        y: RENDER_HEIGHT as f64 / 2.0,
                    },
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let edges = MeshEdges::new(&mesh);
        Ok(Self {
            mesh,
            edges,
            renderer: Renderer::new(),
            cameras,
        })
    }

    /// The number of views ([`RENDER_VIEWS_DEG`]).
    pub fn views(&self) -> usize {
        self.cameras.len()
    }

    /// The model's triangle count.
    pub fn triangles(&self) -> usize {
        self.mesh.triangles().len()
    }

    /// Renders view `view` (taken modulo [`Self::views`]); returns the covered pixel count.
    pub fn render(&mut self, view: usize) -> usize {
        match self.cameras.get(view % self.cameras.len().max(1)) {
            Some(cam) => self.renderer.render(&self.mesh, cam).covered(),
            None => 0,
        }
    }

    /// The edge map (default [`EdgeOptions`]) of the last render; returns its edge pixel count.
    pub fn edge_map(&self) -> usize {
        self.renderer
            .last()
            .edge_map(&EdgeOptions::default())
            .count()
    }

    /// The outline segments of the last render (the page's outline); returns their count.
    pub fn outline(&self) -> usize {
        outline_segments(
            &self.mesh,
            &self.edges,
            self.renderer.last(),
            OUTLINE_CREASE_DEG,
        )
        .len()
    }
}

/// The image-feature stages, by the names the native table, `scripts/bench_opencv.py` and
/// `scripts/bench/features.mjs` share.
pub const FEATURE_STAGES: &[&str] = &[
    "gray",
    "gaussian σ=1.4",
    "sobel",
    "canny 50/150",
    "canny auto (σ=1.4, q=0.9)",
    "distance transform",
    "resize (one level)",
    "resize pyramid (5/octave)",
    "hog 8 px",
    "hog pyramid (5/octave)",
    "fine hog 2 px",
    "hough lines",
    "segments (all lines)",
    "superpixels",
    "lbp 8,1 uniform",
];

/// Scale of the "resize (one level)" stage (about one level of a 5-per-octave pyramid).
pub const RESIZE_SCALE: f64 = 0.87;

/// One photo and the intermediate images every stage starts from.
#[derive(Debug, Clone)]
pub struct FeatureBench {
    rgb: RgbImage,
    /// Grey in [0, 255] as floats (our conversion).
    gray: GrayF32,
    /// Grey quantised to 8 bits, the input OpenCV's Canny gets.
    gray8: GrayF32,
    /// Canny 50/150 of `gray8`: the input of the distance transform and Hough stages.
    edges: EdgeMap,
    /// The automatic-threshold edge map as an image: the input of the HOG stages.
    edge_image: GrayF32,
    lines: Vec<PolarLine>,
    pyramid: Vec<(u32, u32)>,
}

impl FeatureBench {
    /// Prepares the inputs of every stage from a decoded photo.
    pub fn new(rgb: RgbImage) -> Result<Self, Error> {
        let gray = rgb_to_gray(&rgb)?;
        let luma = image::DynamicImage::ImageRgb8(rgb.clone()).to_luma8();
        let gray8 = GrayF32::from_luma8(&luma)?;
        let edges = canny(&gray8, 50.0, 150.0)?;
        let (auto_edges, _) = canny_auto(&gray, &CannyParams::default())?;
        let edge_image = auto_edges.to_gray();
        let lines = hough_lines(&edges, &HoughParams::default())?;
        let pyramid = pyramid_sizes(gray.width, gray.height, &PyramidParams::default());
        Ok(Self {
            rgb,
            gray,
            gray8,
            edges,
            edge_image,
            lines,
            pyramid,
        })
    }

    /// Width and height of the photo, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.gray.width, self.gray.height)
    }

    /// The (width, height) of the levels after level 0 of the default HOG pyramid, the sizes the
    /// "resize pyramid" stage resamples the grey image to (each from the full-size image, as
    /// [`hog_pyramid`] does).
    pub fn pyramid_sizes(&self) -> &[(u32, u32)] {
        &self.pyramid
    }

    /// The (width, height) of the "resize (one level)" stage.
    pub fn one_level_size(&self) -> (u32, u32) {
        let (w, h) = self.size();
        (
            (w as f64 * RESIZE_SCALE) as u32,
            (h as f64 * RESIZE_SCALE) as u32,
        )
    }

    /// Runs stage `index` of [`FEATURE_STAGES`] once; returns a size of its output (pixels, lines,
    /// cells or segments) so that the work cannot be optimised away. An unknown index does nothing
    /// and returns 0.
    pub fn run(&self, index: usize) -> Result<usize, Error> {
        let n = match index {
            0 => rgb_to_gray(&self.rgb)?.data.len(),
            1 => gaussian_blur(&self.gray, 1.4)?.data.len(),
            2 => sobel(&self.gray).gx.len(),
            3 => canny(&self.gray8, 50.0, 150.0)?.count(),
            4 => canny_auto(&self.gray, &CannyParams::default())?.0.count(),
            5 => distance_transform(&self.edges).distances().len(),
            6 => {
                let (w, h) = self.one_level_size();
                self.edge_image.resize_area(w, h)?.data.len()
            }
            7 => {
                let mut n = 0;
                for &(w, h) in &self.pyramid {
                    n += self.gray.resize_area(w, h)?.data.len();
                }
                n
            }
            8 => hog(&self.edge_image, 8)?.cells_x as usize,
            9 => hog_pyramid(&self.edge_image, &PyramidParams::default())?
                .levels
                .len(),
            10 => hog(&self.edge_image, 2)?.cells_x as usize,
            11 => hough_lines(&self.edges, &HoughParams::default())?.len(),
            12 => self
                .lines
                .iter()
                .map(|l| line_segments(&self.edges, l, 20.0, 3.0).len())
                .sum(),
            13 => felzenszwalb_rgb(&self.rgb, &SuperpixelParams::default())?.count as usize,
            14 => local_binary_pattern(&self.gray, 8, 1.0, LbpMethod::Uniform)?
                .codes
                .len(),
            _ => 0,
        };
        Ok(n)
    }
}

/// The level sizes after level 0 of [`hog_pyramid`] with `params` on a `width × height` image
/// (the same rule: 2^(−i/levels_per_octave), rounded, until a side is under `(min_cells + 2)·sbin`).
fn pyramid_sizes(width: u32, height: u32, params: &PyramidParams) -> Vec<(u32, u32)> {
    let min = (params.min_cells.max(1) + 2) as f64 * params.sbin as f64;
    let per_octave = params.levels_per_octave.max(1) as f64;
    let mut sizes = Vec::new();
    for i in 1..64 {
        let scale = det::pow(2.0, -(i as f64) / per_octave);
        let (w, h) = (
            (width as f64 * scale).round(),
            (height as f64 * scale).round(),
        );
        if w < min || h < min {
            break;
        }
        sizes.push((w as u32, h as u32));
    }
    sizes
}

/// Detector training at model load (issue 5), as the session's model and detectors stages do it
/// for one catalog model: the setup (mesh edges, 3D interest points, viewpoint clusters), Σ + λI
/// assembled from the embedded background statistics and factored once ([`LdaSolver`]), then
/// every cluster's templates ([`train_cluster`]: a render, its edge map, a HOG per visible point
/// and two triangular solves each). Default [`InterestOptions`], [`ViewpointOptions`] and
/// [`LdaOptions`], the session's.
#[derive(Debug, Clone)]
pub struct TrainBench {
    mesh: Mesh,
    stats: BackgroundStats,
    points: Vec<InterestPoint>,
    clusters: Vec<ViewpointCluster>,
    solver: Option<LdaSolver>,
    renderer: Renderer,
}

impl TrainBench {
    /// A bench for `mesh` with the embedded background statistics; nothing trained yet.
    pub fn new(mesh: Mesh) -> Result<Self, Error> {
        let stats = BackgroundStats::embedded()?;
        Ok(Self {
            mesh,
            stats,
            points: Vec::new(),
            clusters: Vec::new(),
            solver: None,
            renderer: Renderer::new(),
        })
    }

    /// The model's triangle count.
    pub fn triangles(&self) -> usize {
        self.mesh.triangles().len()
    }

    /// Mesh edges, interest points and viewpoint clusters (the session's model stage without the
    /// factor); returns the number of interest points.
    pub fn setup(&mut self) -> usize {
        let edges = MeshEdges::new(&self.mesh);
        self.points = interest_points(&self.mesh, &edges, &InterestOptions::default());
        self.clusters = viewpoint_clusters(&self.mesh, &ViewpointOptions::default());
        self.points.len()
    }

    /// The number of viewpoint clusters (after [`Self::setup`]).
    pub fn clusters(&self) -> usize {
        self.clusters.len()
    }

    /// Assembles and factors `Σ + λI` ([`LdaSolver::new`]); returns its side (`cells² · 31`).
    pub fn factor(&mut self) -> Result<usize, Error> {
        let o = LdaOptions::default();
        self.solver = Some(LdaSolver::new(&self.stats, o.cells, o.lambda)?);
        Ok((o.cells * o.cells) as usize * crate::image::hog::HOG_DIMS)
    }

    /// Every cluster's templates with the factor of [`Self::factor`] (made first if missing);
    /// returns the number of templates.
    pub fn templates(&mut self) -> Result<usize, Error> {
        if self.solver.is_none() {
            self.factor()?;
        }
        let Some(solver) = self.solver.as_ref() else {
            return Ok(0);
        };
        let o = LdaOptions::default();
        let mut templates = Vec::new();
        for c in &self.clusters {
            train_cluster(
                &self.mesh,
                &self.points,
                c,
                solver,
                &o,
                &mut self.renderer,
                &mut templates,
            );
        }
        Ok(templates.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_bench_trains_what_the_library_trains() {
        let mesh = crate::model::catalog::by_name("lack").unwrap().mesh;
        let bank = crate::detect::lda::train_for_mesh(
            &mesh,
            &BackgroundStats::embedded().unwrap(),
            &ViewpointOptions::default(),
            &LdaOptions::default(),
        )
        .unwrap();
        let mut b = TrainBench::new(mesh).unwrap();
        assert_eq!(b.setup(), bank.points.len());
        assert_eq!(b.clusters(), bank.clusters.len());
        assert_eq!(b.factor().unwrap(), 279);
        assert_eq!(b.templates().unwrap(), bank.templates.len());
    }

    #[test]
    fn pyramid_sizes_match_the_hog_pyramid() {
        let img = GrayF32::from_raw(640, 480, vec![0.0; 640 * 480]).unwrap();
        let p = hog_pyramid(&img, &PyramidParams::default()).unwrap();
        let ours = pyramid_sizes(640, 480, &PyramidParams::default());
        let theirs: Vec<(u32, u32)> = p.levels.iter().skip(1).map(|l| l.size).collect();
        assert_eq!(ours, theirs);
    }

    #[test]
    fn every_catalog_model_is_in_view_in_every_benchmark_view() {
        for m in crate::model::catalog::catalog() {
            let mut b = RenderBench::new(m.mesh).unwrap();
            for v in 0..b.views() {
                let covered = b.render(v);
                // The bounding sphere spans 80 % of the height: the model covers a good part of
                // the image and does not fill it.
                assert!(
                    covered > 2_000 && covered < 640 * 480 / 2,
                    "{} view {v}: {covered} px",
                    m.name
                );
                let bbox = b.renderer.last().image_bbox().unwrap();
                assert!(
                    bbox[0] > 0 && bbox[1] > 0 && bbox[2] < 640 && bbox[3] < 480,
                    "{} view {v}: {bbox:?}",
                    m.name
                );
            }
        }
    }
}
