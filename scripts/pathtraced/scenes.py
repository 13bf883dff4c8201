"""Scenes of the second validation domain, rendered by Mitsuba 3 (a physically based path tracer
from PyPI) instead of finepose's own renderer, with ground truth in finepose's contract.

What makes them unlike the project's own scenes (src/eval/scenes/):
- light transport: path tracing (6 bounces) under the background photograph as an environment map
  plus an area light or a sun, so shadows are soft or hard and cast on a floor, with interreflection;
- materials: BSDFs (rough dielectric-coated "principled" wood, lacquer and paint, rough metal),
  procedural wood grain through triplanar UVs, parts of one mesh in different materials;
- meshes: furniture modelled by other people in other tools (scripts/pathtraced/meshes.py), beside
  finepose's catalog;
- composition: the render laid over a photograph by differential rendering (the floor's shadow
  ratio multiplies the photo), occluder boxes that cast shadows, photo patches;
- the camera: depth of field (thin lens), motion blur (a linear kernel), sensor noise, JPEG.

    python scenes.py --models DIR[,DIR] --backgrounds DIR --out OUT --seed S --count N [--spp 32]

OUT gets images/NNNN.jpg, gt/NNNN.json (docs/METHOD.md's ground truth), models/ (the glb files named by
the ground truth), masks/NNNN.png (visible object pixels), scenes.json (how each scene was made).
Each scene is a function of (seed, index) alone. The pose contract: X_cam = R X_model + t, OpenCV
axes (x right, y down, z forward), principal point at the image centre.
"""

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

import mitsuba as mi

W, H = 640, 480


def pick_variant() -> str:
    """Mitsuba's scalar RGB variant: it needs nothing beyond the wheel (the LLVM variant JIT-compiles
    against the machine's libLLVM, whose versions here crash it) and is deterministic."""
    mi.set_variant("scalar_rgb")
    return "scalar_rgb"


# ---------------------------------------------------------------------------------------------
# Geometry: the model, the camera, the occluder


def load_parts(path: Path) -> list[trimesh.Trimesh]:
    """The model's triangles as parts (one per glTF mesh primitive), node transforms applied."""
    scene = trimesh.load(path, force="scene", process=False)
    parts = []
    for name in scene.graph.nodes_geometry:
        transform, geom = scene.graph[name]
        m = scene.geometry[geom].copy()
        m.apply_transform(transform)
        parts.append(m)
    return parts


def look_at_pose(cam: np.ndarray, target: np.ndarray, roll: float) -> np.ndarray:
    """R (rows: camera x right, y down, z forward in model coordinates) looking from cam at target."""
    fwd = target - cam
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    r = np.stack([right, down, fwd])
    c, s = math.cos(roll), math.sin(roll)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ r


def project(R, t, f, pts):
    x = pts @ R.T + t
    return np.stack([f * x[:, 0] / x[:, 2] + W / 2, f * x[:, 1] / x[:, 2] + H / 2], 1), x[:, 2]


def place_camera(verts: np.ndarray, rng: np.random.Generator):
    """A pose: elevation 5-45 deg, any azimuth, roll within 4 deg, f 500-1200 px, the object's
    projected height 110-380 px, the whole object inside the frame (8 px margin)."""
    lo, hi = verts.min(0), verts.max(0)
    centre = (lo + hi) / 2
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for _ in range(200):
        f = rng.uniform(500, 1200)
        el, az = math.radians(rng.uniform(5, 45)), rng.uniform(0, 2 * math.pi)
        roll = math.radians(rng.uniform(-4, 4))
        want_h = rng.uniform(110, 380)
        d = np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])
        dist = 3.0
        for _ in range(4):  # the distance that gives the wanted projected height
            cam = centre + dist * d
            R = look_at_pose(cam, centre, roll)
            t = -R @ cam
            uv, z = project(R, t, f, verts)
            if z.min() <= 0.05:
                dist *= 1.5
                continue
            dist *= (uv[:, 1].max() - uv[:, 1].min()) / want_h
        cam = centre + dist * d
        R = look_at_pose(cam, centre, roll)
        t = -R @ cam
        # Move the object about the frame: a shift in the camera frame at the object's depth.
        uv, z = project(R, t, f, corners)
        bw, bh = np.ptp(uv[:, 0]), np.ptp(uv[:, 1])
        if bw > W - 16 or bh > H - 16 or z.min() <= 0.05:
            continue
        dx = rng.uniform(-(W - 16 - bw) / 2, (W - 16 - bw) / 2)
        dy = rng.uniform(-(H - 16 - bh) / 2, (H - 16 - bh) / 2)
        zc = (R @ centre + t)[2]
        t = t + np.array([dx * zc / f, dy * zc / f, 0.0])
        uv, z = project(R, t, f, verts)
        if uv[:, 0].min() >= 8 and uv[:, 0].max() <= W - 8 and uv[:, 1].min() >= 8 and uv[:, 1].max() <= H - 8:
            return R, t, f
    raise RuntimeError("could not frame the model")


def to_world(R: np.ndarray, t: np.ndarray):
    """Mitsuba's sensor transform for the pose: camera at -R^T t looking along R's third row, up
    along minus its second (Mitsuba's look_at keeps the image unmirrored for that up vector)."""
    cam = -R.T @ t
    return mi.ScalarTransform4f().look_at(
        origin=mi.ScalarPoint3f(*cam), target=mi.ScalarPoint3f(*(cam + R[2])), up=mi.ScalarVector3f(*(-R[1]))
    )


# ---------------------------------------------------------------------------------------------
# Appearance


def wood_texture(rng: np.random.Generator, path: Path) -> None:
    """Procedural wood: rings along one axis, warped by low-frequency noise, a random species hue."""
    n = 512
    y, x = np.mgrid[0:n, 0:n] / n
    warp = sum(
        rng.uniform(0.02, 0.08) / k * np.sin(2 * math.pi * (k * rng.uniform(0.5, 2) * y + rng.uniform(0, 1)))
        for k in (1, 2, 3, 5)
    )
    rings = np.sin(2 * math.pi * (x + warp) * rng.uniform(8, 30))
    fine = rng.normal(0, 1, (n, n // 8)).repeat(8, 1)[:, :n] * 0.15
    g = np.clip(0.5 + 0.35 * rings + fine, 0, 1)[..., None]
    base = np.array(
        [
            [0.78, 0.60, 0.40],  # pine / birch
            [0.55, 0.35, 0.20],  # oak
            [0.35, 0.20, 0.12],  # walnut
            [0.85, 0.75, 0.60],  # ash
        ][rng.integers(4)]
    )
    dark = base * rng.uniform(0.55, 0.8)
    rgb = dark + (base - dark) * g
    Image.fromarray((np.clip(rgb, 0, 1) ** (1 / 2.2) * 255).astype(np.uint8)).save(path)


def triplanar_mesh(part: trimesh.Trimesh, scale: float, rng: np.random.Generator) -> trimesh.Trimesh:
    """Faces unshared, with UVs projected along each face's dominant normal axis (wood on boards)."""
    m = part.copy()
    m.unmerge_vertices()
    fn = m.face_normals
    axis = np.abs(fn).argmax(1)
    v = m.vertices[m.faces]
    uv = np.empty(v.shape[:2] + (2,))
    off = rng.uniform(0, 10, 2)
    for a, (i, j) in enumerate([(2, 1), (0, 2), (0, 1)]):
        sel = axis == a
        uv[sel] = v[sel][..., [i, j]] * scale + off
    m.visual = trimesh.visual.TextureVisuals(uv=uv.reshape(-1, 2)[np.argsort(m.faces.reshape(-1))])
    return m


def material(rng: np.random.Generator, tmp: Path, tag: str) -> dict:
    """One BSDF: wood (textured, varnished), laminate or paint (principled), or rough metal."""
    kind = rng.choice(["wood", "wood", "laminate", "paint", "metal"], p=[0.3, 0.15, 0.25, 0.2, 0.1])
    if kind == "wood":
        tex = tmp / f"wood_{tag}.png"
        wood_texture(rng, tex)
        return {
            "type": "principled",
            "base_color": {"type": "bitmap", "filename": str(tex)},
            "roughness": rng.uniform(0.25, 0.7),
            "specular": rng.uniform(0.3, 0.6),
        }, "wood"
    if kind == "metal":
        return {
            "type": "roughconductor",
            "material": str(rng.choice(["Al", "Cr", "Ag"])),
            "alpha": rng.uniform(0.1, 0.4),
        }, "metal"
    colour = {
        "laminate": [[0.85, 0.85, 0.82], [0.05, 0.05, 0.05], [0.6, 0.6, 0.58]],
        "paint": [[0.6, 0.1, 0.08], [0.1, 0.25, 0.5], [0.2, 0.4, 0.25], [0.8, 0.7, 0.3]],
    }[kind]
    c = np.array(colour[rng.integers(len(colour))]) * rng.uniform(0.8, 1.1)
    return {
        "type": "principled",
        "base_color": {"type": "rgb", "value": np.clip(c, 0, 1).tolist()},
        "roughness": rng.uniform(0.05, 0.6) if kind == "laminate" else rng.uniform(0.3, 0.8),
        "specular": rng.uniform(0.3, 0.7),
    }, kind


def write_ply(mesh: trimesh.Trimesh, path: Path) -> None:
    mesh.export(path, file_type="ply")


def srgb_to_linear(a):
    return np.where(a <= 0.04045, a / 12.92, ((a + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(a):
    a = np.clip(a, 0, 1)
    return np.where(a <= 0.0031308, a * 12.92, 1.055 * a ** (1 / 2.4) - 0.055)


def background(photos: list[Path], rng: np.random.Generator) -> np.ndarray:
    """A random crop of a photo (scaled, maybe mirrored), W x H, sRGB in [0, 1]."""
    im = Image.open(photos[rng.integers(len(photos))]).convert("RGB")
    s = max(W / im.width, H / im.height) * rng.uniform(1.0, 1.8)
    im = im.resize((max(W, round(im.width * s)), max(H, round(im.height * s))), Image.BILINEAR)
    x0, y0 = rng.integers(0, im.width - W + 1), rng.integers(0, im.height - H + 1)
    im = im.crop((x0, y0, x0 + W, y0 + H))
    if rng.random() < 0.5:
        im = im.transpose(Image.FLIP_LEFT_RIGHT)
    return np.asarray(im, dtype=np.float64) / 255.0


# ---------------------------------------------------------------------------------------------
# One scene


def render(scene_dict: dict, spp: int, seed: int) -> np.ndarray:
    scene = mi.load_dict(scene_dict)
    img = mi.render(scene, spp=spp, seed=seed)
    return np.array(img, dtype=np.float64)


def sensor(R, t, f, spp, lens=None, aov=False):
    s = {
        "type": "perspective" if lens is None else "thinlens",
        "fov_axis": "x",
        "fov": math.degrees(2 * math.atan(W / (2 * f))),
        "to_world": to_world(R, t),
        "film": {
            "type": "hdrfilm",
            "width": W,
            "height": H,
            "pixel_format": "rgba",
            "rfilter": {"type": "box"} if aov else {"type": "gaussian"},
        },
        "sampler": {"type": "independent", "sample_count": spp},
    }
    if lens is not None:
        s["aperture_radius"], s["focus_distance"] = lens
    return s


def make_scene(i: int, args, models: list[tuple[str, Path]], photos: list[Path], occ_photos: list[Path], tmp: Path):
    rng = np.random.default_rng([args.seed, i])
    pick = rng.integers(len(models))
    name, path = models[i % len(models) if args.one_per_model else pick]
    parts = load_parts(path)
    verts = np.concatenate([p.vertices for p in parts])
    R, t, f = place_camera(verts, rng)
    depth = (verts @ R.T + t)[:, 2].mean()
    extent = np.ptp(verts, 0)
    notes = {"model": name, "f": f}

    # Materials: one for the whole model, or a second one for some parts (legs, frames, handles).
    main, kind = material(rng, tmp, f"{i}a")
    second, kind2 = material(rng, tmp, f"{i}b")
    mixed = len(parts) > 1 and rng.random() < 0.4
    notes["material"] = kind + (f"+{kind2}" if mixed else "")
    uv_scale = rng.uniform(0.8, 2.5)
    obj_shapes = {}
    for k, p in enumerate(parts):
        ply = tmp / f"part_{i}_{k}.ply"
        write_ply(triplanar_mesh(p, uv_scale, rng), ply)
        bsdf = second if (mixed and rng.random() < 0.5) else main
        obj_shapes[f"obj{k}"] = {"type": "ply", "filename": str(ply), "face_normals": True, "bsdf": bsdf}

    # Lights: the photo as the environment, and an area light or a sun.
    bg = background(photos, rng)
    env_png = tmp / f"env_{i}.png"
    Image.fromarray((bg * 255).astype(np.uint8)).resize((256, 128)).save(env_png)
    lights = {
        "env": {
            "type": "envmap",
            "filename": str(env_png),
            "scale": rng.uniform(0.3, 1.0),
            "to_world": mi.ScalarTransform4f().rotate([0, 1, 0], rng.uniform(0, 360)),
        }
    }
    s_az, s_el = rng.uniform(0, 2 * math.pi), math.radians(rng.uniform(25, 75))
    s_dir = np.array([math.cos(s_el) * math.sin(s_az), math.sin(s_el), math.cos(s_el) * math.cos(s_az)])
    warm = np.array([1.0, rng.uniform(0.85, 1.0), rng.uniform(0.7, 0.95)])
    if rng.random() < 0.7:
        size = rng.uniform(0.3, 1.5)
        pos = s_dir * rng.uniform(2.5, 5.0)
        lights["area"] = {
            "type": "rectangle",
            "to_world": mi.ScalarTransform4f().look_at(origin=pos.tolist(), target=[0, 0, 0], up=[0, 1, 0])
            @ mi.ScalarTransform4f().scale([size, size, 1]),
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": (warm * rng.uniform(8, 25) / size**2).tolist()}},
        }
        notes["light"] = "area"
    else:
        lights["sun"] = {
            "type": "directional",
            "direction": (-s_dir).tolist(),
            "irradiance": {"type": "rgb", "value": (warm * rng.uniform(2, 5)).tolist()},
        }
        notes["light"] = "sun"
    floor = {
        "type": "rectangle",
        "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], -90).scale([30, 30, 1]),
        "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.6, 0.6, 0.6]}},
    }

    # Occluder: a box on the floor between the camera and the object (a third of the scenes), or a
    # photo patch pasted after rendering (a tenth).
    occluders = {}
    occ_kind = None
    roll_occ = rng.random()
    cam = -R.T @ t
    if roll_occ < 1 / 3:
        for _attempt in range(6):
            target = verts[rng.integers(len(verts))]
            s = rng.uniform(0.45, 0.8)
            c = cam + s * (target - cam)
            half = extent * rng.uniform(0.2, 0.45, 3)
            half[1] = min(half[1], max(c[1], 0.05))
            c[1] = half[1]
            ob, _ = material(rng, tmp, f"{i}o{_attempt}")
            box = {
                "type": "cube",
                "to_world": mi.ScalarTransform4f().translate(c.tolist())
                @ mi.ScalarTransform4f().rotate([0, 1, 0], rng.uniform(0, 90))
                @ mi.ScalarTransform4f().scale(half.tolist()),
                "bsdf": ob,
            }
            full, vis = masks(R, t, f, obj_shapes, {"occ": box})
            hidden = 1 - vis.sum() / max(full.sum(), 1)
            if 0.1 <= hidden <= 0.6:
                occluders = {"occ": box}
                occ_kind = "box"
                break
    # Ground-truth masks (object pixels; those not behind the occluder).
    full, vis = masks(R, t, f, obj_shapes, occluders)
    if full.sum() < 50:
        raise RuntimeError("object not visible")

    lens = None
    if rng.random() < 0.35:  # depth of field: blur circles of up to ~2 px at the object's extremes
        lens = (rng.uniform(0.002, 0.008) * depth / 3, float(depth))
    seed = int(rng.integers(1 << 30))
    everything = {"type": "scene", "integrator": {"type": "path", "max_depth": 6}, "sensor": sensor(R, t, f, args.spp, lens)}
    everything.update(lights)
    everything.update(obj_shapes)
    everything.update(occluders)
    everything["floor"] = floor
    only_floor = {"type": "scene", "integrator": {"type": "path", "max_depth": 6}, "sensor": sensor(R, t, f, args.spp // 4, lens)}
    only_floor.update(lights)
    only_floor["floor"] = floor
    fg_alpha = {"type": "scene", "integrator": {"type": "direct"}, "sensor": sensor(R, t, f, 8, lens)}
    fg_alpha.update(obj_shapes)
    fg_alpha.update(occluders)
    a = render(everything, args.spp, seed)
    b = render(only_floor, args.spp // 4, seed + 1)
    alpha = render(fg_alpha, 8, seed + 2)[..., 3:4]

    # Differential rendering: the floor's shadow ratio darkens the photo; the foreground is rendered.
    ratio = np.where(b[..., 3:4] > 0.5, np.clip(a[..., :3] / np.maximum(b[..., :3], 1e-4), 0, 1.1), 1.0)
    ratio = np.clip(ratio.mean(-1, keepdims=True), 0, 1.1)  # shadows, not the floor's colour bleed
    objpx = full > 0
    fg = a[..., :3]
    lum = fg[objpx].mean(-1)
    exposure = rng.uniform(0.45, 0.75) / max(np.percentile(lum, 90), 1e-6)
    bg_lin = srgb_to_linear(bg)
    out = alpha * fg * exposure + (1 - alpha) * bg_lin * ratio
    img = linear_to_srgb(out)

    if roll_occ >= 1 / 3 and roll_occ < 1 / 3 + 0.1:  # a photo patch over part of the object
        ys, xs = np.nonzero(vis)
        for _attempt in range(6):
            pw, ph = rng.integers(40, 200), rng.integers(40, 200)
            k = rng.integers(len(xs))
            x0 = int(np.clip(xs[k] - pw // 2, 0, W - pw))
            y0 = int(np.clip(ys[k] - ph // 2, 0, H - ph))
            cover = np.zeros_like(vis)
            cover[y0 : y0 + ph, x0 : x0 + pw] = True
            hidden = (vis & cover).sum() / max(full.sum(), 1) + (1 - vis.sum() / max(full.sum(), 1))
            if 0.1 <= hidden <= 0.6:
                patch = background(occ_photos, rng)[:ph, :pw]
                img[y0 : y0 + ph, x0 : x0 + pw] = patch
                vis = vis & ~cover
                occ_kind = "patch"
                break
    notes["occluder"] = occ_kind

    # The camera: motion blur, noise, JPEG.
    pil = Image.fromarray((np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8))
    arr = np.asarray(pil, dtype=np.float64)
    if rng.random() < 0.15:  # motion blur: the mean of n shifted copies along a random direction
        n = int(rng.integers(3, 8))
        ang = rng.uniform(0, math.pi)
        acc = np.zeros_like(arr)
        for s in np.linspace(-(n - 1) / 2, (n - 1) / 2, n):
            dx, dy = int(round(s * math.cos(ang))), int(round(s * math.sin(ang)))
            acc += np.roll(arr, (dy, dx), axis=(0, 1))
        arr = acc / n
        notes["motion_blur_px"] = n
    sigma = rng.uniform(0.5, 5.0)
    arr = arr + rng.normal(0, sigma, arr.shape) + rng.normal(0, sigma / 2, arr.shape[:2] + (1,))
    pil = Image.fromarray(np.clip(arr + 0.5, 0, 255).astype(np.uint8))
    q = int(rng.integers(60, 96))
    notes.update({"noise": round(sigma, 2), "jpeg": q, "dof": lens is not None})

    stem = f"{i:04d}"
    pil.save(Path(args.out) / "images" / f"{stem}.jpg", quality=q)
    Image.fromarray((vis * 255).astype(np.uint8)).save(Path(args.out) / "masks" / f"{stem}.png")
    ys, xs = np.nonzero(vis)
    bbox = [float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)] if len(xs) else [0, 0, 0, 0]
    gt = {
        "image": f"{stem}.jpg",
        "width": W,
        "height": H,
        "objects": [
            {
                "model": name,
                "R": R.tolist(),
                "t": t.tolist(),
                "f": f,
                "bbox": bbox,
                "visible_fraction": float(vis.sum() / max(full.sum(), 1)),
            }
        ],
    }
    (Path(args.out) / "gt" / f"{stem}.json").write_text(json.dumps(gt, indent=1))
    return notes


def masks(R, t, f, obj_shapes, occluders):
    """Per-pixel object coverage at the pixel centre: all object pixels, and those in front of the
    occluder (depth AOV, one sample per pixel at its centre)."""

    def depth(shapes):
        d = {"type": "scene", "integrator": {"type": "aov", "aovs": "dd:depth"}, "sensor": sensor(R, t, f, 1, aov=True)}
        d["sensor"]["sampler"] = {"type": "stratified", "sample_count": 1, "jitter": False}
        d.update(shapes)
        img = render(d, 1, 0)
        return np.where(img[..., -1] > 0, img[..., -1], np.inf)

    d_obj = depth(obj_shapes)
    full = np.isfinite(d_obj)
    if not occluders:
        return full, full.copy()
    d_occ = depth(occluders)
    return full, full & (d_occ > d_obj)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--models", required=True, help="folders of .glb models, comma-separated")
    p.add_argument("--backgrounds", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--count", type=int, required=True)
    p.add_argument("--first", type=int, default=0)
    p.add_argument("--spp", type=int, default=32)
    p.add_argument("--one-per-model", action="store_true", help="scene i shows model i mod n")
    p.add_argument("--only", default="", help="comma-separated model file names to draw from")
    args = p.parse_args()
    variant = pick_variant()
    out = Path(args.out)
    for d in ("images", "gt", "models", "masks", "tmp"):
        (out / d).mkdir(parents=True, exist_ok=True)
    models = []
    for folder in args.models.split(","):
        for g in sorted(Path(folder).glob("*.glb")):
            if args.only and g.name not in args.only.split(","):
                continue
            models.append((g.name, g))
            shutil.copy(g, out / "models" / g.name)
        lic = Path(folder) / "LICENSES.txt"
        if lic.exists():
            shutil.copy(lic, out / "models" / "LICENSES.txt")
    photos = sorted(q for q in Path(args.backgrounds).iterdir() if q.suffix.lower() in (".jpg", ".png"))
    log = out / "scenes.json"
    made = json.loads(log.read_text()) if log.exists() else {}
    for i in range(args.first, args.first + args.count):
        stem = f"{i:04d}"
        if (out / "gt" / f"{stem}.json").exists():
            continue
        tmp = out / "tmp" / stem
        tmp.mkdir(exist_ok=True)
        made[stem] = make_scene(i, args, models, photos, photos, tmp)
        shutil.rmtree(tmp)
        print(stem, made[stem], file=sys.stderr, flush=True)
        log.write_text(json.dumps({"renderer": f"mitsuba {mi.__version__} {variant}", **made}, indent=1))


if __name__ == "__main__":
    main()
