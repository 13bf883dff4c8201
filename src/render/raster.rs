//! Scan conversion with a z-buffer: which triangle is nearest at each pixel centre, and how far.
//!
//! The pipeline per triangle (one thread, no allocation once the buffers have grown):
//! 1. vertices to the camera frame (`X_cam = R·X + t`, [`crate::geometry::camera`]);
//! 2. triangles entirely in front of the near plane z = `near_m` are projected as they are; triangles
//!    crossing it are clipped (Sutherland–Hodgman on one plane), not dropped; triangles behind it
//!    are skipped;
//! 3. a screen-space bounding box test culls triangles outside the image (or region of interest);
//!    vertices farther than [`GUARD_PX`] outside the image are clipped to that guard band in 2D, so that
//!    fixed-point edge functions cannot overflow;
//! 4. coverage by edge functions on a fixed-point grid of 1/256 pixel ([`SUBPIXEL_BITS`]) with the
//!    top-left fill rule (Direct3D 10 / OpenGL convention, Pineda 1988 "A parallel algorithm for
//!    polygon rasterization"): a pixel centre (i + 0.5, j + 0.5) exactly on an edge belongs to the
//!    triangle only when that edge is a top or a left edge, so two triangles sharing an edge cover
//!    every pixel along it exactly once. Integer edge functions make that exact; floating-point ones
//!    do not (E(a, b, p) and −E(b, a, p) may round differently);
//! 5. depth: 1/z is affine in the image (`1/z = a·(u − cx) + b·(v − cy) + c`, from the triangle's
//!    camera-frame plane n·X = d: `a = n_x/(f·d)`, `b = n_y/(f·d)`, `c = n_z/d`), so the test runs on 1/z
//!    (larger is nearer) without a division per fragment; the final pass turns it into camera-frame z
//!    at each covered pixel centre with one f64 division, i.e. exactly the ray–plane intersection.
//!
//! Back faces are rasterized like front faces (models from the wild have inverted or inconsistent
//! winding; depth decides). Ties in depth keep the triangle that came first, so the output depends only
//! on the mesh and the camera. Only f64/i64 additions, multiplications, divisions and `round` are used
//! (no transcendental functions, no fused multiply-add), so native and wasm32 renders are bit-identical.
//!
//! Length: about 680 lines of code (the rasteriser, its spans and buffers) and its tests after them.

use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use crate::model::mesh::Mesh;

/// Sub-pixel precision of the coverage grid: vertices snap to 1/2^8 = 1/256 pixel.
pub const SUBPIXEL_BITS: u32 = 8;
const SUB: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = SUB / 2;

/// Half-width of the guard band in pixels: screen-space polygons are clipped to
/// [−GUARD_PX, W + GUARD_PX] × [−GUARD_PX, H + GUARD_PX] before snapping. With image sides at most
/// [`MAX_SIDE`], snapped coordinates stay below 2^28 and every edge function below 2^59 (no i64 overflow).
pub const GUARD_PX: f64 = 524_288.0;

/// The largest image side the rasterizer renders; larger intrinsics are rendered over their top-left
/// `MAX_SIDE × MAX_SIDE` pixels. Default: 16384.
pub const MAX_SIDE: u32 = 16_384;

/// The default near plane in metres (camera-frame z). Default: 1e-3.
pub const DEFAULT_NEAR_M: f64 = 1e-3;

/// How to render: the near plane and an optional region of interest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Near plane (camera-frame z, metres); parts of triangles nearer than this are clipped away.
    /// A value that is not positive and finite means the default. Default: 1e-3.
    pub near_m: f64,
    /// Render only image pixels `[x0, x1) × [y0, y1)`, given as `[x0, y0, x1, y1]` (clamped to the
    /// image). The [`Render`] then covers just that rectangle, with `origin = [x0, y0]`. Default: `None`
    /// (the whole image).
    pub roi: Option<[u32; 4]>,
    /// Skip the back faces of the mesh's closed shells ([`Mesh::shell_sides`]) when no shell can be
    /// seen from inside: the camera outside the mesh's box, every vertex beyond the near plane, the
    /// pose a rotation. Whatever such a face covers, a front face of its shell covers nearer, so the
    /// render is the same but at pixel centres that the coverage's snap to 1/256 pixel puts just
    /// beyond a silhouette edge, where the back face's exact plane is the nearer (tested on the
    /// catalog: 89 of 5.4 million covered pixels differ). Default: false (the pipeline's renders
    /// do not skip them yet: `score::window_render`).
    pub cull_back_faces: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            near_m: DEFAULT_NEAR_M,
            roi: None,
            cull_back_faces: false,
        }
    }
}

impl RenderOptions {
    /// These options with another near plane. Default: 1e-3.
    #[must_use]
    pub fn near_m(mut self, near_m: f64) -> Self {
        self.near_m = near_m;
        self
    }
    /// These options with back faces of closed shells skipped or not. Default: drawn.
    #[must_use]
    pub fn cull_back_faces(mut self, cull: bool) -> Self {
        self.cull_back_faces = cull;
        self
    }
    /// These options with a region of interest `[x0, y0, x1, y1]` in image pixels. Default: none.
    #[must_use]
    pub fn roi(mut self, roi: [u32; 4]) -> Self {
        self.roi = Some(roi);
        self
    }
}

/// A rendered view: per-pixel depth and triangle index over the rendered rectangle.
///
/// Pixel (x, y) of a render is image pixel (origin[0] + x, origin[1] + y); buffers are row-major,
/// index `y · width + x`. Without a region of interest, origin is (0, 0) and the render is the image.
#[derive(Debug, Clone, PartialEq)]
pub struct Render {
    /// The image pixel of this render's pixel (0, 0).
    pub origin: [u32; 2],
    /// Columns of the render.
    pub width: u32,
    /// Rows of the render.
    pub height: u32,
    /// Camera-frame z in metres of the nearest surface at each pixel centre; `f32::INFINITY` where
    /// nothing was drawn.
    pub depth: Vec<f32>,
    /// Index of the nearest triangle (into [`Mesh::triangles`]) at each pixel centre; `u32::MAX` where
    /// nothing was drawn.
    pub face: Vec<u32>,
    /// The camera the render was made with.
    pub camera: Camera,
    /// Per triangle, the inverse-depth plane `[a, b, c]`: `1/z = a·(u − cx) + b·(v − cy) + c` with
    /// (u, v) in image pixels and (cx, cy) the principal point. Valid for every triangle in `face`.
    pub(crate) planes: Vec<[f64; 3]>,
}

/// The value of `face` where nothing was drawn.
pub const NO_FACE: u32 = u32::MAX;

impl Render {
    fn empty() -> Self {
        let camera = Camera {
            intrinsics: Intrinsics {
                focal_px: 1.0,
                width: 1,
                height: 1,
            },
            pose: ModelToCamera::identity(),
        };
        Self {
            origin: [0, 0],
            width: 0,
            height: 0,
            depth: Vec::new(),
            face: Vec::new(),
            camera,
            planes: Vec::new(),
        }
    }

    /// The buffer index of render pixel (x, y), or `None` outside the render.
    #[inline]
    pub fn index(&self, x: u32, y: u32) -> Option<usize> {
        (x < self.width && y < self.height).then(|| y as usize * self.width as usize + x as usize)
    }

    /// The triangle at render pixel (x, y), or `None` when empty or outside.
    #[inline]
    pub fn face_at(&self, x: u32, y: u32) -> Option<u32> {
        self.index(x, y)
            .and_then(|i| self.face.get(i).copied())
            .filter(|&f| f != NO_FACE)
    }

    /// Camera-frame z in metres at render pixel (x, y), or `None` when empty or outside.
    #[inline]
    pub fn depth_at(&self, x: u32, y: u32) -> Option<f32> {
        self.face_at(x, y)?;
        self.index(x, y).and_then(|i| self.depth.get(i).copied())
    }

    /// The part id (see [`Mesh::triangle_parts`]) at render pixel (x, y), or `None` when empty, outside,
    /// or when `mesh` is not the mesh that was rendered.
    pub fn part_at(&self, mesh: &Mesh, x: u32, y: u32) -> Option<u32> {
        let f = self.face_at(x, y)?;
        mesh.triangle_parts().get(f as usize).copied()
    }

    /// Number of covered pixels.
    pub fn covered(&self) -> usize {
        self.face.iter().filter(|&&f| f != NO_FACE).count()
    }

    /// The principal point (cx, cy) minus the origin: centred coordinates of render pixel (x, y) are
    /// (x + 0.5 − ox, y + 0.5 − oy).
    #[inline]
    pub(crate) fn centred_offset(&self) -> [f64; 2] {
        let k = &self.camera.intrinsics;
        [
            k.width as f64 * 0.5 - self.origin[0] as f64,
            k.height as f64 * 0.5 - self.origin[1] as f64,
        ]
    }

    /// 1/z of triangle `f`'s plane at the centre of render pixel (x, y) (may be ≤ 0 off the triangle).
    #[inline]
    pub(crate) fn inv_depth_of(&self, f: u32, x: u32, y: u32) -> f64 {
        let [ox, oy] = self.centred_offset();
        match self.planes.get(f as usize) {
            Some(&[a, b, c]) => a * (x as f64 + 0.5 - ox) + b * (y as f64 + 0.5 - oy) + c,
            None => 0.0,
        }
    }

    /// The camera-frame unit normal of triangle `f`, turned to face the camera (n · X < 0 on the
    /// surface), from its inverse-depth plane: n/d = (a·f, b·f, c). Zero for an unknown triangle.
    pub(crate) fn facing_normal(&self, f: u32) -> [f64; 3] {
        let Some(&[a, b, c]) = self.planes.get(f as usize) else {
            return [0.0; 3];
        };
        let fp = self.camera.intrinsics.focal_px;
        let m = [a * fp, b * fp, c];
        let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        if !(len > 0.0) || !len.is_finite() {
            return [0.0; 3];
        }
        // m = n/d; on the surface n·X = d, so (n/d)·X = 1 > 0: −m points towards the camera.
        [-m[0] / len, -m[1] / len, -m[2] / len]
    }

    /// Camera-frame unit normals per pixel (OpenCV axes: x right, y down, z forward), turned towards
    /// the camera (every visible normal has z < 0), `[0, 0, 0]` where empty. Row-major like `depth`.
    /// For the page's normal view: colour = (1 − n) / 2 or similar.
    pub fn normals(&self) -> Vec<[f32; 3]> {
        let mut out = vec![[0.0f32; 3]; self.face.len()];
        let mut last = (NO_FACE, [0.0f32; 3]);
        for (o, &f) in out.iter_mut().zip(&self.face) {
            if f == NO_FACE {
                continue;
            }
            if f != last.0 {
                last = (f, self.facing_normal(f).map(|v| v as f32));
            }
            *o = last.1;
        }
        out
    }

    /// The covered pixels as a [`Mask`] of this render's size.
    pub fn mask(&self) -> Mask {
        let mut m = Mask {
            width: 0,
            height: 0,
            data: Vec::new(),
        };
        self.mask_into(&mut m);
        m
    }

    /// [`Render::mask`] into an existing mask, reusing its buffer.
    pub fn mask_into(&self, mask: &mut Mask) {
        mask.width = self.width;
        mask.height = self.height;
        mask.data.clear();
        mask.data
            .extend(self.face.iter().map(|&f| u8::from(f != NO_FACE)));
    }

    /// The box `[x0, y0, x1, y1)` of covered pixels in image pixels (x1, y1 exclusive, so it is also
    /// the continuous box of the covered pixel squares), or `None` when nothing was drawn.
    pub fn image_bbox(&self) -> Option<[u32; 4]> {
        let [x0, y0, x1, y1] = self.mask().bbox()?;
        let [ox, oy] = self.origin;
        Some([x0 + ox, y0 + oy, x1 + ox, y1 + oy])
    }
}

/// A binary mask: 1 where the object covers the pixel, 0 elsewhere. Row-major, `y · width + x`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// 0 or 1 per pixel.
    pub data: Vec<u8>,
}

impl Mask {
    /// Number of set pixels.
    pub fn area(&self) -> usize {
        self.data.iter().filter(|&&v| v != 0).count()
    }

    /// Whether pixel (x, y) is set (false outside the mask).
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> bool {
        x < self.width
            && y < self.height
            && self
                .data
                .get(y as usize * self.width as usize + x as usize)
                .is_some_and(|&v| v != 0)
    }

    /// The box `[x0, y0, x1, y1)` of set pixels (x1, y1 exclusive), or `None` when empty.
    pub fn bbox(&self) -> Option<[u32; 4]> {
        let w = self.width as usize;
        if w == 0 {
            return None;
        }
        let mut b: Option<[u32; 4]> = None;
        for (y, row) in self.data.chunks(w).enumerate() {
            let (Some(first), Some(last)) = (
                row.iter().position(|&v| v != 0),
                row.iter().rposition(|&v| v != 0),
            ) else {
                continue;
            };
            let (y, first, last) = (y as u32, first as u32, last as u32 + 1);
            b = Some(match b {
                None => [first, y, last, y + 1],
                Some([x0, y0, x1, _]) => [x0.min(first), y0, x1.max(last), y + 1],
            });
        }
        b
    }

    /// Intersection over union with another mask, pixel (x, y) against pixel (x, y) (pixels outside a
    /// mask count as unset). 0 when both are empty.
    pub fn iou(&self, other: &Mask) -> f64 {
        let (w, h) = (self.width.max(other.width), self.height.max(other.height));
        let (mut inter, mut union) = (0usize, 0usize);
        if self.width == other.width && self.height == other.height {
            for (&a, &b) in self.data.iter().zip(&other.data) {
                inter += usize::from(a != 0 && b != 0);
                union += usize::from(a != 0 || b != 0);
            }
        } else {
            for y in 0..h {
                for x in 0..w {
                    let (a, b) = (self.get(x, y), other.get(x, y));
                    inter += usize::from(a && b);
                    union += usize::from(a || b);
                }
            }
        }
        if union == 0 {
            0.0
        } else {
            inter as f64 / union as f64
        }
    }
}

/// The rasterizer, keeping its buffers between calls so that rendering the same mesh at many poses
/// allocates nothing after the first call.
#[derive(Debug, Clone)]
pub struct Renderer {
    cam: Vec<[f64; 3]>,
    proj: Vec<[f64; 2]>,
    out: Render,
}

impl Default for Renderer {
    fn default() -> Self {
        Self::new()
    }
}

/// Renders `mesh` seen by `camera` over the whole image (a one-off [`Renderer`]).
pub fn render(mesh: &Mesh, camera: &Camera) -> Render {
    let mut r = Renderer::new();
    r.render(mesh, camera);
    r.into_render()
}

impl Renderer {
    /// A renderer with empty buffers.
    pub fn new() -> Self {
        Self {
            cam: Vec::new(),
            proj: Vec::new(),
            out: Render::empty(),
        }
    }

    /// The last render (empty before the first call).
    pub fn last(&self) -> &Render {
        &self.out
    }

    /// The last render, taking it out of the renderer.
    pub fn into_render(self) -> Render {
        self.out
    }

    /// Renders `mesh` seen by `camera` over the whole image with the default near plane.
    pub fn render(&mut self, mesh: &Mesh, camera: &Camera) -> &Render {
        self.render_with(mesh, camera, &RenderOptions::default())
    }

    /// Renders `mesh` seen by `camera` with `options` (near plane, region of interest).
    pub fn render_with(
        &mut self,
        mesh: &Mesh,
        camera: &Camera,
        options: &RenderOptions,
    ) -> &Render {
        let near = if options.near_m.is_finite() && options.near_m > 0.0 {
            options.near_m
        } else {
            DEFAULT_NEAR_M
        };
        let k = camera.intrinsics;
        let (iw, ih) = (k.width.min(MAX_SIDE), k.height.min(MAX_SIDE));
        let [x0, y0, x1, y1] = options.roi.unwrap_or([0, 0, iw, ih]);
        let (x1, y1) = (x1.min(iw), y1.min(ih));
        let (x0, y0) = (x0.min(x1), y0.min(y1));
        let (w, h) = (x1 - x0, y1 - y0);

        let out = &mut self.out;
        out.camera = *camera;
        out.origin = [x0, y0];
        out.width = w;
        out.height = h;
        let n = w as usize * h as usize;
        out.depth.clear();
        out.depth.resize(n, 0.0); // holds 1/z until the final pass; 0 = infinitely far
        out.face.clear();
        out.face.resize(n, NO_FACE);
        // Every plane is rewritten (zero for triangles not drawn), so equal inputs give equal renders.
        out.planes.clear();
        out.planes.resize(mesh.triangles().len(), [0.0; 3]);
        if n == 0 {
            return &self.out;
        }

        // 1. Vertices to the camera frame, and projections of those in front of the near plane.
        let r = &camera.pose.rotation;
        let t = &camera.pose.translation;
        let (r00, r01, r02) = (r[(0, 0)], r[(0, 1)], r[(0, 2)]);
        let (r10, r11, r12) = (r[(1, 0)], r[(1, 1)], r[(1, 2)]);
        let (r20, r21, r22) = (r[(2, 0)], r[(2, 1)], r[(2, 2)]);
        let f = k.focal_px;
        let (cx, cy) = (k.width as f64 * 0.5, k.height as f64 * 0.5);
        self.cam.clear();
        self.proj.clear();
        for p in mesh.positions() {
            let xc = r00 * p.x + r01 * p.y + r02 * p.z + t.x;
            let yc = r10 * p.x + r11 * p.y + r12 * p.z + t.y;
            let zc = r20 * p.x + r21 * p.y + r22 * p.z + t.z;
            self.cam.push([xc, yc, zc]);
            // Same formula as Intrinsics::project_unchecked: u = f·x/z + W/2.
            self.proj.push(if zc >= near {
                [f * xc / zc + cx, f * yc / zc + cy]
            } else {
                [0.0; 2]
            });
        }

        let planes = &mut out.planes;
        let mut target = Target {
            depth: &mut out.depth,
            face: &mut out.face,
            rect: [x0 as i64, y0 as i64, x1 as i64, y1 as i64],
            rectf: [x0 as f64, y0 as f64, x1 as f64, y1 as f64],
            guard: [
                -GUARD_PX,
                -GUARD_PX,
                k.width as f64 + GUARD_PX,
                k.height as f64 + GUARD_PX,
            ],
            centre: [cx, cy],
            drawn: [i64::MAX, i64::MAX, i64::MIN, i64::MIN],
            pixels: 0,
        };

        // Back faces of closed shells, when none can be seen from inside: +1 or −1 per shell side.
        let sides: &[i8] = if options.cull_back_faces {
            mesh.shell_sides()
        } else {
            &[]
        };
        let cull = options.cull_back_faces
            && sides.iter().any(|&s| s != 0)
            && self.cam.iter().all(|c| c[2] >= near)
            && outside_looking_in(mesh, &camera.pose);

        // 2–4. Triangles.
        for (ti, tri) in mesh.triangles().iter().enumerate() {
            let [ia, ib, ic] = tri.map(|i| i as usize);
            let (Some(&pa), Some(&pb), Some(&pc)) =
                (self.cam.get(ia), self.cam.get(ib), self.cam.get(ic))
            else {
                continue;
            };
            if cull && turns_away(pa, pb, pc, sides.get(ti).copied().unwrap_or(0)) {
                continue;
            }
            let front = [pa[2] >= near, pb[2] >= near, pc[2] >= near];
            if !(front[0] || front[1] || front[2]) {
                continue;
            }
            let ti32 = ti as u32;
            if front[0] && front[1] && front[2] {
                let s = [self.proj[ia], self.proj[ib], self.proj[ic]];
                if target.outside(&s) {
                    continue;
                }
                let Some(plane) = inverse_depth_plane(pa, pb, pc, f) else {
                    continue;
                };
                if let Some(p) = planes.get_mut(ti) {
                    *p = plane;
                }
                target.draw_polygon(&s, ti32, plane);
            } else {
                // Clip against z = near. Each new vertex is computed from the front vertex towards the
                // back one, so two triangles sharing the edge get the same point.
                let src = [pa, pb, pc];
                let mut poly = [[0.0f64; 2]; 4];
                let mut m = 0;
                for e in 0..3 {
                    let (p, q) = (src[e], src[(e + 1) % 3]);
                    let (pin, qin) = (front[e], front[(e + 1) % 3]);
                    if pin {
                        poly[m] = [f * p[0] / p[2] + cx, f * p[1] / p[2] + cy];
                        m += 1;
                    }
                    if pin != qin {
                        let (a, b) = if pin { (p, q) } else { (q, p) };
                        let s = (near - a[2]) / (b[2] - a[2]);
                        let x = a[0] + s * (b[0] - a[0]);
                        let y = a[1] + s * (b[1] - a[1]);
                        poly[m] = [f * x / near + cx, f * y / near + cy];
                        m += 1;
                    }
                }
                let poly = &poly[..m];
                if target.outside(poly) {
                    continue;
                }
                let Some(plane) = inverse_depth_plane(pa, pb, pc, f) else {
                    continue;
                };
                if let Some(p) = planes.get_mut(ti) {
                    *p = plane;
                }
                target.draw_polygon(poly, ti32, plane);
            }
        }
        let drawn = target.drawn;
        crate::work::add(crate::work::Kernel::Renders, 1);
        crate::work::add(crate::work::Kernel::Pixels, target.pixels);

        // 5. 1/z to z, by the ray–plane intersection at each covered pixel centre.
        let out = &mut self.out;
        let [ox, oy] = out.centred_offset();
        let w = out.width as usize;
        // Only the box of drawn pixel ranges needs the division; the rest is empty.
        let (rw, rh) = (out.width as i64, out.height as i64);
        let [dx0, dy0, dx1, dy1] = [
            (drawn[0] - x0 as i64).clamp(0, rw) as usize,
            (drawn[1] - y0 as i64).clamp(0, rh) as usize,
            (drawn[2].saturating_add(1) - x0 as i64).clamp(0, rw) as usize,
            (drawn[3].saturating_add(1) - y0 as i64).clamp(0, rh) as usize,
        ];
        for (y, (drow, frow)) in out.depth.chunks_mut(w).zip(out.face.chunks(w)).enumerate() {
            if y < dy0 || y >= dy1 || dx0 >= dx1 {
                drow.fill(f32::INFINITY);
                continue;
            }
            let vc = y as f64 + 0.5 - oy;
            drow[..dx0].fill(f32::INFINITY);
            drow[dx1..].fill(f32::INFINITY);
            for (x, (d, &fc)) in drow[dx0..dx1].iter_mut().zip(&frow[dx0..dx1]).enumerate() {
                *d = match out.planes.get(fc as usize) {
                    Some(&[a, b, c]) => {
                        (1.0 / (a * ((x + dx0) as f64 + 0.5 - ox) + b * vc + c)) as f32
                    }
                    None => f32::INFINITY, // NO_FACE
                };
            }
        }
        &self.out
    }
}

/// Whether the camera of `pose` lies outside `mesh`'s box (by a millionth of its size) and the
/// pose is a rotation (to 1e-9), so that a face's winding seen in the camera frame is its winding
/// seen from the camera: what culling back faces needs besides every vertex beyond the near plane.
fn outside_looking_in(mesh: &Mesh, pose: &ModelToCamera) -> bool {
    let r = &pose.rotation;
    let rotation = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max()
        < 1e-9
        && r.determinant() > 0.0;
    if !rotation {
        return false;
    }
    let centre = -(r.transpose() * pose.translation);
    let b = mesh.bounds();
    let margin = 1e-6 * (b.max - b.min).norm();
    (0..3).any(|k| centre[k] < b.min[k] - margin || centre[k] > b.max[k] + margin)
}

/// Whether the triangle (camera-frame corners) of a closed shell's `side` turns its outer face
/// away from the camera at the origin: a back face. Faces seen nearly edge-on (to a relative 1e-9)
/// are kept.
#[inline]
fn turns_away(a: [f64; 3], b: [f64; 3], c: [f64; 3], side: i8) -> bool {
    if side == 0 {
        return false;
    }
    let [a, b, c] = [a, b, c].map(crate::geometry::Vector3::from);
    let n = (b - a).cross(&(c - a));
    // The outer normal along the ray to the face: the camera sees its back.
    f64::from(side) * n.dot(&a) > 1e-9 * n.norm() * a.norm()
}

/// Where fragments go: the buffers and the rectangle they cover.
struct Target<'a> {
    depth: &'a mut [f32],
    face: &'a mut [u32],
    /// Rendered image pixels [x0, y0, x1, y1).
    rect: [i64; 4],
    rectf: [f64; 4],
    /// The guard band in image pixels.
    guard: [f64; 4],
    /// The principal point.
    centre: [f64; 2],
    /// The box [x0, y0, x1, y1] (inclusive, image pixels) of pixels the polygons drawn so far can reach.
    drawn: [i64; 4],
    /// Pixels rasterised so far (each triangle's covered pixels; [`crate::work`]).
    pixels: u64,
}

impl Target<'_> {
    /// True when the polygon's bounding box misses every pixel centre of the rectangle (or holds a
    /// non-finite coordinate).
    #[inline]
    fn outside(&self, poly: &[[f64; 2]]) -> bool {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in poly {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        let [x0, y0, x1, y1] = self.rectf;
        !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite())
            || hi[0] < x0 + 0.5
            || lo[0] > x1 - 0.5
            || hi[1] < y0 + 0.5
            || lo[1] > y1 - 0.5
    }

    /// Draws a convex polygon (3 or 4 vertices, in image pixels) of triangle `t`, clipping it to the
    /// guard band when needed and fanning it into triangles.
    fn draw_polygon(&mut self, poly: &[[f64; 2]], t: u32, plane: [f64; 3]) {
        let [gx0, gy0, gx1, gy1] = self.guard;
        let inside = poly
            .iter()
            .all(|p| p[0] >= gx0 && p[0] <= gx1 && p[1] >= gy0 && p[1] <= gy1);
        let mut buf = [[0.0f64; 2]; 16];
        let pts: &[[f64; 2]] = if inside {
            poly
        } else {
            let m = clip_to_rect(poly, self.guard, &mut buf);
            &buf[..m]
        };
        if pts.len() < 3 {
            return;
        }
        let rect = self.rect;
        let [cx, cy] = self.centre;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in pts {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        // A pixel of slack for the snapping.
        let dr = &mut self.drawn;
        dr[0] = dr[0].min((lo[0] as i64 - 1).max(rect[0]));
        dr[1] = dr[1].min((lo[1] as i64 - 1).max(rect[1]));
        dr[2] = dr[2].max((hi[0] as i64 + 1).min(rect[2] - 1));
        dr[3] = dr[3].max((hi[1] as i64 + 1).min(rect[3] - 1));
        let w = (rect[2] - rect[0]) as usize;
        let (depth, face, pixels) = (&mut *self.depth, &mut *self.face, &mut self.pixels);
        let [a, b, c] = plane;
        for k in 1..pts.len() - 1 {
            scan_spans([pts[0], pts[k], pts[k + 1]], rect, |y, xa, xb| {
                *pixels += (xb - xa + 1) as u64;
                let row = (y - rect[1]) as usize * w;
                let (ia, ib) = (row + (xa - rect[0]) as usize, row + (xb - rect[0]) as usize);
                let (Some(ds), Some(fs)) = (depth.get_mut(ia..=ib), face.get_mut(ia..=ib)) else {
                    return;
                };
                let by = b * (y as f64 + 0.5 - cy);
                for ((dz, fc), x) in ds.iter_mut().zip(fs).zip(xa..) {
                    // The same expression per pixel as the per-pixel scan had (equal renders).
                    let inv = (a * (x as f64 + 0.5 - cx) + by + c) as f32;
                    if inv > *dz {
                        *dz = inv;
                        *fc = t;
                    }
                }
            });
        }
    }
}

/// Sutherland–Hodgman clipping of a convex polygon to the rectangle `[x0, y0, x1, y1]`; returns the
/// number of vertices written to `out`. New vertices are computed from the inside endpoint.
fn clip_to_rect(poly: &[[f64; 2]], r: [f64; 4], out: &mut [[f64; 2]; 16]) -> usize {
    let mut a = [[0.0f64; 2]; 16];
    let mut n = poly.len().min(16);
    a[..n].copy_from_slice(&poly[..n]);
    let mut b = [[0.0f64; 2]; 16];
    // (axis, bound, keep >= bound?)
    for (axis, bound, keep_ge) in [
        (0usize, r[0], true),
        (0, r[2], false),
        (1, r[1], true),
        (1, r[3], false),
    ] {
        let inside = |p: &[f64; 2]| {
            if keep_ge {
                p[axis] >= bound
            } else {
                p[axis] <= bound
            }
        };
        let mut m = 0;
        for i in 0..n {
            let (p, q) = (a[i], a[(i + 1) % n]);
            let (pin, qin) = (inside(&p), inside(&q));
            if pin && m < 16 {
                b[m] = p;
                m += 1;
            }
            if pin != qin && m < 16 {
                let (s, e) = if pin { (p, q) } else { (q, p) };
                let u = (bound - s[axis]) / (e[axis] - s[axis]);
                let mut v = [s[0] + u * (e[0] - s[0]), s[1] + u * (e[1] - s[1])];
                v[axis] = bound;
                b[m] = v;
                m += 1;
            }
        }
        a = b;
        n = m;
        if n < 3 {
            return 0;
        }
    }
    out[..n].copy_from_slice(&a[..n]);
    n
}

/// Visits every image pixel (x, y) inside `rect = [x0, y0, x1, y1)` whose centre (x + 0.5, y + 0.5)
/// the triangle covers under the top-left rule, after snapping the vertices (image pixels, within the
/// guard band) to the 1/256-pixel grid. Either winding; zero-area triangles cover nothing.
#[cfg(test)]
pub(crate) fn scan_triangle(v: [[f64; 2]; 3], rect: [i64; 4], mut visit: impl FnMut(i64, i64)) {
    scan_spans(v, rect, |y, xa, xb| (xa..=xb).for_each(|x| visit(x, y)));
}

/// [`scan_triangle`]'s pixels as row spans: `visit(y, xa, xb)` for each row y with covered pixels
/// xa..=xb (a triangle's pixels in a row are contiguous).
///
/// The span's ends are solved from the three edge functions by exact integer division, so the
/// pixels are those of the per-pixel test `E₀, E₁, E₂ ≥ 0` over the bounding box (the test module
/// checks it), at the cost of the covered pixels instead of the box's: about half of a quad's
/// box, much less for the long thin triangles of CAD meshes. Written by hand (no rasteriser crate
/// gives fixed-point top-left coverage with a per-span callback on wasm32).
pub(crate) fn scan_spans(v: [[f64; 2]; 3], rect: [i64; 4], mut visit: impl FnMut(i64, i64, i64)) {
    // Round half away from zero by truncation (exact for |x| < 2^52; `f64::round` is a libm call on
    // baseline x86-64 and showed up in profiles).
    let round = |x: f64| (x + 0.5f64.copysign(x)) as i64;
    let snap = |p: [f64; 2]| [round(p[0] * SUB as f64), round(p[1] * SUB as f64)];
    let mut q = v.map(snap);
    // E(a, b, p) = (b.x − a.x)(p.y − a.y) − (b.y − a.y)(p.x − a.x): positive inside once the triangle
    // is oriented so that E(q0, q1, q2) > 0 (clockwise on screen, y down).
    let area =
        (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
    if area == 0 {
        return;
    }
    if area < 0 {
        q.swap(1, 2);
    }
    // Pixel range: centres i·SUB + HALF within the snapped bounding box, clamped to the rectangle.
    let minx = q[0][0].min(q[1][0]).min(q[2][0]);
    let maxx = q[0][0].max(q[1][0]).max(q[2][0]);
    let miny = q[0][1].min(q[1][1]).min(q[2][1]);
    let maxy = q[0][1].max(q[1][1]).max(q[2][1]);
    let xs = ceil_div(minx - HALF, SUB).max(rect[0]);
    let xe = (maxx - HALF).div_euclid(SUB).min(rect[2] - 1);
    let ys = ceil_div(miny - HALF, SUB).max(rect[1]);
    let ye = (maxy - HALF).div_euclid(SUB).min(rect[3] - 1);
    if xs > xe || ys > ye {
        return;
    }
    let (px, py) = (xs * SUB + HALF, ys * SUB + HALF);
    let mut row = [0i64; 3];
    let mut step_x = [0i64; 3];
    let mut step_y = [0i64; 3];
    for e in 0..3 {
        let (a, b) = (q[e], q[(e + 1) % 3]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        // Top edge: horizontal with the interior below (dy = 0, dx > 0); left edge: dy < 0.
        let top_left = dy < 0 || (dy == 0 && dx > 0);
        let bias = if top_left { 0 } else { -1 };
        row[e] = dx * (py - a[1]) - dy * (px - a[0]) + bias;
        step_x[e] = -dy * SUB;
        step_y[e] = dx * SUB;
    }
    let width = xe - xs;
    for y in ys..=ye {
        // Pixel xs + k is covered when row[e] + k·step_x[e] ≥ 0 for every edge.
        let (mut k0, mut k1) = (0i64, width);
        for e in 0..3 {
            let (r, s) = (row[e], step_x[e]);
            if s > 0 {
                k0 = k0.max(ceil_div(-r, s));
            } else if s < 0 {
                k1 = k1.min(r.div_euclid(-s));
            } else if r < 0 {
                k1 = -1;
            }
        }
        if k0 <= k1 {
            visit(y, xs + k0, xs + k1);
        }
        row[0] += step_y[0];
        row[1] += step_y[1];
        row[2] += step_y[2];
    }
}

/// The inverse-depth plane `[a, b, c]` of the camera-frame triangle (module docs, step 5), or `None`
/// when it has zero area or its plane passes through the camera centre (seen exactly edge-on, it
/// covers no pixel centre).
#[inline]
fn inverse_depth_plane(pa: [f64; 3], pb: [f64; 3], pc: [f64; 3], f: f64) -> Option<[f64; 3]> {
    let n = cross(sub(pb, pa), sub(pc, pa));
    let d = dot(n, pa);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    Some([n[0] / (f * d), n[1] / (f * d), n[2] / d])
}

#[inline]
fn ceil_div(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    /// Coverage counts of a set of triangles over a 48 × 48 image.
    fn counts(tris: &[[[f64; 2]; 3]]) -> Vec<u32> {
        let mut c = vec![0u32; 48 * 48];
        for t in tris {
            scan_triangle(*t, [0, 0, 48, 48], |x, y| c[(y * 48 + x) as usize] += 1);
        }
        c
    }

    /// Whether the pixel centre is strictly inside the convex polygon by more than `eps` pixels.
    fn deep_inside(poly: &[[f64; 2]], p: [f64; 2], eps: f64) -> bool {
        let n = poly.len();
        let area: f64 = (0..n)
            .map(|i| poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1])
            .sum();
        (0..n).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let e = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            e * area.signum() > eps * len
        })
    }

    /// Skipping the back faces of closed shells leaves the render as it was, up to the pixels where
    /// a back face won only by the snapping: the coverage snaps vertices to 1/256 pixel, the depth
    /// is the exact plane's, so a pixel centre within the snap of a silhouette edge can lie beyond
    /// the edge, where the back face's plane is the nearer one. On every catalog model (each a union
    /// of closed parts) from 24 views each, near and far, whole images and windows: the covered
    /// pixels are the same; where the face differs (that, or a back face of one part lying on a front
    /// face of another that touches it, a tie), its depth is within 1 % of the full render's (all
    /// but two of 89 within 1e-4; those two on curved parts seen at a grazing angle); and such
    /// pixels are at most one in 20 000 covered ones (89 of 5.4 million).
    #[test]
    fn skipping_closed_shells_back_faces_changes_only_silhouette_ties() {
        use crate::geometry::camera::Orbit;
        let mut rng = Pcg32::new(21, 8);
        let (mut all, mut culled) = (Renderer::new(), Renderer::new());
        let (mut pixels, mut differ, mut closed) = (0usize, 0usize, 0usize);
        for model in crate::model::catalog::catalog() {
            let mesh = model.mesh;
            closed += mesh.shell_sides().iter().filter(|&&s| s != 0).count();
            for k in 0..24 {
                let pose = ModelToCamera::look_at(&Orbit {
                    elevation_deg: rng.uniform(-20.0, 80.0),
                    azimuth_deg: rng.uniform(0.0, 360.0),
                    roll_deg: rng.uniform(-15.0, 15.0),
                    distance_m: rng.uniform(1.2, 6.0),
                    target: mesh.bounds().centre(),
                });
                let camera = Camera {
                    intrinsics: Intrinsics::new(rng.uniform(400.0, 1400.0), 320, 240)
                        .expect("valid"),
                    pose,
                };
                let roi = if k % 3 == 0 {
                    Some([40, 30, 250, 200])
                } else {
                    None
                };
                let options = |cull: bool| RenderOptions {
                    roi,
                    ..RenderOptions::default().cull_back_faces(cull)
                };
                let a = all.render_with(&mesh, &camera, &options(false));
                let b = culled.render_with(&mesh, &camera, &options(true));
                for (i, (&fa, &fb)) in a.face.iter().zip(&b.face).enumerate() {
                    assert_eq!(
                        fa == NO_FACE,
                        fb == NO_FACE,
                        "{} view {k} pixel {i}",
                        model.name
                    );
                    if fa == NO_FACE {
                        continue;
                    }
                    pixels += 1;
                    if fa != fb {
                        differ += 1;
                        let (da, db) = (a.depth[i], b.depth[i]);
                        assert!(
                            (db - da).abs() <= 1e-2 * da,
                            "{} view {k}: {da} {db}",
                            model.name
                        );
                    }
                }
            }
        }
        assert!(pixels > 100_000, "only {pixels} covered pixels compared");
        assert!(
            differ * 20_000 <= pixels,
            "{differ} of {pixels} pixels differ"
        );
        assert!(closed > 100, "only {closed} triangles in closed shells");
    }

    /// Where a closed shell may be seen from inside (the camera within the model's box) or the pose
    /// mirrors (a face's winding in the camera frame is the opposite of what the camera sees), no
    /// face is skipped: the render is the full one to the bit.
    #[test]
    fn culling_stands_down_inside_the_box_and_for_mirrored_poses() {
        use crate::geometry::camera::Orbit;
        let mesh = crate::model::catalog::by_name("malm")
            .expect("catalog")
            .mesh;
        assert!(mesh.shell_sides().iter().all(|&s| s != 0));
        let (mut all, mut culled) = (Renderer::new(), Renderer::new());
        let inside = ModelToCamera::look_at(&Orbit {
            elevation_deg: 10.0,
            azimuth_deg: 30.0,
            roll_deg: 0.0,
            distance_m: 0.05,
            target: mesh.bounds().centre(),
        });
        let mut mirrored = ModelToCamera::look_at(&Orbit {
            elevation_deg: 20.0,
            azimuth_deg: 40.0,
            roll_deg: 0.0,
            distance_m: 3.0,
            target: mesh.bounds().centre(),
        });
        mirrored.rotation.row_mut(0).neg_mut();
        for pose in [inside, mirrored] {
            let camera = Camera {
                intrinsics: Intrinsics::new(500.0, 160, 120).expect("valid"),
                pose,
            };
            let a = all.render_with(
                &mesh,
                &camera,
                &RenderOptions::default().cull_back_faces(false),
            );
            let b = culled.render_with(
                &mesh,
                &camera,
                &RenderOptions::default().cull_back_faces(true),
            );
            assert!(a.face.iter().any(|&f| f != NO_FACE));
            assert_eq!(a.face, b.face);
        }
    }

    /// The work counters ([`crate::work`]): a render counts one render and every pixel each of its
    /// triangles covered. A flat mesh facing the camera covers each pixel once, so its count is the
    /// covered pixels; a closed box covers its silhouette twice over (its front and back faces).
    #[test]
    fn a_render_counts_the_pixels_its_triangles_cover() {
        use crate::work::{Kernel, snapshot};
        let camera = Camera {
            intrinsics: Intrinsics::new(500.0, 160, 120).expect("valid"),
            pose: ModelToCamera::look_at(&crate::geometry::camera::Orbit {
                elevation_deg: 20.0,
                azimuth_deg: 30.0,
                roll_deg: 0.0,
                distance_m: 3.0,
                target: nalgebra::Point3::origin(),
            }),
        };
        let square = Mesh::new(
            vec![
                [-0.5, -0.5, 0.0],
                [0.5, -0.5, 0.0],
                [0.5, 0.5, 0.0],
                [-0.5, 0.5, 0.0],
            ]
            .into_iter()
            .map(|[x, y, z]| nalgebra::Point3::new(x, y, z))
            .collect(),
            vec![[0, 1, 2], [0, 2, 3]],
            vec![],
            vec![],
        )
        .expect("valid square");
        let lack = crate::model::catalog::by_name("lack")
            .expect("catalog")
            .mesh;
        let mut renderer = Renderer::new();
        for (mesh, layers) in [(&square, 1.0..1.0001), (&lack, 1.5..3.0)] {
            let before = snapshot();
            let covered = renderer
                .render_with(mesh, &camera, &RenderOptions::default())
                .face
                .iter()
                .filter(|&&f| f != u32::MAX)
                .count() as f64;
            let d = snapshot() - before;
            assert_eq!(d.get(Kernel::Renders), 1);
            assert!(covered > 100.0, "{covered} pixels covered");
            let per = d.get(Kernel::Pixels) as f64 / covered;
            assert!(layers.contains(&per), "{per} rasterised per covered pixel");
        }
    }

    #[test]
    fn shared_edges_cover_every_pixel_exactly_once() {
        let mut rng = Pcg32::new(11, 5);
        // Coordinates on the half-pixel grid put pixel centres exactly on edges and vertices often.
        let grid = |r: &mut Pcg32| (r.uniform(-4.0, 52.0) * 2.0).round() / 2.0;
        for _ in 0..2000 {
            // A random quad (any shape, convex or not) split along one diagonal, and a random triangle
            // split at a point on one of its edges: two triangles sharing an edge.
            let p: Vec<[f64; 2]> = (0..4).map(|_| [grid(&mut rng), grid(&mut rng)]).collect();
            let t1 = [p[0], p[1], p[2]];
            let t2 = [p[0], p[2], p[3]];
            let c = counts(&[t1, t2]);
            let c1 = counts(&[t1]);
            for i in 0..48 * 48 {
                // Every pixel centre strictly inside a triangle is covered by it, once.
                let (x, y) = ((i % 48) as f64 + 0.5, (i / 48) as f64 + 0.5);
                if deep_inside(&t1, [x, y], 1e-9) {
                    assert_eq!(c1[i], 1, "gap at ({x}, {y}) in {t1:?}");
                }
            }
            // Convex quads: the union is covered exactly once, and equals the quad split along the
            // other diagonal.
            let convex = {
                let q = [p[0], p[1], p[2], p[3]];
                let s: Vec<f64> = (0..4)
                    .map(|i| {
                        let (a, b, c) = (q[i], q[(i + 1) % 4], q[(i + 2) % 4]);
                        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
                    })
                    .collect();
                s.iter().all(|&v| v > 0.0) || s.iter().all(|&v| v < 0.0)
            };
            if convex {
                let other = counts(&[[p[0], p[1], p[3]], [p[1], p[2], p[3]]]);
                assert!(c.iter().all(|&v| v <= 1));
                assert_eq!(c, other, "the two splits of {p:?} cover different pixels");
                let q = [p[0], p[1], p[2], p[3]];
                for i in 0..48 * 48 {
                    let (x, y) = ((i % 48) as f64 + 0.5, (i / 48) as f64 + 0.5);
                    if deep_inside(&q, [x, y], 1e-9) {
                        assert_eq!(c[i], 1, "gap at ({x}, {y}) in {q:?}");
                    }
                }
            }
            // A triangle split at a grid point on its edge p0–p1 (exactly on it: the midpoint).
            let m = [(p[0][0] + p[1][0]) * 0.5, (p[0][1] + p[1][1]) * 0.5];
            let whole = counts(&[[p[0], p[1], p[2]]]);
            let split = counts(&[[p[0], m, p[2]], [m, p[1], p[2]]]);
            assert_eq!(
                whole, split,
                "splitting {p:?} at {m:?} changed the coverage"
            );
        }
    }

    /// The per-pixel test the spans replace: every pixel of the snapped bounding box whose three
    /// edge functions are non-negative.
    fn scan_per_pixel(v: [[f64; 2]; 3], rect: [i64; 4], mut visit: impl FnMut(i64, i64)) {
        let round = |x: f64| (x + 0.5f64.copysign(x)) as i64;
        let mut q = v.map(|p| [round(p[0] * SUB as f64), round(p[1] * SUB as f64)]);
        let area =
            (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
        if area == 0 {
            return;
        }
        if area < 0 {
            q.swap(1, 2);
        }
        let lo = |i: usize| q[0][i].min(q[1][i]).min(q[2][i]);
        let hi = |i: usize| q[0][i].max(q[1][i]).max(q[2][i]);
        let xs = ceil_div(lo(0) - HALF, SUB).max(rect[0]);
        let xe = (hi(0) - HALF).div_euclid(SUB).min(rect[2] - 1);
        let ys = ceil_div(lo(1) - HALF, SUB).max(rect[1]);
        let ye = (hi(1) - HALF).div_euclid(SUB).min(rect[3] - 1);
        for y in ys..=ye {
            for x in xs..=xe {
                let (px, py) = (x * SUB + HALF, y * SUB + HALF);
                let inside = (0..3).all(|e| {
                    let (a, b) = (q[e], q[(e + 1) % 3]);
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    let bias = if dy < 0 || (dy == 0 && dx > 0) { 0 } else { -1 };
                    dx * (py - a[1]) - dy * (px - a[0]) + bias >= 0
                });
                if inside {
                    visit(x, y);
                }
            }
        }
    }

    #[test]
    fn spans_cover_the_pixels_of_the_per_pixel_test() {
        let mut rng = Pcg32::new(29, 3);
        let mut total = 0;
        for round in 0..4000 {
            // Half the triangles on the half-pixel grid (centres on edges), half anywhere; some
            // thin slivers, some far outside the 48 × 48 rectangle.
            let scale = if round % 5 == 0 { 400.0 } else { 60.0 };
            let pt = |r: &mut Pcg32| {
                let v = r.uniform(-scale, scale) + 24.0;
                if round % 2 == 0 {
                    (v * 2.0).round() / 2.0
                } else {
                    v
                }
            };
            let mut t = [
                [pt(&mut rng), pt(&mut rng)],
                [pt(&mut rng), pt(&mut rng)],
                [0.0; 2],
            ];
            t[2] = if round % 3 == 0 {
                // A sliver: the third vertex near the segment of the first two.
                let u = rng.uniform(0.0, 1.0);
                [
                    t[0][0] + u * (t[1][0] - t[0][0]) + rng.uniform(-0.7, 0.7),
                    t[0][1] + u * (t[1][1] - t[0][1]) + rng.uniform(-0.7, 0.7),
                ]
            } else {
                [pt(&mut rng), pt(&mut rng)]
            };
            let rect = [3, 5, 45, 40];
            let (mut a, mut b) = (Vec::new(), Vec::new());
            scan_triangle(t, rect, |x, y| a.push((x, y)));
            scan_per_pixel(t, rect, |x, y| b.push((x, y)));
            assert_eq!(a, b, "{t:?}");
            total += a.len();
        }
        assert!(
            total > 100_000,
            "the triangles covered too little to test: {total}"
        );
    }

    #[test]
    fn the_top_left_rule_on_a_unit_square() {
        // The square [1, 3] × [1, 3] has pixel centres 1.5 and 2.5 strictly inside: 4 pixels. The square
        // [0.5, 2.5]²'s edges pass through pixel centres: the top and left edges keep theirs, the
        // bottom and right ones do not, so it covers centres {0.5, 1.5}² = 4 pixels too.
        for (lo, hi) in [(1.0, 3.0), (0.5, 2.5)] {
            let q = [[lo, lo], [hi, lo], [hi, hi], [lo, hi]];
            let c = counts(&[[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
            let covered: Vec<usize> = (0..48 * 48).filter(|&i| c[i] > 0).collect();
            let first = lo.floor() as usize;
            assert_eq!(
                covered,
                vec![
                    first * 48 + first,
                    first * 48 + first + 1,
                    (first + 1) * 48 + first,
                    (first + 1) * 48 + first + 1
                ],
                "{lo}..{hi}"
            );
            assert!(c.iter().all(|&v| v <= 1));
        }
    }

    #[test]
    fn guard_band_clipping_keeps_the_inside() {
        // A huge triangle whose vertices are far outside the guard band covers the whole image.
        let t = [[-1e9, -1e9], [1e9, -1e9], [0.0, 1e9]];
        let mut out = [[0.0; 2]; 16];
        let n = clip_to_rect(
            &t,
            [-GUARD_PX, -GUARD_PX, 48.0 + GUARD_PX, 48.0 + GUARD_PX],
            &mut out,
        );
        assert!(n >= 3);
        let mut c = vec![0u32; 48 * 48];
        for k in 1..n - 1 {
            scan_triangle([out[0], out[k], out[k + 1]], [0, 0, 48, 48], |x, y| {
                c[(y * 48 + x) as usize] += 1
            });
        }
        assert!(c.iter().all(|&v| v == 1));
    }
}
