//! The CPU rasterizer: depth, mask, face and part ids, camera-frame normals, edge maps and outline
//! segments of a [`Mesh`](crate::Mesh) seen by a [`Camera`](crate::Camera).
//!
//! Every candidate pose of a detection is rendered and compared with the photograph, so the
//! rasterizer is single-threaded, reuses its buffers ([`Renderer`]) and is bit-identical natively and
//! in wasm32 (f64/i64 arithmetic only, no transcendental functions in the per-pixel path, no FMA).
//! Conventions are those of [`crate::geometry::camera`]: pixel centres at (k + 0.5), principal point
//! at the image centre, OpenCV camera axes.
//!
//! - [`raster`]: scan conversion with a z-buffer, the top-left fill rule, near-plane clipping
//!   → [`Render`] (depth, face ids), [`Mask`].
//! - [`edges`]: the edge map of a render: silhouette, creases, depth discontinuities → [`RenderedEdges`].
//! - [`shaded`]: a headlight-shaded RGBA picture of a render (the labelling tool's model view) and
//!   the colour-coded normal map (the paper's Fig. 9, middle).
//! - [`novel`]: the model turned about its vertical axis with the photo projected onto it as
//!   texture (the paper's Fig. 9, right).
//! - [`outline`]: the visible projected crease and silhouette segments of a mesh's edges
//!   ([`crate::model::edges::MeshEdges`]) for drawing outlines as vector lines ([`outline_segments`]).
//! - [`stand_in`]: a simplified mesh for a heavy model, checked to render like it.

pub mod draw;
pub mod edges;
pub mod fingerprint;
pub mod novel;
pub mod outline;
pub mod raster;
pub mod shaded;
pub mod stand_in;

pub use draw::{draw_outline, draw_segments};
pub use edges::{EdgeOptions, RenderedEdges};
pub use fingerprint::fingerprint;
pub use novel::{NovelPicture, NovelView, turned_about_vertical};
pub use outline::{OUTLINE_CREASE_DEG, OutlineKind, Segment2, outline_segments};
pub use raster::{Mask, NO_FACE, Render, RenderOptions, Renderer, render};
pub use shaded::{normals_rgba, shaded_rgba};
