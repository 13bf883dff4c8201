//! The IKEA-size model catalog: furniture built in code from boards, rods and discs
//! ([`crate::model::shapes`]), with the outer dimensions of the products the paper's dataset
//! is about (Lim, Pirsiavash, Torralba, "Parsing IKEA Objects: Fine Pose Estimation", ICCV 2013).
//!
//! Conventions (those of [`crate::model::mesh`]): metres, +Y up, resting on y = 0, centred in
//! x and z, the front facing +Z. Each board or rod is a named part (a part id of the [`Mesh`], a
//! glTF node once written). Outer dimensions follow the product sheets as listed on each model;
//! inner details (board thicknesses, shelf heights, leg insets) are plausible guesses, not
//! measurements. The models differ in structure on purpose, and some repeat a part many times
//! (BILLY's shelves, MALM's slats, KALLAX's cubbies): the repetition that makes a part-based
//! detector confuse one shelf with the next, the failure mode the paper reports.

use crate::geometry::{Point3, Real, det};
use crate::model::mesh::Mesh;
use crate::model::shapes::{
    Open, PartsBuilder, Solid, bevelled_cuboid, bevelled_disc, cuboid, cylinder_y, hexahedron,
    panel_box, rod,
};

/// One catalog model.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogModel {
    /// File stem, e.g. `"lack"` (written as `lack.glb`).
    pub name: &'static str,
    /// What it is, e.g. `"LACK side table"`.
    pub title: &'static str,
    /// The model: metres, +Y up, on y = 0, centred in x and z, one part per board or rod.
    pub mesh: Mesh,
}

/// The outer size (x = width, y = height, z = depth) in metres that each catalog model is built
/// to, by name; the tests hold the meshes to it within 1 cm.
pub const DIMENSIONS: &[(&str, [Real; 3])] = &[
    ("lack", [0.55, 0.45, 0.55]),
    ("billy", [0.80, 2.02, 0.28]),
    ("kallax", [0.77, 1.47, 0.39]),
    ("malm", [1.56, 1.00, 2.09]),
    ("micke", [1.05, 0.75, 0.50]),
    ("frosta", [0.35, 0.45, 0.35]),
    ("ivar_chair", [0.43, 0.89, 0.50]),
    ("lisabo_round", [0.88, 0.74, 0.88]),
    ("linnmon", [1.00, 0.74, 0.60]),
];

/// Every catalog model, in a fixed order.
pub fn catalog() -> Vec<CatalogModel> {
    BUILDERS
        .iter()
        .map(|&(name, title, build)| CatalogModel {
            name,
            title,
            mesh: finish(name, build()),
        })
        .collect()
}

/// The catalog model with this file stem (`"lack"`, `"billy"`, ...), if there is one.
pub fn by_name(name: &str) -> Option<CatalogModel> {
    BUILDERS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(name, title, build)| CatalogModel {
            name,
            title,
            mesh: finish(name, build()),
        })
}

type Builder = fn() -> PartsBuilder;

const BUILDERS: &[(&str, &str, Builder)] = &[
    ("lack", "LACK side table", lack),
    ("billy", "BILLY bookcase", billy),
    ("kallax", "KALLAX shelving unit 2x4", kallax),
    ("malm", "MALM bed frame, high, 140x200", malm),
    ("micke", "MICKE desk", micke),
    ("frosta", "FROSTA stool", frosta),
    ("ivar_chair", "IVAR chair", ivar_chair),
    ("lisabo_round", "LISABO-like round table", lisabo_round),
    ("linnmon", "LINNMON / ADILS table", linnmon),
];

/// The catalog's geometry is fixed at compile time and every builder adds boards, so
/// [`PartsBuilder::build`] (which fails only without triangles) cannot fail here; the tests
/// build every model.
fn finish(name: &str, parts: PartsBuilder) -> Mesh {
    match parts.build() {
        Ok(mesh) => mesh,
        Err(e) => unreachable!("catalog model {name} is built from boards, yet: {e}"),
    }
}

fn p(x: Real, y: Real, z: Real) -> Point3 {
    Point3::new(x, y, z)
}

/// A box from x0..x1, y0..y1, z0..z1.
fn board(x: [Real; 2], y: [Real; 2], z: [Real; 2]) -> Solid {
    cuboid(p(x[0], y[0], z[0]), p(x[1], y[1], z[1]))
}

/// A box with chamfered edges.
fn bevelled(x: [Real; 2], y: [Real; 2], z: [Real; 2], bevel: Real) -> Solid {
    bevelled_cuboid(p(x[0], y[0], z[0]), p(x[1], y[1], z[1]), bevel)
}

/// LACK side table, 55 × 55 × 45 cm: a 5 cm top (slightly rounded edges) on four 5 cm square
/// legs flush with its corners.
fn lack() -> PartsBuilder {
    let (h, top, leg) = (0.275, 0.05, 0.05);
    let mut b = PartsBuilder::new();
    b.part(
        "top",
        [bevelled([-h, h], [0.45 - top, 0.45], [-h, h], 0.003)],
    );
    for (name, sx, sz) in [
        ("leg back left", -1.0, -1.0),
        ("leg back right", 1.0, -1.0),
        ("leg front left", -1.0, 1.0),
        ("leg front right", 1.0, 1.0),
    ] {
        let x = if sx < 0.0 {
            [-h, -h + leg]
        } else {
            [h - leg, h]
        };
        let z = if sz < 0.0 {
            [-h, -h + leg]
        } else {
            [h - leg, h]
        };
        b.part(name, [board(x, [0.0, 0.45 - top], z)]);
    }
    b
}

/// BILLY bookcase, 80 × 28 × 202 cm: two sides, top, bottom board over a recessed plinth, a
/// hardboard back, and five evenly spaced shelves set back from the front edge.
fn billy() -> PartsBuilder {
    let (w, d, h, t) = (0.40, 0.14, 2.02, 0.016);
    let inner = [-w + t, w - t];
    let plinth = 0.065;
    let back = 0.003;
    let mut b = PartsBuilder::new();
    b.part("side left", [board([-w, -w + t], [0.0, h], [-d, d])]);
    b.part("side right", [board([w - t, w], [0.0, h], [-d, d])]);
    b.part("top", [board(inner, [h - t, h], [-d, d])]);
    b.part(
        "plinth",
        [board(inner, [0.0, plinth], [d - 0.035, d - 0.015])],
    );
    b.part(
        "bottom",
        [board(inner, [plinth, plinth + t], [-d + back, d])],
    );
    b.part(
        "back panel",
        [board(inner, [plinth, h - t], [-d, -d + back])],
    );
    // Five shelves splitting the space between bottom and top into six equal openings.
    let (low, high) = (plinth + t, h - t);
    let gap = (high - low - 5.0 * t) / 6.0;
    for k in 0..5 {
        let y0 = low + gap * (k + 1) as Real + t * k as Real;
        b.part(
            format!("shelf {}", k + 1),
            [board(inner, [y0, y0 + t], [-d + back, d - 0.02])],
        );
    }
    b
}

/// KALLAX shelving unit 2 × 4, 77 × 39 × 147 cm: a thick outer frame (4 cm boards, rounded edges)
/// around 2 columns × 4 rows of cubbies (about 33.7 cm square) split by 1.5 cm boards; no back.
fn kallax() -> PartsBuilder {
    let (w, d, h, o, i) = (0.385, 0.195, 1.47, 0.04, 0.015);
    let bevel = 0.003;
    let mut b = PartsBuilder::new();
    b.part(
        "side left",
        [bevelled([-w, -w + o], [0.0, h], [-d, d], bevel)],
    );
    b.part(
        "side right",
        [bevelled([w - o, w], [0.0, h], [-d, d], bevel)],
    );
    b.part(
        "top",
        [bevelled([-w + o, w - o], [h - o, h], [-d, d], bevel)],
    );
    b.part(
        "bottom",
        [bevelled([-w + o, w - o], [0.0, o], [-d, d], bevel)],
    );
    let cubby = (h - 2.0 * o - 3.0 * i) / 4.0;
    let row_bottom = |k: usize| o + k as Real * (cubby + i);
    for k in 1..4 {
        let y0 = row_bottom(k) - i;
        b.part(
            format!("shelf {k}"),
            [board([-w + o, w - o], [y0, y0 + i], [-d, d])],
        );
    }
    for k in 0..4 {
        let y0 = row_bottom(k);
        b.part(
            format!("divider {}", k + 1),
            [board([-i / 2.0, i / 2.0], [y0, y0 + cubby], [-d, d])],
        );
    }
    b
}

/// MALM bed frame, high, for a 140 × 200 cm mattress: 156 × 209 cm, headboard 100 cm, footboard
/// 38 cm, side rails, slat ledges, a centre beam on a support leg, and 17 slats.
fn malm() -> PartsBuilder {
    let (w, l, t) = (0.78, 1.045, 0.04);
    let bevel = 0.005;
    let rail = 0.02;
    let mut b = PartsBuilder::new();
    b.part(
        "headboard",
        [bevelled([-w, w], [0.0, 1.0], [-l, -l + t], bevel)],
    );
    b.part(
        "footboard",
        [bevelled([-w, w], [0.0, 0.38], [l - t, l], bevel)],
    );
    let inner_z = [-l + t, l - t];
    b.part(
        "side rail left",
        [bevelled([-w, -w + rail], [0.10, 0.38], inner_z, bevel)],
    );
    b.part(
        "side rail right",
        [bevelled([w - rail, w], [0.10, 0.38], inner_z, bevel)],
    );
    let ledge = 0.02;
    let (ly0, ly1) = (0.18, 0.22);
    b.part(
        "slat ledge left",
        [board([-w + rail, -w + rail + ledge], [ly0, ly1], inner_z)],
    );
    b.part(
        "slat ledge right",
        [board([w - rail - ledge, w - rail], [ly0, ly1], inner_z)],
    );
    b.part("centre beam", [board([-0.02, 0.02], [ly0, ly1], inner_z)]);
    b.part(
        "centre leg",
        [board([-0.02, 0.02], [0.0, ly0], [-0.02, 0.02])],
    );
    let slats = 17;
    let (first, last, width) = (-0.95, 0.95, 0.055);
    for k in 0..slats {
        let z = first + (last - first) * k as Real / (slats - 1) as Real;
        let x = [-w + rail, w - rail];
        b.part(
            format!("slat {}", k + 1),
            [board(
                x,
                [ly1, ly1 + 0.02],
                [z - width / 2.0, z + width / 2.0],
            )],
        );
    }
    b
}

/// MICKE desk, 105 × 50 × 75 cm: a top on a side panel (left) and a drawer unit (right) with a
/// drawer (a box of panels behind its front), an open compartment, a plinth, and a modesty panel.
fn micke() -> PartsBuilder {
    let (w, d, h, t) = (0.525, 0.25, 0.75, 0.018);
    let top = 0.03;
    let under = h - top;
    let unit = [0.175, w];
    let mut b = PartsBuilder::new();
    b.part("top", [bevelled([-w, w], [under, h], [-d, d], 0.002)]);
    b.part("side panel", [board([-w, -w + t], [0.0, under], [-d, d])]);
    b.part(
        "unit side outer",
        [board([w - t, w], [0.0, under], [-d, d])],
    );
    b.part(
        "unit side inner",
        [board([unit[0], unit[0] + t], [0.0, under], [-d, d])],
    );
    let inside = [unit[0] + t, w - t];
    let plinth = 0.04;
    b.part(
        "unit plinth",
        [board(inside, [0.0, plinth], [d - 0.02, d - 0.002])],
    );
    b.part(
        "unit bottom",
        [board(inside, [plinth, plinth + t], [-d + 0.012, d])],
    );
    b.part(
        "unit shelf",
        [board(inside, [0.40, 0.40 + t], [-d + 0.012, d - 0.01])],
    );
    b.part(
        "unit back",
        [board(inside, [plinth + t, under], [-d, -d + 0.012])],
    );
    b.part(
        "modesty panel",
        [board([-w + t, unit[0]], [0.40, under], [-d, -d + t])],
    );
    // The drawer: a 3 mm gap all round its front, the front 2 mm behind the carcass edge.
    let (fy0, fy1) = (0.40 + t + 0.003, under - 0.003);
    let front = [inside[0] + 0.003, inside[1] - 0.003];
    b.part(
        "drawer front",
        [board(front, [fy0, fy1], [d - 0.002 - t, d - 0.002])],
    );
    let body = panel_box(
        p(inside[0] + 0.01, fy0 + 0.01, -d + 0.03),
        p(inside[1] - 0.01, fy1 - 0.02, d - 0.002 - t),
        0.012,
        Open::Top,
    );
    b.part("drawer body", body.into_iter().map(|(_, s)| s));
    b
}

/// FROSTA stool, seat Ø 35 cm, 45 cm high: a round seat with rounded rims on four splayed legs
/// (flat strips) joined by four footrest rails.
fn frosta() -> PartsBuilder {
    let (r, h, seat) = (0.175, 0.45, 0.02);
    let under = h - seat;
    let mut b = PartsBuilder::new();
    b.part("seat", [bevelled_disc(0.0, 0.0, under, h, r, 0.006, 48)]);
    let (top_radius, foot_radius, wide, thick) = (0.10, 0.145, 0.045, 0.016);
    // The leg centre line at height y, at angle `a` about the vertical axis.
    let centre = |a: Real, y: Real| {
        let radius = foot_radius + (top_radius - foot_radius) * y / under;
        p(radius * det::cos(a), y, radius * det::sin(a))
    };
    let angles: Vec<Real> = (0..4)
        .map(|k| std::f64::consts::FRAC_PI_4 + std::f64::consts::FRAC_PI_2 * k as Real)
        .collect();
    for (k, &a) in angles.iter().enumerate() {
        let (radial, tangent) = ((det::cos(a), det::sin(a)), (-det::sin(a), det::cos(a)));
        // Corner bits: 0 = −tangent/+tangent, 1 = foot/top, 2 = inner/outer face.
        let corners: [Point3; 8] = std::array::from_fn(|bits| {
            let y = if bits & 2 == 0 { 0.0 } else { under };
            let c = centre(a, y);
            let s_t = if bits & 1 == 0 {
                -wide / 2.0
            } else {
                wide / 2.0
            };
            let s_r = if bits & 4 == 0 {
                -thick / 2.0
            } else {
                thick / 2.0
            };
            p(
                c.x + s_t * tangent.0 + s_r * radial.0,
                y,
                c.z + s_t * tangent.1 + s_r * radial.1,
            )
        });
        b.part(format!("leg {}", k + 1), [hexahedron(corners)]);
    }
    let rail_y = 0.17;
    for k in 0..4 {
        let (a0, a1) = (angles[k], angles[(k + 1) % 4]);
        b.part(
            format!("footrest {}", k + 1),
            [rod(centre(a0, rail_y), centre(a1, rail_y), 0.009, 12)],
        );
    }
    b
}

/// IVAR chair (solid pine), 43 × 50 × 89 cm, seat at 45 cm: square legs, the back legs running up
/// as posts carrying two back slats, a seat board, aprons under the seat, low side stretchers.
fn ivar_chair() -> PartsBuilder {
    let (w, d, h, leg) = (0.215, 0.25, 0.89, 0.035);
    let (seat0, seat1) = (0.43, 0.45);
    let mut b = PartsBuilder::new();
    b.part(
        "leg front left",
        [board([-w, -w + leg], [0.0, seat0], [d - leg, d])],
    );
    b.part(
        "leg front right",
        [board([w - leg, w], [0.0, seat0], [d - leg, d])],
    );
    b.part(
        "post back left",
        [board([-w, -w + leg], [0.0, h], [-d, -d + leg])],
    );
    b.part(
        "post back right",
        [board([w - leg, w], [0.0, h], [-d, -d + leg])],
    );
    b.part(
        "seat",
        [bevelled([-w, w], [seat0, seat1], [-d + leg, d], 0.004)],
    );
    let between = [-w + leg, w - leg];
    let slat_z = [-d + 0.008, -d + 0.026];
    b.part("back slat low", [board(between, [0.62, 0.70], slat_z)]);
    b.part("back slat high", [board(between, [0.78, 0.86], slat_z)]);
    b.part(
        "apron front",
        [board(between, [0.36, seat0], [d - 0.028, d - 0.008])],
    );
    b.part("apron back", [board(between, [0.36, seat0], slat_z)]);
    let side_z = [-d + leg, d - leg];
    b.part(
        "stretcher left",
        [board([-w + 0.006, -w + 0.029], [0.12, 0.15], side_z)],
    );
    b.part(
        "stretcher right",
        [board([w - 0.029, w - 0.006], [0.12, 0.15], side_z)],
    );
    b
}

/// A round dining table like LISABO, Ø 88 cm, 74 cm high: a round top with rounded rims on four
/// tapered, splayed legs joined by a square apron under the top.
fn lisabo_round() -> PartsBuilder {
    let (r, h, top) = (0.44, 0.74, 0.025);
    let under = h - top;
    let mut b = PartsBuilder::new();
    b.part("top", [bevelled_disc(0.0, 0.0, under, h, r, 0.008, 64)]);
    // Legs on the diagonals: top square 4.5 cm at 0.19 m from the axis in x and z, foot square
    // 3 cm at 0.23 m (splayed outward).
    let (top_off, foot_off, top_half, foot_half) = (0.19, 0.23, 0.0225, 0.015);
    for (k, (sx, sz)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        let corners: [Point3; 8] = std::array::from_fn(|bits| {
            let (y, off, half) = if bits & 2 == 0 {
                (0.0, foot_off, foot_half)
            } else {
                (under, top_off, top_half)
            };
            let dx = if bits & 1 == 0 { -half } else { half };
            let dz = if bits & 4 == 0 { -half } else { half };
            p(sx * off + dx, y, sz * off + dz)
        });
        b.part(format!("leg {}", k + 1), [hexahedron(corners)]);
    }
    let (a, t, ay0) = (top_off - top_half, 0.02, under - 0.08);
    b.part(
        "apron back",
        [board(
            [-a, a],
            [ay0, under],
            [-top_off - t / 2.0, -top_off + t / 2.0],
        )],
    );
    b.part(
        "apron front",
        [board(
            [-a, a],
            [ay0, under],
            [top_off - t / 2.0, top_off + t / 2.0],
        )],
    );
    b.part(
        "apron left",
        [board(
            [-top_off - t / 2.0, -top_off + t / 2.0],
            [ay0, under],
            [-a, a],
        )],
    );
    b.part(
        "apron right",
        [board(
            [top_off - t / 2.0, top_off + t / 2.0],
            [ay0, under],
            [-a, a],
        )],
    );
    b
}

/// LINNMON table top 100 × 60 cm on four ADILS legs (round, Ø 3.8 cm, each under a round
/// mounting plate), 74 cm high.
fn linnmon() -> PartsBuilder {
    let (w, d, h, top) = (0.50, 0.30, 0.74, 0.034);
    let under = h - top;
    let plate = 0.008;
    let inset = 0.055;
    let mut b = PartsBuilder::new();
    b.part("top", [bevelled([-w, w], [under, h], [-d, d], 0.002)]);
    for (name, sx, sz) in [
        ("back left", -1.0, -1.0),
        ("back right", 1.0, -1.0),
        ("front left", -1.0, 1.0),
        ("front right", 1.0, 1.0),
    ] {
        let (x, z) = (sx * (w - inset), sz * (d - inset));
        b.part(
            format!("leg {name}"),
            [cylinder_y(x, z, 0.0, under - plate, 0.019, 16)],
        );
        b.part(
            format!("plate {name}"),
            [cylinder_y(x, z, under - plate, under, 0.035, 16)],
        );
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::shapes::tests::{check_closed, signed_volume};

    #[test]
    fn every_model_has_its_product_dimensions_within_a_centimetre() {
        let models = catalog();
        assert_eq!(models.len(), DIMENSIONS.len());
        for m in &models {
            let want = DIMENSIONS
                .iter()
                .find(|(n, _)| *n == m.name)
                .map(|(_, s)| *s)
                .unwrap();
            let b = m.mesh.bounds();
            let size = b.size();
            for axis in 0..3 {
                assert!(
                    (size[axis] - want[axis]).abs() <= 0.01,
                    "{}: size {size:?} vs {want:?}",
                    m.name
                );
            }
            assert!(
                b.min.y.abs() < 1e-12,
                "{} does not rest on y = 0: {}",
                m.name,
                b.min.y
            );
            let c = b.centre();
            assert!(
                c.x.abs() < 1e-9 && c.z.abs() < 1e-9,
                "{} is not centred: {c:?}",
                m.name
            );
        }
    }

    #[test]
    fn lack_is_exactly_55_by_45_by_55() {
        let s = by_name("lack").unwrap().mesh.bounds().size();
        assert!(
            (s.x - 0.55).abs() < 1e-12 && (s.y - 0.45).abs() < 1e-12 && (s.z - 0.55).abs() < 1e-12,
            "{s:?}"
        );
    }

    #[test]
    fn every_part_is_closed_and_outward_facing() {
        for m in catalog() {
            let mesh = &m.mesh;
            for (part, name) in mesh.part_names().iter().enumerate() {
                let tris: Vec<[u32; 3]> = mesh
                    .triangles()
                    .iter()
                    .zip(mesh.triangle_parts())
                    .filter(|(_, p)| **p as usize == part)
                    .map(|(t, _)| *t)
                    .collect();
                assert!(!tris.is_empty(), "{}: part {name} is empty", m.name);
                check_closed(mesh.positions(), &tris)
                    .unwrap_or_else(|e| panic!("{} / {name}: {e}", m.name));
                let v = signed_volume(mesh.positions(), &tris);
                assert!(v > 0.0, "{} / {name}: signed volume {v}", m.name);
            }
            // No degenerate triangles (a viewer needs a normal for each).
            for t in 0..mesh.triangles().len() {
                assert!(
                    mesh.triangle_normal(t).norm() > 1e-10,
                    "{}: triangle {t} is degenerate",
                    m.name
                );
            }
        }
    }

    #[test]
    fn names_are_unique_and_found_and_sizes_are_moderate() {
        let models = catalog();
        for m in &models {
            assert_eq!(by_name(m.name).as_ref(), Some(m));
            assert_eq!(models.iter().filter(|o| o.name == m.name).count(), 1);
            let n = m.mesh.triangles().len();
            assert!((40..=5000).contains(&n), "{}: {n} triangles", m.name);
            assert!(m.mesh.size_note().is_none());
            let mut names = m.mesh.part_names().to_vec();
            names.sort();
            names.dedup();
            assert_eq!(
                names.len(),
                m.mesh.part_names().len(),
                "{}: duplicate part names",
                m.name
            );
        }
        assert!(by_name("poang").is_none());
        assert!(models.len() >= 9);
    }

    #[test]
    fn repeated_parts_are_congruent() {
        // BILLY's shelves and MALM's slats are the same board repeated: same size, other height.
        let billy = by_name("billy").unwrap().mesh;
        let size_of = |mesh: &Mesh, name: &str| {
            let part = mesh.part_names().iter().position(|n| n == name).unwrap() as u32;
            let pts: Vec<Point3> = mesh
                .triangles()
                .iter()
                .zip(mesh.triangle_parts())
                .filter(|(_, p)| **p == part)
                .flat_map(|(t, _)| t.map(|i| mesh.positions()[i as usize]))
                .collect();
            crate::model::mesh::Aabb::of_points(&pts).unwrap()
        };
        let (a, b) = (size_of(&billy, "shelf 1"), size_of(&billy, "shelf 5"));
        assert!((a.size() - b.size()).norm() < 1e-12);
        assert!(b.min.y - a.min.y > 1.2);
        let malm = by_name("malm").unwrap().mesh;
        assert_eq!(
            malm.part_names()
                .iter()
                .filter(|n| n.starts_with("slat ") && !n.contains("ledge"))
                .count(),
            17
        );
    }
}
