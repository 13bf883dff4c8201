//! The edge map of a render: which pixels lie on the silhouette, on a crease, or on a depth
//! discontinuity.
//!
//! The rendered model has no appearance, so the pipeline compares edge maps (docs/METHOD.md: the modality
//! gap; Eq. 6 HOG of edge maps, Eq. 8 chamfer). From the face-id and depth buffers, each pair of
//! 4-neighbouring pixels (p, q) is classified:
//! - **silhouette**: one is covered and the other empty; the covered pixel is marked;
//! - **depth discontinuity**: different triangles, and the plane of neither triangle, extended to the
//!   other pixel's centre, comes within `depth_rel` (relative) of the depth found there (so coplanar
//!   splits and creases, where at least one plane extends continuously, are not discontinuities);
//!   the nearer pixel is marked;
//! - **crease**: different triangles whose camera-facing normals turn by more than `crease_deg`; the
//!   nearer pixel is marked.
//!
//! Pixels on the border of the render are not silhouettes merely for touching the border.

use super::raster::{NO_FACE, Render};
use crate::geometry::det;

/// What [`Render::edge_map`] marks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeOptions {
    /// Faces that turn by more than this many degrees meet at a crease. Default: 30.
    pub crease_deg: f64,
    /// Relative depth gap (of the depth, unitless) above which neighbouring pixels of different
    /// triangles are a depth discontinuity. Default: 0.01.
    pub depth_rel: f64,
    /// Mark the silhouette. Default: true.
    pub silhouette: bool,
    /// Mark creases. Default: true.
    pub creases: bool,
    /// Mark depth discontinuities. Default: true.
    pub depth: bool,
}

impl Default for EdgeOptions {
    fn default() -> Self {
        Self {
            crease_deg: 30.0,
            depth_rel: 0.01,
            silhouette: true,
            creases: true,
            depth: true,
        }
    }
}

impl EdgeOptions {
    /// These options with another crease angle in degrees. Default: 30.
    #[must_use]
    pub fn crease_deg(mut self, deg: f64) -> Self {
        self.crease_deg = deg;
        self
    }
    /// These options with another relative depth gap. Default: 0.01.
    #[must_use]
    pub fn depth_rel(mut self, rel: f64) -> Self {
        self.depth_rel = rel;
        self
    }
}

/// Edge pixels of a render, one byte of flags per pixel ([`RenderedEdges::SILHOUETTE`], [`RenderedEdges::CREASE`],
/// [`RenderedEdges::DEPTH`]); 0 = not an edge. Row-major, `y · width + x`, same grid as the [`Render`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderedEdges {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Flags per pixel.
    pub data: Vec<u8>,
}

impl RenderedEdges {
    /// On the silhouette (covered pixel next to an empty one).
    pub const SILHOUETTE: u8 = 1;
    /// On a crease between faces turning by more than the crease angle.
    pub const CREASE: u8 = 2;
    /// On the near side of a depth discontinuity.
    pub const DEPTH: u8 = 4;

    /// Whether pixel (x, y) is an edge pixel of any kind (false outside).
    #[inline]
    pub fn is_edge(&self, x: u32, y: u32) -> bool {
        x < self.width
            && y < self.height
            && self
                .data
                .get(y as usize * self.width as usize + x as usize)
                .is_some_and(|&v| v != 0)
    }

    /// Number of edge pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&v| v != 0).count()
    }

    /// The edge pixels as (x, y), row by row. A render's edge map is mostly empty, so the scan
    /// steps over eight empty pixels at a time (a pass over every window the refinement renders).
    pub fn pixels(&self) -> Vec<[u32; 2]> {
        let w = self.width.max(1) as usize;
        let mut out = Vec::new();
        for (y, row) in self.data.chunks(w).enumerate() {
            let words = row.chunks_exact(8);
            let rest = words.remainder();
            let x0 = row.len() - rest.len();
            for (k, word) in words.enumerate() {
                let bytes: [u8; 8] = word.try_into().unwrap_or_default();
                if u64::from_ne_bytes(bytes) == 0 {
                    continue;
                }
                for (i, &v) in word.iter().enumerate() {
                    if v != 0 {
                        out.push([(8 * k + i) as u32, y as u32]);
                    }
                }
            }
            for (i, &v) in rest.iter().enumerate() {
                if v != 0 {
                    out.push([(x0 + i) as u32, y as u32]);
                }
            }
        }
        out
    }

    /// 1.0 at edge pixels, 0.0 elsewhere (for HOG of edge maps).
    pub fn weights(&self) -> Vec<f32> {
        self.data
            .iter()
            .map(|&v| if v != 0 { 1.0 } else { 0.0 })
            .collect()
    }
}

impl Render {
    /// The edge map of this render (module docs of [`crate::render::edges`]).
    pub fn edge_map(&self, options: &EdgeOptions) -> RenderedEdges {
        let mut e = RenderedEdges {
            width: 0,
            height: 0,
            data: Vec::new(),
        };
        self.edge_map_into(options, &mut e);
        e
    }

    /// [`Render::edge_map`] into an existing map, reusing its buffer.
    pub fn edge_map_into(&self, options: &EdgeOptions, out: &mut RenderedEdges) {
        crate::work::add(crate::work::Kernel::EdgeMaps, 1);
        let (w, h) = (self.width as usize, self.height as usize);
        out.width = self.width;
        out.height = self.height;
        out.data.clear();
        out.data.resize(w * h, 0);
        let cos_crease = det::cos(options.crease_deg.to_radians());
        let rel = if options.depth_rel.is_finite() && options.depth_rel >= 0.0 {
            options.depth_rel
        } else {
            0.01
        };
        // Each pixel against its right and its lower neighbour. Most pairs lie inside one triangle
        // or in the empty background, so both are compared a block of pixels at a time (a
        // branch-free OR that vectorises) and only blocks with a change are looked at pixel by
        // pixel. The marks are ORs, so their order does not matter.
        const BLOCK: usize = 16;
        let face = &self.face;
        for y in 0..h {
            let p0 = y * w;
            let row = &face[p0..p0 + w];
            let below = (y + 1 < h).then(|| &face[p0 + w..p0 + 2 * w]);
            for x0 in (0..w).step_by(BLOCK) {
                let x1 = (x0 + BLOCK).min(w);
                let right = x1.min(w - 1);
                let across = x0 < right
                    && row[x0..right]
                        .iter()
                        .zip(&row[x0 + 1..=right])
                        .fold(false, |a, (f, g)| a | (f != g));
                if across {
                    for x in x0..right {
                        if row[x + 1] != row[x] {
                            let p = p0 + x;
                            self.mark_pair(
                                out,
                                options,
                                [x, y, p],
                                [x + 1, y, p + 1],
                                cos_crease,
                                rel,
                            );
                        }
                    }
                }
                let Some(below) = below else {
                    continue;
                };
                let down = row[x0..x1]
                    .iter()
                    .zip(&below[x0..x1])
                    .fold(false, |a, (f, g)| a | (f != g));
                if down {
                    for x in x0..x1 {
                        if below[x] != row[x] {
                            let p = p0 + x;
                            self.mark_pair(
                                out,
                                options,
                                [x, y, p],
                                [x, y + 1, p + w],
                                cos_crease,
                                rel,
                            );
                        }
                    }
                }
            }
        }
    }

    /// Marks the edge between neighbouring pixels `[x, y, index]` covered by different faces.
    #[inline]
    fn mark_pair(
        &self,
        out: &mut RenderedEdges,
        options: &EdgeOptions,
        [x, y, p]: [usize; 3],
        [qx, qy, q]: [usize; 3],
        cos_crease: f64,
        rel: f64,
    ) {
        let (fp, fq) = (self.face[p], self.face[q]);
        if fp == NO_FACE || fq == NO_FACE {
            if options.silhouette {
                out.data[if fp == NO_FACE { q } else { p }] |= RenderedEdges::SILHOUETTE;
            }
            return;
        }
        if self.coplanar(fp, fq) {
            // Two triangles of one plane: no depth step, no crease (what the tests below find).
            return;
        }
        let flag = self.classify(
            [x as u32, y as u32, fp],
            [qx as u32, qy as u32, fq],
            cos_crease,
            rel,
            options,
        );
        if flag != 0 {
            let near = if self.depth[q] < self.depth[p] { q } else { p };
            out.data[near] |= flag;
        }
    }

    /// Whether triangles `a` and `b` lie in one plane (equal inverse-depth planes to 1e-9 relative).
    #[inline]
    fn coplanar(&self, a: u32, b: u32) -> bool {
        match (self.planes.get(a as usize), self.planes.get(b as usize)) {
            (Some(&[a0, a1, a2]), Some(&[b0, b1, b2])) => {
                let scale = a0.abs() + a1.abs() + a2.abs();
                (a0 - b0).abs() + (a1 - b1).abs() + (a2 - b2).abs() <= 1e-9 * scale
            }
            _ => false,
        }
    }

    /// The flag of a pair of neighbouring pixels [x, y, face] covered by different triangles.
    fn classify(
        &self,
        p: [u32; 3],
        q: [u32; 3],
        cos_crease: f64,
        rel: f64,
        options: &EdgeOptions,
    ) -> u8 {
        if options.depth {
            let zp = 1.0 / self.inv_depth_of(p[2], p[0], p[1]);
            let zq = 1.0 / self.inv_depth_of(q[2], q[0], q[1]);
            // Each plane extended to the other pixel's centre.
            let wpq = self.inv_depth_of(p[2], q[0], q[1]);
            let wqp = self.inv_depth_of(q[2], p[0], p[1]);
            let far = |w: f64, z: f64| !(w > 0.0) || (1.0 / w - z).abs() > rel * z;
            if far(wpq, zq) && far(wqp, zp) {
                return RenderedEdges::DEPTH;
            }
        }
        if options.creases {
            let (a, b) = (self.facing_normal(p[2]), self.facing_normal(q[2]));
            if a[0] * b[0] + a[1] * b[1] + a[2] * b[2] < cos_crease {
                return RenderedEdges::CREASE;
            }
        }
        0
    }
}

#[cfg(test)]
mod tests {
    use super::{EdgeOptions, RenderedEdges};
    use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
    use crate::render::{RenderOptions, Renderer};

    /// The block-skipping scan marks the same pixels with the same flags as the pixel-by-pixel one
    /// it replaced, on catalog models from several views, whole images and odd-sized windows.
    #[test]
    fn the_blocked_scan_marks_what_the_pixel_scan_marks() {
        let mut renderer = Renderer::new();
        let mut rng = crate::rng::Pcg32::new(5, 1);
        let mut compared = 0;
        for name in ["lack", "billy", "micke", "ivar_chair", "lisabo_round"] {
            let mesh = crate::model::catalog::by_name(name).expect("catalog").mesh;
            for k in 0..4 {
                let pose = ModelToCamera::look_at(&Orbit {
                    elevation_deg: rng.uniform(5.0, 60.0),
                    azimuth_deg: rng.uniform(0.0, 360.0),
                    roll_deg: rng.uniform(-10.0, 10.0),
                    distance_m: rng.uniform(2.5, 5.0),
                    target: mesh.bounds().centre(),
                });
                let camera = Camera {
                    intrinsics: Intrinsics::new(700.0, 333, 251).expect("valid"),
                    pose,
                };
                let roi = [
                    [0, 0, 333, 251],
                    [37, 21, 300, 200],
                    [101, 90, 118, 93],
                    [0, 0, 1, 251],
                ][k];
                let r = renderer.render_with(&mesh, &camera, &RenderOptions::default().roi(roi));
                for options in [
                    EdgeOptions::default(),
                    EdgeOptions::default().crease_deg(10.0),
                ] {
                    let got = r.edge_map(&options);
                    let (w, h) = (r.width as usize, r.height as usize);
                    let mut want = RenderedEdges {
                        width: r.width,
                        height: r.height,
                        data: vec![0; w * h],
                    };
                    let cos_crease = crate::geometry::det::cos(options.crease_deg.to_radians());
                    for y in 0..h {
                        for x in 0..w {
                            let p = y * w + x;
                            if x + 1 < w && r.face[p + 1] != r.face[p] {
                                r.mark_pair(
                                    &mut want,
                                    &options,
                                    [x, y, p],
                                    [x + 1, y, p + 1],
                                    cos_crease,
                                    options.depth_rel,
                                );
                            }
                            if y + 1 < h && r.face[p + w] != r.face[p] {
                                r.mark_pair(
                                    &mut want,
                                    &options,
                                    [x, y, p],
                                    [x, y + 1, p + w],
                                    cos_crease,
                                    options.depth_rel,
                                );
                            }
                        }
                    }
                    assert_eq!(got, want, "{name}, view {k}");
                    compared += got.count();
                }
            }
        }
        assert!(compared > 10_000, "{compared} edge pixels compared");
    }

    /// The word-skipping scan lists the same pixels, in the same order, as a pixel-by-pixel one, on
    /// widths that are and are not multiples of eight.
    #[test]
    fn pixels_lists_every_set_pixel_row_by_row() {
        let mut rng = crate::rng::Pcg32::new(3, 9);
        for (w, h) in [(1u32, 5u32), (8, 3), (13, 7), (64, 4), (77, 9)] {
            let data: Vec<u8> = (0..w * h)
                .map(|_| match rng.next_u32() % 11 {
                    0 => RenderedEdges::SILHOUETTE,
                    1 => RenderedEdges::CREASE,
                    _ => 0,
                })
                .collect();
            let e = RenderedEdges {
                width: w,
                height: h,
                data,
            };
            let slow: Vec<[u32; 2]> = (0..w * h)
                .filter(|&i| e.data[i as usize] != 0)
                .map(|i| [i % w, i / w])
                .collect();
            assert_eq!(e.pixels(), slow, "{w} × {h}");
            assert_eq!(e.pixels().len(), e.count());
        }
    }
}
