//! Closed solids for building furniture in code: boxes, chamfered ("bevelled") boxes, general
//! hexahedra (tapered or splayed legs), cylinders along any axis, chamfered discs, and boxes made
//! of panels; plus [`PartsBuilder`], which assembles named solids into a [`Mesh`] with one part
//! per name.
//!
//! Every solid here is convex (a box made of panels is several convex solids), so its faces are
//! oriented outward by one rule: a face's Newell normal must point away from the solid's vertex
//! centroid. Triangles are then counter-clockwise seen from outside (glTF's winding), every edge is
//! shared by exactly two triangles in opposite directions, and the signed volume is positive.
//! Hand-written (rather than a CSG or mesh crate) because a few dozen lines of convex polytopes
//! cover furniture made of boards and rods, with no dependency and bit-identical output on wasm.

use crate::geometry::{Point3, Real, Vector3, det};
use crate::model::mesh::{Mesh, MeshError};

/// A closed, outward-oriented triangle surface in the model frame (metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Solid {
    /// A convex solid from its vertices and its faces (each a convex polygon, vertices in cyclic
    /// order, either direction): each face is turned to face away from the vertex centroid, then
    /// fanned into triangles.
    fn convex(positions: Vec<Point3>, faces: &[Vec<u32>]) -> Self {
        let n = positions.len().max(1) as Real;
        let centre = Point3::from(positions.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n);
        let mut triangles = Vec::new();
        for face in faces {
            let corners: Vec<Point3> = face.iter().map(|&i| positions[i as usize]).collect();
            // Newell's normal: robust for any planar (or nearly planar) polygon.
            let mut normal = Vector3::zeros();
            for (k, a) in corners.iter().enumerate() {
                let b = corners[(k + 1) % corners.len()];
                normal += a.coords.cross(&b.coords);
            }
            let face_centre =
                corners.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / corners.len() as Real;
            let outward = normal.dot(&(face_centre - centre.coords)) > 0.0;
            let ordered: Vec<u32> = if outward {
                face.clone()
            } else {
                face.iter().rev().copied().collect()
            };
            for k in 1..ordered.len().saturating_sub(1) {
                triangles.push([ordered[0], ordered[k], ordered[k + 1]]);
            }
        }
        Self {
            positions,
            triangles,
        }
    }
}

/// The corner of a box with index bits (x, y, z) = (bit 0, bit 1, bit 2); 0 = min side, 1 = max.
fn corner(min: &Point3, max: &Point3, k: usize) -> Point3 {
    Point3::new(
        if k & 1 == 0 { min.x } else { max.x },
        if k & 2 == 0 { min.y } else { max.y },
        if k & 4 == 0 { min.z } else { max.z },
    )
}

/// The six quads of a hexahedron whose corners are indexed as in [`corner`].
fn hexahedron_faces() -> Vec<Vec<u32>> {
    vec![
        vec![0, 2, 6, 4], // x min
        vec![1, 3, 7, 5], // x max
        vec![0, 1, 5, 4], // y min
        vec![2, 3, 7, 6], // y max
        vec![0, 1, 3, 2], // z min
        vec![4, 5, 7, 6], // z max
    ]
}

/// An axis-aligned box from its smallest to its largest corner: 8 vertices, 12 triangles.
pub fn cuboid(min: Point3, max: Point3) -> Solid {
    hexahedron(std::array::from_fn(|k| corner(&min, &max, k)))
}

/// A hexahedron with planar (or nearly planar) faces from its 8 corners, indexed by bits
/// (bit 0: −x/+x side, bit 1: bottom/top, bit 2: back/front), e.g. a tapered or splayed leg.
/// It must be convex. 12 triangles.
pub fn hexahedron(corners: [Point3; 8]) -> Solid {
    Solid::convex(corners.to_vec(), &hexahedron_faces())
}

/// An axis-aligned box with every edge chamfered by `bevel` metres (a 45° bevel, the cheap stand-in
/// for a rounded edge): 24 vertices, 44 triangles. `bevel` is clamped to under half the
/// smallest side.
pub fn bevelled_cuboid(min: Point3, max: Point3, bevel: Real) -> Solid {
    let size = max - min;
    let r = bevel.clamp(0.0, 0.49 * size.x.min(size.y).min(size.z));
    // Vertex (k, a): at corner k, on the face normal to axis a (full extent along a, inset by r
    // along the two other axes).
    let index = |k: usize, a: usize| (3 * k + a) as u32;
    let mut positions = Vec::with_capacity(24);
    for k in 0..8 {
        let c = corner(&min, &max, k);
        for a in 0..3 {
            let mut p = c;
            for b in 0..3 {
                if b != a {
                    let inward = if k & (1 << b) == 0 { r } else { -r };
                    p[b] += inward;
                }
            }
            positions.push(p);
        }
    }
    let mut faces = Vec::with_capacity(26);
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in 0..2 {
            // The face normal to axis a on this side.
            let k = |u: usize, v: usize| (side << a) | (u << b) | (v << c);
            faces.push(vec![
                index(k(0, 0), a),
                index(k(1, 0), a),
                index(k(1, 1), a),
                index(k(0, 1), a),
            ]);
            // The edges along axis a, between the faces normal to b and to c.
            let sb = side;
            for sc in 0..2 {
                let k0 = (sb << b) | (sc << c);
                let k1 = k0 | (1 << a);
                faces.push(vec![index(k0, b), index(k1, b), index(k1, c), index(k0, c)]);
            }
        }
    }
    for k in 0..8 {
        faces.push(vec![index(k, 0), index(k, 1), index(k, 2)]);
    }
    Solid::convex(positions, &faces)
}

/// Two unit vectors perpendicular to `axis` and to each other, the first as close to +x as
/// possible (so a vertical rod's segment 0 points along +x, like [`cylinder_y`]).
fn frame(axis: &Vector3) -> (Vector3, Vector3) {
    let d = axis.normalize();
    let mut u = Vector3::x() - d * d.x;
    if u.norm() < 1e-6 {
        u = Vector3::z() - d * d.z;
    }
    let u = u.normalize();
    (u, d.cross(&u))
}

/// A ring of `n` points of radius `r` around `centre`, in the plane spanned by `u` and `v`,
/// starting along `u`.
fn ring(centre: &Point3, u: &Vector3, v: &Vector3, r: Real, n: usize) -> Vec<Point3> {
    (0..n)
        .map(|k| {
            let angle = std::f64::consts::TAU * k as Real / n as Real;
            centre + u * (r * det::cos(angle)) + v * (r * det::sin(angle))
        })
        .collect()
}

/// A solid of stacked rings of equal size `n` (a prism, a frustum, a chamfered disc): the first
/// and last ring are closed by flat caps. 4n − 4 triangles for two rings.
fn stacked_rings(rings: Vec<Vec<Point3>>, n: usize) -> Solid {
    let levels = rings.len();
    let positions: Vec<Point3> = rings.into_iter().flatten().collect();
    let at = |level: usize, k: usize| (level * n + k % n) as u32;
    let mut faces = vec![
        (0..n).map(|k| at(0, k)).collect::<Vec<_>>(),
        (0..n).map(|k| at(levels - 1, k)).collect(),
    ];
    for level in 0..levels - 1 {
        for k in 0..n {
            faces.push(vec![
                at(level, k),
                at(level, k + 1),
                at(level + 1, k + 1),
                at(level + 1, k),
            ]);
        }
    }
    Solid::convex(positions, &faces)
}

/// A round rod from `a` to `b` (centres of its end caps) of radius `r` with `n` ≥ 3 segments:
/// 4n − 4 triangles.
pub fn rod(a: Point3, b: Point3, r: Real, n: usize) -> Solid {
    let n = n.max(3);
    let (u, v) = frame(&(b - a));
    stacked_rings(vec![ring(&a, &u, &v, r, n), ring(&b, &u, &v, r, n)], n)
}

/// A vertical cylinder of radius `r` standing on (x, y0, z) up to height y1, `n` ≥ 3 segments,
/// segment 0 along +x: with n a multiple of 4 its bounding box is exactly ±r in x and z.
pub fn cylinder_y(x: Real, z: Real, y0: Real, y1: Real, r: Real, n: usize) -> Solid {
    rod(Point3::new(x, y0, z), Point3::new(x, y1, z), r, n)
}

/// A flat round top or seat: a vertical disc of radius `r` from y0 to y1 centred on (x, z), both
/// rims chamfered by `bevel`: 8n − 4 triangles.
pub fn bevelled_disc(
    x: Real,
    z: Real,
    y0: Real,
    y1: Real,
    r: Real,
    bevel: Real,
    n: usize,
) -> Solid {
    let n = n.max(3);
    let b = bevel.clamp(0.0, 0.49 * (y1 - y0).min(r));
    let (u, v) = (Vector3::x(), Vector3::z());
    let at = |y: Real| Point3::new(x, y, z);
    stacked_rings(
        vec![
            ring(&at(y0), &u, &v, r - b, n),
            ring(&at(y0 + b), &u, &v, r, n),
            ring(&at(y1 - b), &u, &v, r, n),
            ring(&at(y1), &u, &v, r - b, n),
        ],
        n,
    )
}

/// Which side of a [`panel_box`] is left open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Open {
    /// No top panel (a drawer).
    Top,
    /// No front panel (a cabinet or a shelf unit).
    Front,
}

/// A box of boards of thickness `t` filling min..max, one side left open: named panels that do
/// not overlap (sides full height and depth, top and bottom between the sides, back between them).
pub fn panel_box(min: Point3, max: Point3, t: Real, open: Open) -> Vec<(&'static str, Solid)> {
    let p = Point3::new;
    let mut panels = vec![
        ("left", cuboid(min, p(min.x + t, max.y, max.z))),
        ("right", cuboid(p(max.x - t, min.y, min.z), max)),
        (
            "bottom",
            cuboid(p(min.x + t, min.y, min.z), p(max.x - t, min.y + t, max.z)),
        ),
    ];
    let back_top = match open {
        Open::Top => max.y,
        Open::Front => max.y - t,
    };
    panels.push((
        "back",
        cuboid(
            p(min.x + t, min.y + t, min.z),
            p(max.x - t, back_top, min.z + t),
        ),
    ));
    match open {
        Open::Top => panels.push((
            "front",
            cuboid(
                p(min.x + t, min.y + t, max.z - t),
                p(max.x - t, max.y, max.z),
            ),
        )),
        Open::Front => panels.push((
            "top",
            cuboid(p(min.x + t, max.y - t, min.z), p(max.x - t, max.y, max.z)),
        )),
    }
    panels
}

/// Collects named solids into one [`Mesh`], one part per name (in the order first added).
#[derive(Debug, Default)]
pub struct PartsBuilder {
    positions: Vec<Point3>,
    triangles: Vec<[u32; 3]>,
    triangle_parts: Vec<u32>,
    part_names: Vec<String>,
}

impl PartsBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a part made of `solids` (each closed on its own).
    pub fn part(
        &mut self,
        name: impl Into<String>,
        solids: impl IntoIterator<Item = Solid>,
    ) -> &mut Self {
        let part = self.part_names.len() as u32;
        self.part_names.push(name.into());
        for solid in solids {
            let base = self.positions.len() as u32;
            self.positions.extend(solid.positions);
            for t in solid.triangles {
                self.triangles.push(t.map(|i| i + base));
                self.triangle_parts.push(part);
            }
        }
        self
    }

    /// The mesh (fails only when no part has a triangle).
    pub fn build(self) -> Result<Mesh, MeshError> {
        Mesh::new(
            self.positions,
            self.triangles,
            self.triangle_parts,
            self.part_names,
        )
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Checks a surface is closed and consistently oriented: every directed edge (by vertex index)
    /// occurs exactly once and its reverse exactly once. By index, not by position: boards of one
    /// part may touch along an edge (a drawer's panels), each closed on its own. Returns a
    /// sentence on failure.
    pub(crate) fn check_closed(positions: &[Point3], triangles: &[[u32; 3]]) -> Result<(), String> {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for t in triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &directed {
            let (pa, pb) = (positions[a as usize], positions[b as usize]);
            if a == b || pa == pb {
                return Err(format!("edge {pa}→{pb} has zero length"));
            }
            if count != 1 {
                return Err(format!(
                    "edge {pa}→{pb} is used {count} times in one direction"
                ));
            }
            if directed.get(&(b, a)) != Some(&1) {
                return Err(format!("edge {pa}→{pb} has no opposite half-edge"));
            }
        }
        Ok(())
    }

    /// Signed volume by the divergence theorem: Σ a·(b×c)/6.
    pub(crate) fn signed_volume(positions: &[Point3], triangles: &[[u32; 3]]) -> Real {
        triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    fn check(solid: &Solid, volume: Real, tolerance: Real) {
        check_closed(&solid.positions, &solid.triangles).unwrap();
        let v = signed_volume(&solid.positions, &solid.triangles);
        assert!(
            (v - volume).abs() <= tolerance * volume,
            "volume {v} vs {volume}"
        );
    }

    #[test]
    fn a_box_is_closed_outward_and_has_its_volume() {
        let s = cuboid(Point3::new(-1.0, 0.0, 2.0), Point3::new(1.0, 0.5, 3.0));
        assert_eq!(s.triangles.len(), 12);
        check(&s, 2.0 * 0.5 * 1.0, 1e-12);
    }

    #[test]
    fn a_bevelled_box_loses_its_edges_and_corners() {
        let (x, y, z, r) = (1.0, 0.5, 0.25, 0.05);
        let s = bevelled_cuboid(Point3::origin(), Point3::new(x, y, z), r);
        assert_eq!((s.positions.len(), s.triangles.len()), (24, 44));
        // Inclusion–exclusion: each edge away from the corners loses a prism of cross-section r²/2;
        // in each corner cube of side r the kept part is the simplex (r−u)+(r−v)+(r−w) ≤ r,
        // of volume r³/6, so each corner loses 5r³/6.
        let edges = 4.0 * (r * r / 2.0) * ((x - 2.0 * r) + (y - 2.0 * r) + (z - 2.0 * r));
        let corners = 8.0 * (r * r * r - r * r * r / 6.0);
        check(&s, x * y * z - edges - corners, 1e-12);
    }

    #[test]
    fn a_rod_approaches_a_cylinder() {
        let n = 64;
        let s = rod(
            Point3::new(0.1, 0.2, 0.3),
            Point3::new(0.5, 1.2, -0.1),
            0.02,
            n,
        );
        assert_eq!(s.triangles.len(), 4 * n - 4);
        let len = (0.4f64 * 0.4 + 1.0 + 0.4 * 0.4).sqrt();
        // Inscribed n-gon area: n/2 · r² · sin(2π/n).
        let area = n as Real / 2.0 * 0.02 * 0.02 * (std::f64::consts::TAU / n as Real).sin();
        check(&s, area * len, 1e-9);
    }

    #[test]
    fn a_bevelled_disc_is_closed_and_exact_at_the_axes() {
        let s = bevelled_disc(0.0, 0.0, 0.4, 0.45, 0.2, 0.01, 32);
        check_closed(&s.positions, &s.triangles).unwrap();
        assert!(signed_volume(&s.positions, &s.triangles) > 0.0);
        assert_eq!(s.triangles.len(), 8 * 32 - 4);
        let xs = s.positions.iter().map(|p| p.x);
        assert!((xs.clone().fold(Real::MIN, Real::max) - 0.2).abs() < 1e-12);
        let zs = s.positions.iter().map(|p| p.z);
        assert!((zs.fold(Real::MAX, Real::min) + 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_panel_box_is_five_closed_boards_that_do_not_overlap() {
        let (min, max, t) = (Point3::new(0.0, 0.0, 0.0), Point3::new(0.4, 0.3, 0.5), 0.02);
        for open in [Open::Top, Open::Front] {
            let panels = panel_box(min, max, t, open);
            assert_eq!(panels.len(), 5);
            let mut volume = 0.0;
            for (_, s) in &panels {
                check_closed(&s.positions, &s.triangles).unwrap();
                volume += signed_volume(&s.positions, &s.triangles);
            }
            // The outer box minus the open interior (which reaches through the open side).
            let inner = match open {
                Open::Top => (0.4 - 2.0 * t) * (0.3 - t) * (0.5 - 2.0 * t),
                Open::Front => (0.4 - 2.0 * t) * (0.3 - 2.0 * t) * (0.5 - t),
            };
            assert!(
                (volume - (0.4 * 0.3 * 0.5 - inner)).abs() < 1e-12,
                "{open:?}: {volume}"
            );
        }
    }
}
