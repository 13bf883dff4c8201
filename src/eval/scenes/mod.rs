//! Synthetic scenes with known ground truth: a model rendered at a random pose over a real
//! photograph, so the project can measure itself (Eq. 9, AP) where no labelled data set exists.
//!
//! What varies, so that passing these scenes means something on photographs:
//! - the background: a random crop of a real photograph (scaled, flipped, colour-jittered) with
//!   procedural clutter (shapes filled with colour or other photo patches) over it;
//! - the object: a finish per scene (light or dark wood, white or black laminate, birch veneer with
//!   procedural grain, paint), metal on some legs, per-part tints; one or two lights plus ambient; a
//!   soft contact shadow on the floor; anti-aliased edges (rendered at 2× and averaged);
//! - the camera: elevation 5–45°, any azimuth, roll within ±4°, focal length 500–1200 px at 640 × 480,
//!   the object wholly inside the frame with a projected height of 100–400 px;
//! - a third of the scenes get an occluder (a box, another model, or a photo patch) hiding 10–60 % of
//!   the object; random blur, noise and JPEG compression.
//!
//! Each scene is a pure function of (seed, index): the same whether made alone or in a batch.
//!
//! Length: the generator's one- and several-object forms share the sampling of poses, occluders and
//! degradations, so they stay in one file.

pub mod fixture;
pub mod raster;
pub mod shade;

use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
use crate::geometry::{Point2, Point3, Vector3, exp_so3};
use crate::model::mesh::Mesh;
use crate::render::{Render, render};
use crate::rng::Pcg32;
use raster::{RgbF, box_blur_gray};
use shade::{Finish, Lighting, Material};

/// What a scene generator may be asked that it cannot do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// No models were given.
    #[error("no models to put in the scenes")]
    NoModels,
    /// No background photographs were given.
    #[error("no background photographs (run scripts/fetch_photos.sh, or pass --backgrounds DIR)")]
    NoBackgrounds,
    /// The camera could not be placed with the object inside the frame.
    #[error("could not place the camera so that model {0} fits in the frame")]
    CannotFrame(String),
}

/// Ranges the generator draws from. `Default` is the project's benchmark setting.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    /// Output width in pixels. Default: 640.
    pub width: u32,
    /// Output height in pixels. Default: 480.
    pub height: u32,
    /// Supersampling factor for anti-aliasing. Default: 2.
    pub supersample: u32,
    /// Focal length range in pixels. Default: 500–1200.
    pub focal_px: (f64, f64),
    /// Camera elevation above the floor in degrees. Default: 5–45.
    pub elevation_deg: (f64, f64),
    /// Largest roll in degrees. Default: 4.
    pub max_roll_deg: f64,
    /// Projected object height in pixels. Default: 100–400.
    pub height_px: (f64, f64),
    /// Share of scenes with an occluder. Default: 1/3.
    pub occluded_share: f64,
    /// Hidden fraction of the object in occluded scenes. Default: 0.1–0.6.
    pub hidden: (f64, f64),
    /// Whether to apply blur, noise and JPEG at random. Default: true.
    pub degrade: bool,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            supersample: 2,
            focal_px: (500.0, 1200.0),
            elevation_deg: (5.0, 45.0),
            max_roll_deg: 4.0,
            height_px: (100.0, 400.0),
            occluded_share: 1.0 / 3.0,
            hidden: (0.1, 0.6),
            degrade: true,
        }
    }
}

/// A model the generator may place.
#[derive(Debug, Clone, Copy)]
pub struct SceneModel<'a> {
    /// File name as the ground truth names it (e.g. `lack.glb`).
    pub name: &'a str,
    /// The mesh.
    pub mesh: &'a Mesh,
}

/// The placed object and its ground truth (docs/METHOD.md's contract).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Model file name.
    pub model: String,
    /// The true pose.
    pub pose: ModelToCamera,
    /// The true focal length in pixels.
    pub focal_px: f64,
    /// Box of the visible pixels, [x0, y0, x1, y1] in pixel-edge coordinates.
    pub bbox: [f64; 4],
    /// Visible pixels over all object pixels.
    pub visible_fraction: f64,
}

/// How a scene was made (for the summary and for slicing results).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SceneNotes {
    /// Background photo index.
    pub background: usize,
    /// The object's finish.
    pub finish: String,
    /// Number of lights.
    pub lights: usize,
    /// Occluder kind, if any.
    pub occluder: Option<String>,
    /// Gaussian blur sigma applied (px), 0 if none.
    pub blur_px: f32,
    /// Noise sigma in 8-bit levels, 0 if none.
    pub noise: f32,
    /// JPEG quality applied, if any.
    pub jpeg_quality: Option<u8>,
}

/// A generated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The picture.
    pub image: image::RgbImage,
    /// The object and its ground truth.
    pub object: SceneObject,
    /// Every pixel the object covers (1) at the true pose, occluders ignored.
    pub full_mask: Vec<u8>,
    /// The object's pixels not hidden by an occluder.
    pub visible_mask: Vec<u8>,
    /// How it was made.
    pub notes: SceneNotes,
}

/// The camera's degradations of a rendered scene when `degrade` holds (a blur, sensor noise, a
/// JPEG round trip, each by chance), noted in `notes`; the pixels as 8-bit RGB.
fn degraded(
    mut img: RgbF,
    degrade: bool,
    notes: &mut SceneNotes,
    rng: &mut Pcg32,
) -> image::RgbImage {
    if degrade {
        if rng.chance(0.4) {
            notes.blur_px = rng.uniform(0.3, 1.2) as f32;
            img = img.blur(notes.blur_px);
        }
        if rng.chance(0.6) {
            notes.noise = rng.uniform(1.0, 7.0) as f32;
            img.add_noise(notes.noise / 255.0, rng);
        }
    }
    let mut image = img.to_rgb8();
    if degrade && rng.chance(0.6) {
        let q = 40 + rng.below(56) as u8;
        notes.jpeg_quality = Some(q);
        image = jpeg_round_trip(&image, q);
    }
    image
}

/// Makes scene `index` of the batch `seed`: a pure function of its arguments.
pub fn generate(
    models: &[SceneModel<'_>],
    backgrounds: &[image::RgbImage],
    config: &SceneConfig,
    seed: u64,
    index: u64,
) -> Result<Scene, SceneError> {
    if models.is_empty() {
        return Err(SceneError::NoModels);
    }
    if backgrounds.is_empty() {
        return Err(SceneError::NoBackgrounds);
    }
    let mut rng = Pcg32::new(seed, index.wrapping_mul(2).wrapping_add(1));
    let model = models[rng.below(models.len() as u32) as usize];
    let (w, h, s) = (config.width, config.height, config.supersample.max(1));
    let camera = place_camera(model, config, &mut rng)?;
    let big = Camera {
        intrinsics: Intrinsics {
            focal_px: camera.intrinsics.focal_px * s as f64,
            width: w * s,
            height: h * s,
        },
        pose: camera.pose,
    };

    // Background: photo crop and clutter, at the supersampled size.
    let bg_index = rng.below(backgrounds.len() as u32) as usize;
    let mut canvas = photo_crop(
        &backgrounds[bg_index],
        (w * s) as usize,
        (h * s) as usize,
        &mut rng,
    );
    add_clutter(&mut canvas, backgrounds, &mut rng);

    // Contact shadow: the model flattened onto the floor, blurred, darkening the background.
    contact_shadow(
        &mut canvas,
        model.mesh,
        &big,
        camera.intrinsics.focal_px,
        &mut rng,
    );

    // The object.
    let object_render = render(model.mesh, &big);
    let up_cam = camera.pose.apply_vector(&Vector3::y());
    let lighting = Lighting::random(&up_cam, &mut rng);
    let (finish, materials) = part_materials(model.mesh, &mut rng);
    paint_mesh(
        &mut canvas,
        &object_render,
        model.mesh,
        &big,
        &materials,
        &lighting,
    );

    // Occluder.
    let occluder = if rng.chance(config.occluded_share) {
        place_occluder(models, model, backgrounds, &camera, s, config, &mut rng)
    } else {
        None
    };
    if let Some(o) = &occluder {
        o.paint(&mut canvas, s as usize);
    }

    // Ground-truth masks at the output resolution.
    let full_render = render(model.mesh, &camera);
    let full_mask: Vec<u8> = full_render
        .face
        .iter()
        .map(|&f| u8::from(f != u32::MAX))
        .collect();
    let mut visible_mask = full_mask.clone();
    if let Some(o) = &occluder {
        let cover = o.coverage(w as usize, h as usize, 1);
        for (v, c) in visible_mask.iter_mut().zip(&cover) {
            if *c {
                *v = 0;
            }
        }
    }

    // Anti-alias and degrade.
    let img = canvas.downsample(s as usize);
    let mut notes = SceneNotes {
        background: bg_index,
        finish: format!("{finish:?}"),
        lights: lighting.lights.len(),
        occluder: occluder.as_ref().map(|o| o.kind().to_owned()),
        blur_px: 0.0,
        noise: 0.0,
        jpeg_quality: None,
    };
    let image = degraded(img, config.degrade, &mut notes, &mut rng);

    let full = full_mask.iter().filter(|&&v| v != 0).count();
    let visible = visible_mask.iter().filter(|&&v| v != 0).count();
    let object = SceneObject {
        model: model.name.to_owned(),
        pose: camera.pose,
        focal_px: camera.intrinsics.focal_px,
        bbox: mask_bbox(&visible_mask, w as usize).unwrap_or([0.0; 4]),
        visible_fraction: if full > 0 {
            visible as f64 / full as f64
        } else {
            0.0
        },
    };
    Ok(Scene {
        image,
        object,
        full_mask,
        visible_mask,
        notes,
    })
}

/// A generated scene of several objects (see [`generate_group`]).
#[derive(Debug, Clone)]
pub struct GroupScene {
    /// The picture.
    pub image: image::RgbImage,
    /// The objects and their ground truth, in the order they were placed.
    pub objects: Vec<SceneObject>,
    /// Every pixel an object covers (1) at its true pose: the union of the objects' masks (they
    /// do not overlap, and there is no occluder, so this is also what is visible).
    pub mask: Vec<u8>,
    /// How it was made (`occluder` is always `None`).
    pub notes: SceneNotes,
}

/// The closest two objects' boxes of a [`generate_group`] scene may come, in pixels.
const GROUP_GAP_PX: f64 = 8.0;

/// Makes scene `index` of the batch `seed` with `count` objects standing apart on one floor, seen
/// by one camera (a pure function of its arguments): `count` models drawn without repetition (with
/// repetition once every model is used), the first framed as [`generate`] frames its object but with
/// its projected height range divided by `count` so that the others fit beside it, and each further
/// one turned about the vertical at random and moved along the floor (in the first's model frame:
/// same floor, same up) until its projected box lies wholly in the frame and at least 8 px from every
/// other's. The boxes being apart, no object hides another and the ground truth of each is exact; no
/// occluder is added. The look (background, clutter, lights, finishes, degradation) is drawn as in
/// [`generate`], one lighting for the room and a finish per object.
pub fn generate_group(
    models: &[SceneModel<'_>],
    backgrounds: &[image::RgbImage],
    config: &SceneConfig,
    seed: u64,
    index: u64,
    count: usize,
) -> Result<GroupScene, SceneError> {
    if models.is_empty() || count == 0 {
        return Err(SceneError::NoModels);
    }
    if backgrounds.is_empty() {
        return Err(SceneError::NoBackgrounds);
    }
    // A stream of its own: scene i of a group batch is not scene i of a one-object batch.
    let mut rng = Pcg32::new(
        seed ^ 0x6a09_e667_f3bc_c909,
        index.wrapping_mul(2).wrapping_add(1),
    );
    let mut order: Vec<usize> = (0..models.len()).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, rng.below(i as u32 + 1) as usize);
    }
    let chosen: Vec<SceneModel<'_>> = (0..count).map(|k| models[order[k % order.len()]]).collect();
    let (w, h, s) = (config.width, config.height, config.supersample.max(1));
    let small = SceneConfig {
        height_px: (
            config.height_px.0.min(config.height_px.1 / count as f64),
            config.height_px.1 / count as f64,
        ),
        ..config.clone()
    };
    let mut cameras = None;
    for _ in 0..20 {
        let first = place_camera(chosen[0], &small, &mut rng)?;
        if let Some(all) = place_beside(&chosen, &first, &mut rng) {
            cameras = Some(all);
            break;
        }
    }
    let cameras = cameras.ok_or_else(|| {
        SceneError::CannotFrame(
            chosen
                .iter()
                .map(|m| m.name)
                .collect::<Vec<_>>()
                .join(" + "),
        )
    })?;
    let big = |c: &Camera| scaled_camera(c, s);

    let bg_index = rng.below(backgrounds.len() as u32) as usize;
    let mut canvas = photo_crop(
        &backgrounds[bg_index],
        (w * s) as usize,
        (h * s) as usize,
        &mut rng,
    );
    add_clutter(&mut canvas, backgrounds, &mut rng);
    for (m, c) in chosen.iter().zip(&cameras) {
        contact_shadow(
            &mut canvas,
            m.mesh,
            &big(c),
            c.intrinsics.focal_px,
            &mut rng,
        );
    }
    let up_cam = cameras[0].pose.apply_vector(&Vector3::y());
    let lighting = Lighting::random(&up_cam, &mut rng);
    let mut finishes = Vec::new();
    for (m, c) in chosen.iter().zip(&cameras) {
        let cam = big(c);
        let (finish, materials) = part_materials(m.mesh, &mut rng);
        paint_mesh(
            &mut canvas,
            &render(m.mesh, &cam),
            m.mesh,
            &cam,
            &materials,
            &lighting,
        );
        finishes.push(format!("{finish:?}"));
    }

    let mut mask = vec![0u8; (w * h) as usize];
    let mut objects = Vec::with_capacity(count);
    for (m, c) in chosen.iter().zip(&cameras) {
        let own: Vec<u8> = render(m.mesh, c)
            .face
            .iter()
            .map(|&f| u8::from(f != u32::MAX))
            .collect();
        for (u, v) in mask.iter_mut().zip(&own) {
            *u |= *v;
        }
        objects.push(SceneObject {
            model: m.name.to_owned(),
            pose: c.pose,
            focal_px: c.intrinsics.focal_px,
            bbox: mask_bbox(&own, w as usize).unwrap_or([0.0; 4]),
            visible_fraction: 1.0,
        });
    }

    let img = canvas.downsample(s as usize);
    let mut notes = SceneNotes {
        background: bg_index,
        finish: finishes.join(", "),
        lights: lighting.lights.len(),
        occluder: None,
        blur_px: 0.0,
        noise: 0.0,
        jpeg_quality: None,
    };
    let image = degraded(img, config.degrade, &mut notes, &mut rng);
    Ok(GroupScene {
        image,
        objects,
        mask,
        notes,
    })
}

/// The cameras of `models` (the first's is `first`): each further model turned about the vertical
/// and moved along the first's floor until its projected box is in the frame and apart from the
/// others' (see [`generate_group`]); `None` when one does not fit in 200 tries.
fn place_beside(models: &[SceneModel<'_>], first: &Camera, rng: &mut Pcg32) -> Option<Vec<Camera>> {
    let k = first.intrinsics;
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    let margin = 4.0;
    let project_box = |m: &SceneModel<'_>, c: &Camera| {
        box_of(m.mesh.bounds().corners().iter().map(|p| c.project(p)))
    };
    let r = first.pose.rotation;
    // The camera's right and forward along the first model's floor (its x–z plane).
    let along = |row: usize| {
        let v = Vector3::new(r[(row, 0)], 0.0, r[(row, 2)]);
        (v.norm() > 1e-9).then(|| v.normalize())
    };
    let (right, forward) = (along(0)?, along(2)?);
    let extent = models
        .iter()
        .map(|m| {
            let s = m.mesh.bounds().size();
            s.x.hypot(s.z)
        })
        .fold(0.0, f64::max);
    let mut cameras = vec![*first];
    let mut boxes = vec![project_box(&models[0], first)?];
    for m in &models[1..] {
        let mut placed = None;
        for _ in 0..200 {
            let side = if rng.chance(0.5) { 1.0 } else { -1.0 };
            let d = right * (side * rng.uniform(0.6, 2.5) * extent)
                + forward * (rng.uniform(-0.5, 0.5) * extent);
            let turn = exp_so3(&Vector3::new(0.0, rng.uniform(-3.1, 3.1), 0.0));
            let camera = Camera {
                intrinsics: k,
                pose: ModelToCamera {
                    rotation: r * turn,
                    translation: r * d + first.pose.translation,
                },
            };
            let Some(b) = project_box(m, &camera) else {
                continue;
            };
            let inside =
                b[0] >= margin && b[1] >= margin && b[2] <= w - margin && b[3] <= h - margin;
            let apart = boxes.iter().all(|o| {
                b[0] > o[2] + GROUP_GAP_PX
                    || o[0] > b[2] + GROUP_GAP_PX
                    || b[1] > o[3] + GROUP_GAP_PX
                    || o[1] > b[3] + GROUP_GAP_PX
            });
            if inside && apart {
                placed = Some((camera, b));
                break;
            }
        }
        let (camera, b) = placed?;
        cameras.push(camera);
        boxes.push(b);
    }
    Some(cameras)
}

/// The box [x0, y0, x1, y1] (pixel edges) of the set pixels of a mask.
pub fn mask_bbox(mask: &[u8], width: usize) -> Option<[f64; 4]> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, _) in mask.iter().enumerate().filter(|(_, v)| **v != 0) {
        let (x, y) = (i % width, i / width);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x + 1);
        y1 = y1.max(y + 1);
    }
    (x0 != usize::MAX).then_some([x0 as f64, y0 as f64, x1 as f64, y1 as f64])
}

/// Draws a camera that frames the model as the config asks.
fn place_camera(
    model: SceneModel<'_>,
    c: &SceneConfig,
    rng: &mut Pcg32,
) -> Result<Camera, SceneError> {
    let b = model.mesh.bounds();
    let target = b.centre();
    let corners = b.corners();
    let margin = 4.0;
    for attempt in 0..40 {
        let focal = rng.uniform(c.focal_px.0, c.focal_px.1);
        let k = Intrinsics {
            focal_px: focal,
            width: c.width,
            height: c.height,
        };
        let mut orbit = Orbit {
            elevation_deg: rng.uniform(c.elevation_deg.0, c.elevation_deg.1),
            azimuth_deg: rng.uniform(0.0, 360.0),
            roll_deg: rng.uniform(-c.max_roll_deg, c.max_roll_deg),
            distance_m: 1.0,
            target,
        };
        // Later attempts ask for smaller objects, so that a big model at a long focal length fits.
        let shrink = 1.0 - attempt as f64 / 45.0;
        let want_h = rng
            .uniform(c.height_px.0, c.height_px.1 * shrink)
            .max(c.height_px.0);
        let extent = |orbit: &Orbit| -> Option<[f64; 4]> {
            let cam = Camera {
                intrinsics: k,
                pose: ModelToCamera::look_at(orbit),
            };
            box_of(corners.iter().map(|p| cam.project(p)))
        };
        let size = model.mesh.bounds().size().norm();
        orbit.distance_m = focal * size / want_h;
        for _ in 0..4 {
            let Some(e) = extent(&orbit) else { break };
            orbit.distance_m *= (e[3] - e[1]) / want_h;
            orbit.distance_m = orbit.distance_m.max(size * 0.6);
        }
        let pose = ModelToCamera::look_at(&orbit);
        let Some(e) = extent(&orbit) else { continue };
        let (bw, bh) = (e[2] - e[0], e[3] - e[1]);
        let (w, h) = (c.width as f64, c.height as f64);
        if bw + 2.0 * margin > w || bh + 2.0 * margin > h {
            continue;
        }
        // Move the object to a random place in the frame, then check it is wholly inside.
        let centre = k.principal();
        let (lo_x, hi_x) = (margin + (centre.x - e[0]), w - margin - (e[2] - centre.x));
        let (lo_y, hi_y) = (margin + (centre.y - e[1]), h - margin - (e[3] - centre.y));
        let pixel = Point2::new(
            rng.uniform(lo_x, hi_x.max(lo_x + 1e-9)),
            rng.uniform(lo_y, hi_y.max(lo_y + 1e-9)),
        );
        let moved = pose.shifted_to_pixel(&k, &target, &pixel);
        let cam = Camera {
            intrinsics: k,
            pose: moved,
        };
        if let Some(e) = box_of(corners.iter().map(|p| cam.project(p))) {
            if e[0] >= 1.0 && e[1] >= 1.0 && e[2] <= w - 1.0 && e[3] <= h - 1.0 {
                return Ok(cam);
            }
        }
    }
    Err(SceneError::CannotFrame(model.name.to_owned()))
}

fn box_of(points: impl Iterator<Item = Option<Point2>>) -> Option<[f64; 4]> {
    let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for p in points {
        let p = p?;
        b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
    }
    Some(b)
}

/// A random crop of a photo, scaled to `w × h`, maybe mirrored, colour-jittered.
fn photo_crop(photo: &image::RgbImage, w: usize, h: usize, rng: &mut Pcg32) -> RgbF {
    let src = RgbF::from_rgb8(photo);
    let (pw, ph) = (src.width as f64, src.height as f64);
    let aspect = w as f64 / h as f64;
    let (max_w, max_h) = if pw / ph > aspect {
        (ph * aspect, ph)
    } else {
        (pw, pw / aspect)
    };
    let frac = rng.uniform(0.45, 1.0);
    let (cw, ch) = (max_w * frac, max_h * frac);
    let (x0, y0) = (
        rng.uniform(0.0, pw - cw + 1e-9),
        rng.uniform(0.0, ph - ch + 1e-9),
    );
    let mirror = rng.chance(0.5);
    let gain = [
        rng.uniform(0.8, 1.2),
        rng.uniform(0.8, 1.2),
        rng.uniform(0.8, 1.2),
    ]
    .map(|g| g as f32);
    let lift = rng.uniform(-0.08, 0.08) as f32;
    let mut out = RgbF::filled(w, h, [0.0; 3]);
    for y in 0..h {
        for x in 0..w {
            let fx = (x as f64 + 0.5) / w as f64;
            let fx = if mirror { 1.0 - fx } else { fx };
            let sx = x0 + fx * cw;
            let sy = y0 + (y as f64 + 0.5) / h as f64 * ch;
            let p = src.sample(sx as f32, sy as f32);
            out.data[y * w + x] = std::array::from_fn(|k| p[k] * gain[k] + lift);
        }
    }
    out
}

/// Procedural clutter: a few rectangles and bars, flat-coloured or filled with another photo.
fn add_clutter(canvas: &mut RgbF, photos: &[image::RgbImage], rng: &mut Pcg32) {
    let (w, h) = (canvas.width as f64, canvas.height as f64);
    let n = rng.below(7);
    for _ in 0..n {
        let (cx, cy) = (rng.uniform(0.0, w), rng.uniform(0.0, h));
        let (hw, hh) = if rng.chance(0.3) {
            (rng.uniform(0.1, 0.5) * w, rng.uniform(0.003, 0.015) * h) // a bar
        } else {
            (rng.uniform(0.03, 0.2) * w, rng.uniform(0.03, 0.2) * h)
        };
        let angle = rng.uniform(-0.6, 0.6);
        let (ca, sa) = (
            crate::geometry::det::cos(angle),
            crate::geometry::det::sin(angle),
        );
        let alpha = rng.uniform(0.4, 1.0) as f32;
        let colour = [
            rng.next_f64() as f32,
            rng.next_f64() as f32,
            rng.next_f64() as f32,
        ];
        let texture = rng.chance(0.5).then(|| {
            let i = rng.below(photos.len() as u32) as usize;
            (
                RgbF::from_rgb8(&photos[i]),
                rng.uniform(0.0, 1.0),
                rng.uniform(0.0, 1.0),
            )
        });
        let r = hw.hypot(hh);
        let (xa, xb) = (
            (cx - r).max(0.0) as usize,
            ((cx + r) as usize).min(canvas.width),
        );
        let (ya, yb) = (
            (cy - r).max(0.0) as usize,
            ((cy + r) as usize).min(canvas.height),
        );
        for y in ya..yb {
            for x in xa..xb {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                let (u, v) = (dx * ca + dy * sa, -dx * sa + dy * ca);
                if u.abs() > hw || v.abs() > hh {
                    continue;
                }
                let c = match &texture {
                    Some((t, ox, oy)) => t.sample(
                        (ox * t.width as f64 * 0.5 + u + hw) as f32,
                        (oy * t.height as f64 * 0.5 + v + hh) as f32,
                    ),
                    None => colour,
                };
                let p = &mut canvas.data[y * canvas.width + x];
                for k in 0..3 {
                    p[k] += (c[k] - p[k]) * alpha;
                }
            }
        }
    }
}

/// Darkens the floor under the model: its footprint rendered from the camera, blurred.
fn contact_shadow(canvas: &mut RgbF, mesh: &Mesh, cam: &Camera, focal: f64, rng: &mut Pcg32) {
    let floor = mesh.bounds().min.y;
    let flat: Vec<Point3> = mesh
        .positions()
        .iter()
        .map(|p| Point3::new(p.x, floor + 1e-4, p.z))
        .collect();
    let Ok(footprint) = Mesh::new(flat, mesh.triangles().to_vec(), vec![], vec![]) else {
        return;
    };
    let r = render(&footprint, cam);
    let (w, h) = (r.width as usize, r.height as usize);
    let mut shadow: Vec<f32> = r
        .face
        .iter()
        .map(|&f| if f != u32::MAX { 1.0 } else { 0.0 })
        .collect();
    let depth = cam.pose.apply(&mesh.bounds().centre()).z.max(0.1);
    let radius = ((0.04 * focal * cam.intrinsics.focal_px / focal / depth) as usize).clamp(2, 40);
    box_blur_gray(&mut shadow, w, h, radius, 3);
    let strength = rng.uniform(0.25, 0.6) as f32;
    for (p, s) in canvas.data.iter_mut().zip(&shadow) {
        let k = 1.0 - strength * s.min(1.0);
        for v in p.iter_mut() {
            *v *= k;
        }
    }
}

/// One material per part: a main finish, metal legs sometimes, a second finish on some parts.
fn part_materials(mesh: &Mesh, rng: &mut Pcg32) -> (Finish, Vec<Material>) {
    const FINISHES: [Finish; 6] = [
        Finish::LightWood,
        Finish::DarkWood,
        Finish::WhiteLaminate,
        Finish::BlackLaminate,
        Finish::BirchVeneer,
        Finish::Painted,
    ];
    let main = FINISHES[rng.below(FINISHES.len() as u32) as usize];
    let base = Material::random(main, rng);
    let second = Material::random(FINISHES[rng.below(FINISHES.len() as u32) as usize], rng);
    let metal_legs = rng.chance(0.3);
    let materials = mesh
        .part_names()
        .iter()
        .map(|name| {
            let lower = name.to_ascii_lowercase();
            if metal_legs && lower.contains("leg") {
                Material::random(Finish::Metal, rng)
            } else if rng.chance(0.12) {
                second.clone()
            } else {
                let mut m = base.clone();
                let k = rng.uniform(0.92, 1.08) as f32;
                m.albedo = m.albedo.map(|v| (v * k).min(1.0));
                m
            }
        })
        .collect();
    (main, materials)
}

/// Shades every pixel a render covers.
fn paint_mesh(
    canvas: &mut RgbF,
    r: &Render,
    mesh: &Mesh,
    cam: &Camera,
    materials: &[Material],
    lighting: &Lighting,
) {
    let w = r.width as usize;
    for (i, &face) in r.face.iter().enumerate() {
        if face == u32::MAX {
            continue;
        }
        let t = face as usize;
        let pixel = Intrinsics::pixel_centre((i % w) as u32, (i / w) as u32);
        let p_cam = cam.intrinsics.back_project(&pixel, r.depth[i] as f64);
        let view = -p_cam.coords.normalize();
        let mut n = cam.pose.apply_vector(&mesh.triangle_normal(t)).normalize();
        if n.dot(&view) < 0.0 {
            n = -n;
        }
        let m = &materials[mesh.triangle_parts()[t] as usize];
        let albedo = m.albedo_at(&cam.pose.unapply(&p_cam));
        canvas.data[i] = lighting.shade(m, albedo, &n, &view);
    }
}

/// Something in front of the object.
#[allow(
    clippy::large_enum_variant,
    reason = "a few occluders per generated scene; boxing the mesh variant would buy nothing"
)]
enum Occluder {
    /// A mesh (a box or another model) at a pose, with its own look.
    Mesh {
        kind: &'static str,
        mesh: Mesh,
        camera: Camera,
        material: Material,
        lighting: Lighting,
    },
    /// A rotated rectangle filled with a photo patch, in output pixels.
    Patch {
        centre: Point2,
        half: (f64, f64),
        angle: f64,
        texture: RgbF,
        offset: (f64, f64),
    },
}

impl Occluder {
    fn kind(&self) -> &'static str {
        match self {
            Occluder::Mesh { kind, .. } => kind,
            Occluder::Patch { .. } => "photo patch",
        }
    }

    /// Which pixels of a `w × h` image at `scale ×` the output resolution it covers.
    fn coverage(&self, w: usize, h: usize, scale: usize) -> Vec<bool> {
        match self {
            Occluder::Mesh { mesh, camera, .. } => {
                let cam = scaled_camera(camera, scale as u32);
                render(mesh, &cam)
                    .face
                    .iter()
                    .map(|&f| f != u32::MAX)
                    .collect()
            }
            Occluder::Patch {
                centre,
                half,
                angle,
                ..
            } => {
                let (ca, sa) = (
                    crate::geometry::det::cos(*angle),
                    crate::geometry::det::sin(*angle),
                );
                let s = scale as f64;
                (0..w * h)
                    .map(|i| {
                        let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                        let (dx, dy) = (x / s - centre.x, y / s - centre.y);
                        (dx * ca + dy * sa).abs() <= half.0 && (-dx * sa + dy * ca).abs() <= half.1
                    })
                    .collect()
            }
        }
    }

    fn paint(&self, canvas: &mut RgbF, scale: usize) {
        match self {
            Occluder::Mesh {
                mesh,
                camera,
                material,
                lighting,
                ..
            } => {
                let cam = scaled_camera(camera, scale as u32);
                let r = render(mesh, &cam);
                let mats = vec![material.clone(); mesh.part_names().len()];
                paint_mesh(canvas, &r, mesh, &cam, &mats, lighting);
            }
            Occluder::Patch {
                texture, offset, ..
            } => {
                let cover = self.coverage(canvas.width, canvas.height, scale);
                for (i, c) in cover.iter().enumerate() {
                    if *c {
                        let (x, y) = ((i % canvas.width) as f64, (i / canvas.width) as f64);
                        canvas.data[i] = texture
                            .sample((offset.0 + x * 0.7) as f32, (offset.1 + y * 0.7) as f32);
                    }
                }
            }
        }
    }
}

fn scaled_camera(c: &Camera, s: u32) -> Camera {
    Camera {
        intrinsics: Intrinsics {
            focal_px: c.intrinsics.focal_px * s as f64,
            width: c.intrinsics.width * s,
            height: c.intrinsics.height * s,
        },
        pose: c.pose,
    }
}

/// Tries placements until one hides a fraction of the object within the configured range.
fn place_occluder(
    models: &[SceneModel<'_>],
    object: SceneModel<'_>,
    photos: &[image::RgbImage],
    camera: &Camera,
    _scale: u32,
    c: &SceneConfig,
    rng: &mut Pcg32,
) -> Option<Occluder> {
    let (w, h) = (
        camera.intrinsics.width as usize,
        camera.intrinsics.height as usize,
    );
    let object_mask: Vec<bool> = render(object.mesh, camera)
        .face
        .iter()
        .map(|&f| f != u32::MAX)
        .collect();
    let area = object_mask.iter().filter(|&&m| m).count();
    let bbox = mask_bbox(
        &object_mask.iter().map(|&m| u8::from(m)).collect::<Vec<_>>(),
        w,
    )?;
    let target = rng.uniform(c.hidden.0, c.hidden.1);
    let kind = rng.below(3);
    let mut best: Option<(f64, Occluder)> = None;
    for _ in 0..10 {
        let fx = rng.uniform(bbox[0], bbox[2]);
        let fy = rng.uniform(bbox[1], bbox[3]);
        let size = (target.sqrt() * rng.uniform(0.7, 1.4)).min(1.2);
        let (bw, bh) = ((bbox[2] - bbox[0]) * size, (bbox[3] - bbox[1]) * size);
        let occ = match kind {
            0 => Occluder::Patch {
                centre: Point2::new(fx, fy),
                half: (bw * 0.5, bh * 0.5),
                angle: rng.uniform(-0.5, 0.5),
                texture: RgbF::from_rgb8(&photos[rng.below(photos.len() as u32) as usize]),
                offset: (rng.uniform(0.0, 200.0), rng.uniform(0.0, 200.0)),
            },
            _ => {
                let (mesh, name) = if kind == 1 || models.len() < 2 {
                    (unit_box()?, "box")
                } else {
                    let other = models[rng.below(models.len() as u32) as usize];
                    (other.mesh.clone(), "model")
                };
                // Place it between the camera and the object, under the chosen pixel.
                let obj_depth = camera.pose.apply(&object.mesh.bounds().centre()).z;
                let depth = obj_depth * rng.uniform(0.45, 0.75);
                let want_px = bw.max(bh);
                let mesh_size = mesh.bounds().size().norm().max(1e-6);
                let scale_m = want_px * depth / camera.intrinsics.focal_px / mesh_size;
                let mesh = mesh.scaled(scale_m);
                let rot = exp_so3(&Vector3::new(
                    rng.uniform(-0.4, 0.4),
                    rng.uniform(-3.1, 3.1),
                    rng.uniform(-0.3, 0.3),
                ));
                let centre_cam = camera.intrinsics.back_project(&Point2::new(fx, fy), depth);
                let t = centre_cam.coords - rot * mesh.bounds().centre().coords;
                let finish = [
                    Finish::Painted,
                    Finish::LightWood,
                    Finish::DarkWood,
                    Finish::WhiteLaminate,
                ][rng.below(4) as usize];
                let pose = ModelToCamera {
                    rotation: rot,
                    translation: t,
                };
                Occluder::Mesh {
                    kind: name,
                    mesh,
                    camera: Camera {
                        intrinsics: camera.intrinsics,
                        pose,
                    },
                    material: Material::random(finish, rng),
                    lighting: Lighting::random(&Vector3::new(0.0, -1.0, 0.0), rng),
                }
            }
        };
        let cover = occ.coverage(w, h, 1);
        let hidden = object_mask
            .iter()
            .zip(&cover)
            .filter(|(m, c)| **m && **c)
            .count() as f64
            / area.max(1) as f64;
        let miss = if (c.hidden.0..=c.hidden.1).contains(&hidden) {
            (hidden - target).abs() * 0.1
        } else {
            1.0 + (hidden - target).abs()
        };
        if best.as_ref().is_none_or(|(m, _)| miss < *m) {
            best = Some((miss, occ));
        }
        if miss < 0.02 {
            break;
        }
    }
    best.filter(|(miss, _)| *miss < 1.0).map(|(_, o)| o)
}

/// A unit cube centred at the origin (the catalog's own [`cuboid`](crate::model::shapes::cuboid)).
fn unit_box() -> Option<Mesh> {
    let solid =
        crate::model::shapes::cuboid(Point3::new(-0.5, -0.5, -0.5), Point3::new(0.5, 0.5, 0.5));
    Mesh::new(solid.positions, solid.triangles, vec![], vec![]).ok()
}

/// Encodes as JPEG at `quality` and decodes again (compression artefacts, deterministic).
fn jpeg_round_trip(img: &image::RgbImage, quality: u8) -> image::RgbImage {
    let mut bytes = Vec::new();
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality);
    if img.write_with_encoder(enc).is_err() {
        return img.clone();
    }
    image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
        .map(|d| d.to_rgb8())
        .unwrap_or_else(|_| img.clone())
}
