//! Rotational symmetries of a model about its vertical axis, and the symmetry-aware Eq. 9.
//!
//! The axis is the model's +Y axis through the centre of its bounding box in x and z, or failing
//! that through the centroid of its distinct vertices (furniture
//! stands on y = 0 with +Y up, the pose contract of [`crate::geometry::camera`]). A symmetry S maps
//! the model onto itself, so the poses `E` and `E ∘ S` look identical in every image; the
//! symmetric error is `min_S err(E_e ∘ S, E_gt)` (Eq. 9 over the equivalent poses, as in Hodaň et
//! al., "On Evaluation of 6D Object Pose Estimation", ECCVW 2016).
//!
//! Detection from the mesh: the vertex set is rotated about the axis and every rotated vertex must
//! land near an original vertex.
//! - k-fold for k = 2, 3, 4, 6, 8 with a tolerance of [`DISCRETE_TOL`] × r_max (r_max = the largest
//!   distance of a vertex from the axis); the order reported is the lcm of the k that pass (a
//!   hexagon passes 2, 3, 6 → 6).
//! - continuous when the set is invariant under five "odd" angles (no multiple of 15°) within the
//!   looser [`CONTINUOUS_TOL`] × r_max, which a cylinder tessellated into ≥ 40 segments passes and a
//!   square, octagon or 24-gon does not. Checked before the discrete orders.
//!
//! Nearest neighbours come from a uniform grid (cell side = tolerance) stored as a sorted list of
//! cell keys and searched by binary search: O(n log n) per angle, deterministic, no hashing. This is
//! hand-written because it is twenty lines and a k-d tree crate would be a dependency for one query.
//! Reflections are not considered (a mirror-symmetric pose is a different pose in the image).
//!
//! A sidecar next to the model overrides detection: `lack.symmetry.json` beside `lack.glb`, holding
//! `{"about": "y", "order": 4}` (1 = none) or `{"about": "y", "order": "continuous"}`.

use super::contract::EvalError;
use super::metric::pose_error;
use crate::geometry::camera::ModelToCamera;
use crate::geometry::{Matrix3, Point3, Real, Vector3, axis_angle};
use crate::model::mesh::Mesh;
use std::f64::consts::TAU;

/// Tolerance for the k-fold tests, relative to r_max. Default: 1e-3.
pub const DISCRETE_TOL: Real = 1e-3;
/// Tolerance for the continuous test, relative to r_max. Default: 0.08.
pub const CONTINUOUS_TOL: Real = 0.08;
/// The angles (radians) tried for continuous symmetry: none is within 2° of a multiple of 15°.
const ODD_ANGLES: [Real; 5] = [0.61, 1.37, 2.29, 3.71, 5.03];
/// The orders tried for discrete symmetry.
const ORDERS: [u32; 5] = [2, 3, 4, 6, 8];

/// Which rotations about the vertical axis map the model onto itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SymmetryKind {
    /// Only the identity.
    None,
    /// Rotations by multiples of 360°/k (k ≥ 2).
    Discrete(u32),
    /// Every rotation about the axis.
    Continuous,
}

impl std::fmt::Display for SymmetryKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::None => write!(f, "none"),
            Self::Discrete(k) => write!(f, "{k}-fold"),
            Self::Continuous => write!(f, "continuous"),
        }
    }
}

/// A symmetry about the vertical line `x = axis_x, z = axis_z` of the model frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalSymmetry {
    /// The kind of symmetry.
    pub kind: SymmetryKind,
    /// The axis' x in the model frame, metres.
    pub axis_x: Real,
    /// The axis' z in the model frame, metres.
    pub axis_z: Real,
}

impl VerticalSymmetry {
    /// The given kind about the axis through the centre of the mesh's bounding box in x and z.
    pub fn about_centre_of(mesh: &Mesh, kind: SymmetryKind) -> Self {
        let c = mesh.bounds().centre();
        Self {
            kind: normalise(kind),
            axis_x: c.x,
            axis_z: c.z,
        }
    }

    /// The pose `E ∘ S_θ`, where `S_θ X = c + R_y(θ)(X − c)` turns the model by θ radians about the
    /// axis: `R' = R·R_y(θ)`, `t' = t + R(c − R_y(θ) c)`.
    pub fn turned(&self, pose: &ModelToCamera, theta: Real) -> ModelToCamera {
        let ry = axis_angle(&Vector3::y(), theta);
        let c = Vector3::new(self.axis_x, 0.0, self.axis_z);
        ModelToCamera {
            rotation: pose.rotation * ry,
            translation: pose.translation + pose.rotation * (c - ry * c),
        }
    }
}

fn normalise(kind: SymmetryKind) -> SymmetryKind {
    match kind {
        SymmetryKind::Discrete(k) if k < 2 => SymmetryKind::None,
        k => k,
    }
}

/// The symmetry-aware Eq. 9: the least error over the poses equivalent to `estimate`.
///
/// Discrete: the exact minimum over the k turns. Continuous: the error is sampled every 0.5° on at
/// most 2048 vertices (an even stride), then the three best samples are refined by golden-section
/// search over ±0.5° on all vertices; never larger than the plain error.
pub fn symmetric_pose_error(
    vertices: &[Point3],
    symmetry: &VerticalSymmetry,
    estimate: &ModelToCamera,
    truth: &ModelToCamera,
) -> Real {
    let plain = pose_error(vertices, estimate, truth);
    let at =
        |pts: &[Point3], theta: Real| pose_error(pts, &symmetry.turned(estimate, theta), truth);
    match symmetry.kind {
        SymmetryKind::None => plain,
        SymmetryKind::Discrete(k) => (1..k)
            .map(|j| at(vertices, TAU * j as Real / k as Real))
            .fold(plain, Real::min),
        SymmetryKind::Continuous => {
            let stride = vertices.len().div_ceil(2048).max(1);
            let sample: Vec<Point3> = vertices.iter().step_by(stride).copied().collect();
            const STEPS: usize = 720;
            let step = TAU / STEPS as Real;
            let mut coarse: Vec<(Real, usize)> = (0..STEPS)
                .map(|i| (at(&sample, i as Real * step), i))
                .collect();
            coarse.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut best = plain;
            for &(_, i) in coarse.iter().take(3) {
                let centre = i as Real * step;
                best = best.min(golden_min(
                    |th| at(vertices, th),
                    centre - step,
                    centre + step,
                ));
            }
            best
        }
    }
}

/// The least value of `f` found by golden-section search on [a, b] (60 steps: the bracket shrinks
/// by 0.618⁶⁰ ≈ 3e-13), including both ends.
fn golden_min(f: impl Fn(Real) -> Real, mut a: Real, mut b: Real) -> Real {
    let g = (5f64.sqrt() - 1.0) * 0.5;
    let mut best = f(a).min(f(b));
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..60 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
        best = best.min(fc).min(fd);
    }
    best
}

/// Points bucketed in a uniform grid, for "is there a point within `tol` of q?".
struct Grid {
    cell: Real,
    tol: Real,
    keys: Vec<([i64; 3], usize)>,
    points: Vec<Point3>,
}

impl Grid {
    fn new(points: &[Point3], tol: Real) -> Self {
        let cell = tol;
        let mut keys: Vec<([i64; 3], usize)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (key(p, cell), i))
            .collect();
        keys.sort_unstable();
        Self {
            cell,
            tol,
            keys,
            points: points.to_vec(),
        }
    }

    fn has_neighbour(&self, q: &Point3) -> bool {
        let k = key(q, self.cell);
        let tol2 = self.tol * self.tol;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let c = [k[0] + dx, k[1] + dy, k[2] + dz];
                    let start = self.keys.partition_point(|(kk, _)| *kk < c);
                    for (kk, i) in &self.keys[start..] {
                        if *kk != c {
                            break;
                        }
                        if (self.points[*i] - q).norm_squared() <= tol2 {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

fn key(p: &Point3, cell: Real) -> [i64; 3] {
    // Coordinates are finite (the mesh is validated) and cell > 0; `as` saturates on overflow.
    [
        (p.x / cell).floor() as i64,
        (p.y / cell).floor() as i64,
        (p.z / cell).floor() as i64,
    ]
}

/// The rotational symmetry of `mesh` about its vertical axis (see the module docs for the tests).
pub fn detect_symmetry(mesh: &Mesh) -> VerticalSymmetry {
    let none = VerticalSymmetry::about_centre_of(mesh, SymmetryKind::None);
    // The vertices triangles use, without exact duplicates (glTF repeats vertices per face).
    let mut used: Vec<u32> = mesh.triangles().iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let mut pts: Vec<Point3> = used
        .iter()
        .filter_map(|&i| mesh.positions().get(i as usize).copied())
        .collect();
    pts.sort_by(|a, b| {
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z))
    });
    pts.dedup();
    // The axis through the box centre first; then through the vertex centroid, which a symmetry
    // always fixes (the box centre misses the axis of a triangle or a pentagon).
    let n = pts.len().max(1) as Real;
    let centroid = (
        pts.iter().map(|p| p.x).sum::<Real>() / n,
        pts.iter().map(|p| p.z).sum::<Real>() / n,
    );
    for (cx, cz) in [(none.axis_x, none.axis_z), centroid] {
        let kind = detect_about(&pts, cx, cz);
        if kind != SymmetryKind::None {
            return VerticalSymmetry {
                kind,
                axis_x: cx,
                axis_z: cz,
            };
        }
    }
    none
}

/// The symmetry of the point set `pts` about the vertical line x = cx, z = cz.
fn detect_about(pts: &[Point3], cx: Real, cz: Real) -> SymmetryKind {
    let r_max = pts
        .iter()
        .map(|p| ((p.x - cx).powi(2) + (p.z - cz).powi(2)).sqrt())
        .fold(0.0, Real::max);
    if r_max.is_nan() || r_max <= 0.0 {
        return SymmetryKind::None;
    }
    let invariant = |grid: &Grid, theta: Real| {
        let ry: Matrix3 = axis_angle(&Vector3::y(), theta);
        let c = Vector3::new(cx, 0.0, cz);
        pts.iter()
            .all(|p| grid.has_neighbour(&Point3::from(c + ry * (p.coords - c))))
    };
    let loose = Grid::new(pts, CONTINUOUS_TOL * r_max);
    if ODD_ANGLES.iter().all(|&a| invariant(&loose, a)) {
        return SymmetryKind::Continuous;
    }
    let tight = Grid::new(pts, DISCRETE_TOL * r_max);
    let order = ORDERS
        .iter()
        .filter(|&&k| invariant(&tight, TAU / k as Real))
        .fold(1, |acc, &k| lcm(acc, k));
    normalise(SymmetryKind::Discrete(order))
}

fn lcm(a: u32, b: u32) -> u32 {
    fn gcd(a: u32, b: u32) -> u32 {
        if b == 0 { a } else { gcd(b, a % b) }
    }
    a / gcd(a, b) * b
}

/// Parses a symmetry sidecar (`{"about": "y", "order": 4}` or `"order": "continuous"`).
pub fn read_symmetry_sidecar(bytes: &[u8], file_name: &str) -> Result<SymmetryKind, EvalError> {
    let err = |message: String| EvalError::Parse {
        file: file_name.to_owned(),
        what: "symmetry sidecar",
        message,
    };
    let v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| err(e.to_string()))?;
    match v.get("about").and_then(|a| a.as_str()) {
        Some("y") | Some("Y") => {}
        Some(other) => {
            return Err(err(format!(
                "\"about\" is \"{other}\", but only the vertical axis \"y\" is supported"
            )));
        }
        None => return Err(err("the key \"about\" (the axis, \"y\") is missing".into())),
    }
    match v.get("order") {
        Some(serde_json::Value::String(s)) if s == "continuous" => Ok(SymmetryKind::Continuous),
        Some(serde_json::Value::Number(n)) => match n.as_u64() {
            Some(k) if (1..=360).contains(&k) => Ok(normalise(SymmetryKind::Discrete(k as u32))),
            _ => Err(err(format!(
                "\"order\" is {n}, but it must be a whole number from 1 to 360 or \"continuous\""
            ))),
        },
        Some(other) => Err(err(format!(
            "\"order\" is {other}, but it must be a whole number or \"continuous\""
        ))),
        None => Err(err("the key \"order\" is missing".into())),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A closed box `[x0, x1] × [0, h] × [z0, z1]` as 12 triangles.
    pub(crate) fn cuboid(x: (Real, Real), h: Real, z: (Real, Real)) -> Mesh {
        let p: Vec<Point3> = (0..8)
            .map(|i| {
                Point3::new(
                    if i & 1 == 0 { x.0 } else { x.1 },
                    if i & 2 == 0 { 0.0 } else { h },
                    if i & 4 == 0 { z.0 } else { z.1 },
                )
            })
            .collect();
        let t = vec![
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ];
        Mesh::new(p, t, vec![], vec![]).unwrap()
    }

    /// A table: a square top of side `side` and four legs, off the origin to test the axis.
    pub(crate) fn square_table(side: Real) -> Mesh {
        let (ox, oz) = (0.3, -0.2);
        let mut parts = vec![cuboid(
            (ox - side / 2.0, ox + side / 2.0),
            0.05,
            (oz - side / 2.0, oz + side / 2.0),
        )];
        for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let (lx, lz) = (ox + sx * (side / 2.0 - 0.05), oz + sz * (side / 2.0 - 0.05));
            parts.push(cuboid((lx - 0.03, lx + 0.03), -0.7, (lz - 0.03, lz + 0.03)));
        }
        merge(&parts)
    }

    pub(crate) fn merge(parts: &[Mesh]) -> Mesh {
        let (mut p, mut t) = (vec![], vec![]);
        for m in parts {
            let base = p.len() as u32;
            p.extend_from_slice(m.positions());
            t.extend(m.triangles().iter().map(|tri| tri.map(|i| i + base)));
        }
        Mesh::new(p, t, vec![], vec![]).unwrap()
    }

    /// A closed n-gon prism of radius r and height h (a cylinder when n is large).
    pub(crate) fn prism(n: u32, r: Real, h: Real) -> Mesh {
        let mut p = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, h, 0.0)];
        for i in 0..n {
            let a = TAU * i as Real / n as Real;
            let (s, c) = (crate::geometry::det::sin(a), crate::geometry::det::cos(a));
            p.push(Point3::new(r * c, 0.0, r * s));
            p.push(Point3::new(r * c, h, r * s));
        }
        let mut t = vec![];
        for i in 0..n {
            let (a0, a1) = (2 + 2 * i, 2 + 2 * ((i + 1) % n));
            t.extend([
                [0, a0, a1],
                [1, a1 + 1, a0 + 1],
                [a0, a0 + 1, a1 + 1],
                [a0, a1 + 1, a1],
            ]);
        }
        Mesh::new(p, t, vec![], vec![]).unwrap()
    }

    #[test]
    fn shapes_get_their_symmetry() {
        assert_eq!(
            detect_symmetry(&square_table(0.8)).kind,
            SymmetryKind::Discrete(4)
        );
        assert_eq!(
            detect_symmetry(&cuboid((-0.6, 0.6), 0.4, (-0.3, 0.3))).kind,
            SymmetryKind::Discrete(2)
        );
        assert_eq!(
            detect_symmetry(&prism(64, 0.4, 0.7)).kind,
            SymmetryKind::Continuous
        );
        assert_eq!(
            detect_symmetry(&prism(48, 0.4, 0.7)).kind,
            SymmetryKind::Continuous
        );
        assert_eq!(
            detect_symmetry(&prism(6, 0.4, 0.7)).kind,
            SymmetryKind::Discrete(6)
        );
        assert_eq!(
            detect_symmetry(&prism(8, 0.4, 0.7)).kind,
            SymmetryKind::Discrete(8)
        );
        assert_eq!(
            detect_symmetry(&prism(3, 0.4, 0.7)).kind,
            SymmetryKind::Discrete(3)
        );
        assert_eq!(
            detect_symmetry(&prism(5, 0.4, 0.7)).kind,
            SymmetryKind::None
        );
        // A square table with one leg moved has no symmetry left.
        let mut lopsided = square_table(0.8).positions().to_vec();
        let last = lopsided.len() - 1;
        lopsided[last].x += 0.05;
        let m = Mesh::new(
            lopsided,
            square_table(0.8).triangles().to_vec(),
            vec![],
            vec![],
        )
        .unwrap();
        assert_eq!(detect_symmetry(&m).kind, SymmetryKind::None);
        let s = detect_symmetry(&square_table(0.8));
        assert!((s.axis_x - 0.3).abs() < 1e-12 && (s.axis_z + 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_quarter_turn_of_a_square_table_is_zero_error_only_with_symmetry() {
        let table = square_table(0.8);
        let sym = detect_symmetry(&table);
        let truth = ModelToCamera::look_at(&crate::geometry::camera::Orbit::default());
        let turned = sym.turned(&truth, TAU / 4.0);
        let v = table.positions();
        let plain = pose_error(v, &turned, &truth);
        assert!(plain > 0.05, "{plain}");
        assert!(symmetric_pose_error(v, &sym, &turned, &truth) < 1e-12);
        // A turn by 30° is not an equivalent pose: symmetric error stays that of the 30° (or 60°) turn.
        let off = sym.turned(&truth, TAU / 12.0);
        let s = symmetric_pose_error(v, &sym, &off, &truth);
        assert!(
            s > 0.01 && (s - pose_error(v, &off, &truth)).abs() < 1e-12,
            "{s}"
        );
    }

    #[test]
    fn continuous_symmetry_finds_the_best_turn() {
        let drum = prism(64, 0.4, 0.7);
        let sym = VerticalSymmetry::about_centre_of(&drum, SymmetryKind::Continuous);
        let truth = ModelToCamera::look_at(&crate::geometry::camera::Orbit::default());
        // Turned by 1.234 rad and shifted by 1 cm: the best equivalent pose only keeps the shift.
        let mut est = sym.turned(&truth, 1.234);
        est.translation.x += 0.01;
        let shift_only = ModelToCamera {
            translation: truth.translation + Vector3::new(0.01, 0.0, 0.0),
            ..truth
        };
        let expected = pose_error(drum.positions(), &shift_only, &truth);
        let got = symmetric_pose_error(drum.positions(), &sym, &est, &truth);
        assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
        assert!(pose_error(drum.positions(), &est, &truth) > 10.0 * expected);
    }

    #[test]
    fn sidecars() {
        assert_eq!(
            read_symmetry_sidecar(br#"{"about": "y", "order": 4}"#, "s.json"),
            Ok(SymmetryKind::Discrete(4))
        );
        assert_eq!(
            read_symmetry_sidecar(br#"{"about": "y", "order": 1}"#, "s.json"),
            Ok(SymmetryKind::None)
        );
        assert_eq!(
            read_symmetry_sidecar(br#"{"about": "y", "order": "continuous"}"#, "s.json"),
            Ok(SymmetryKind::Continuous)
        );
        let e = read_symmetry_sidecar(br#"{"about": "x", "order": 2}"#, "lack.symmetry.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lack.symmetry.json") && e.contains("\"y\""),
            "{e}"
        );
        assert!(read_symmetry_sidecar(br#"{"about": "y", "order": 0}"#, "s.json").is_err());
        assert!(read_symmetry_sidecar(br#"{"about": "y", "order": "lots"}"#, "s.json").is_err());
    }
}
