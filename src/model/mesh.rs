//! The triangle mesh every stage works on, in the model frame of the pose contract
//! ([`crate::geometry::camera`]): metres, +Y up, resting on y = 0 (for catalog models).
//!
//! A [`Mesh`] can only be built through [`Mesh::new`], which checks it once: finite positions,
//! indices in range, at least one triangle with area, at most [`TRIANGLE_CAP`] triangles.
//! Downstream code relies on that and does not re-check.

use crate::geometry::{Point3, Real, Vector3};

/// The most triangles a mesh may have (a browser tab must not be asked for more). Default: 2 000 000.
pub const TRIANGLE_CAP: usize = 2_000_000;

/// What is wrong with a mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no triangles at all.
    #[error("the model has no triangles")]
    NoTriangles,
    /// Every triangle has zero area.
    #[error("the model has {0} triangles but all of them have zero area")]
    AllDegenerate(usize),
    /// Too many triangles.
    #[error("the model has {count} triangles, more than the limit of {cap}")]
    TooManyTriangles {
        /// Triangles in the model.
        count: usize,
        /// The limit.
        cap: usize,
    },
    /// A vertex position is NaN or infinite.
    #[error("vertex {0} has a NaN or infinite coordinate")]
    NotFinite(usize),
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {index}, but there are only {vertices} vertices")]
    IndexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The bad index.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A triangle's part id has no part.
    #[error("triangle {0} belongs to part {1}, which does not exist")]
    BadPart(usize, u32),
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// The smallest corner.
    pub min: Point3,
    /// The largest corner.
    pub max: Point3,
}

impl Aabb {
    /// The box of a set of points (`None` when empty).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point3>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = *it.next()?;
        let mut b = Self {
            min: first,
            max: first,
        };
        for p in it {
            b.min = b.min.inf(p);
            b.max = b.max.sup(p);
        }
        Some(b)
    }
    /// Side lengths (x, y, z).
    pub fn size(&self) -> Vector3 {
        self.max - self.min
    }
    /// The centre.
    pub fn centre(&self) -> Point3 {
        nalgebra::center(&self.min, &self.max)
    }
    /// The eight corners.
    pub fn corners(&self) -> [Point3; 8] {
        let (a, b) = (self.min, self.max);
        std::array::from_fn(|i| {
            Point3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            )
        })
    }
}

/// A validated triangle mesh: positions in the model frame, triangles, and a part id per triangle
/// (one part per glTF node, or per catalog part).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    positions: Vec<Point3>,
    triangles: Vec<[u32; 3]>,
    triangle_parts: Vec<u32>,
    part_names: Vec<String>,
    bounds: Aabb,
    /// Per triangle, its side in a closed shell ([`super::shells`]): +1, −1, or 0 (none); found
    /// the first time it is asked for.
    sides: std::sync::OnceLock<Vec<i8>>,
}

impl Mesh {
    /// A checked mesh. `triangle_parts[i]` is the part of triangle i and indexes `part_names`.
    pub fn new(
        positions: Vec<Point3>,
        triangles: Vec<[u32; 3]>,
        triangle_parts: Vec<u32>,
        part_names: Vec<String>,
    ) -> Result<Self, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::NoTriangles);
        }
        if triangles.len() > TRIANGLE_CAP {
            return Err(MeshError::TooManyTriangles {
                count: triangles.len(),
                cap: TRIANGLE_CAP,
            });
        }
        if let Some(i) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(MeshError::NotFinite(i));
        }
        let n = positions.len();
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(MeshError::IndexOutOfRange {
                    triangle: t,
                    index,
                    vertices: n,
                });
            }
        }
        let triangle_parts = if triangle_parts.is_empty() {
            vec![0; triangles.len()]
        } else {
            triangle_parts
        };
        let part_names = if part_names.is_empty() {
            vec!["mesh".to_owned()]
        } else {
            part_names
        };
        if triangle_parts.len() != triangles.len() {
            return Err(MeshError::BadPart(
                triangle_parts.len().min(triangles.len()),
                u32::MAX,
            ));
        }
        if let Some((t, &p)) = triangle_parts
            .iter()
            .enumerate()
            .find(|&(_, &p)| p as usize >= part_names.len())
        {
            return Err(MeshError::BadPart(t, p));
        }
        let area = |tri: &[u32; 3]| {
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            (b - a).cross(&(c - a)).norm()
        };
        if !triangles.iter().any(|t| area(t) > 0.0) {
            return Err(MeshError::AllDegenerate(triangles.len()));
        }
        // Bounds over the vertices triangles use (unused vertices must not move the box).
        let mut used = vec![false; n];
        for t in &triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let bounds = Aabb::of_points(
            positions
                .iter()
                .zip(&used)
                .filter(|(_, u)| **u)
                .map(|(p, _)| p),
        )
        .ok_or(MeshError::NoTriangles)?;
        Ok(Self {
            positions,
            triangles,
            triangle_parts,
            part_names,
            bounds,
            sides: std::sync::OnceLock::new(),
        })
    }

    /// A reduced version of this mesh (fewer or simplified triangles, [`crate::model::simplify`]):
    /// checked as [`Mesh::new`] with these part names, and with this mesh's box, so that what is
    /// measured against the model's box (render windows, projected boxes) does not move.
    pub fn reduced(
        &self,
        positions: Vec<Point3>,
        triangles: Vec<[u32; 3]>,
        triangle_parts: Vec<u32>,
    ) -> Result<Self, MeshError> {
        let mut m = Self::new(
            positions,
            triangles,
            triangle_parts,
            self.part_names.clone(),
        )?;
        m.bounds = self.bounds;
        Ok(m)
    }

    /// Vertex positions, model frame, metres.
    pub fn positions(&self) -> &[Point3] {
        &self.positions
    }
    /// Triangles as vertex indices, counter-clockwise seen from outside (glTF's winding).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
    /// The part of each triangle.
    pub fn triangle_parts(&self) -> &[u32] {
        &self.triangle_parts
    }
    /// Part names (glTF node names, or catalog part names).
    pub fn part_names(&self) -> &[String] {
        &self.part_names
    }
    /// Per triangle, its side in a closed shell ([`crate::model::shells`]): +1 when it lies in one
    /// wound counter-clockwise seen from outside, −1 in one wound the other way, 0 in none. A camera
    /// outside the mesh sees no face of a closed shell that turns away from it.
    pub fn shell_sides(&self) -> &[i8] {
        self.sides
            .get_or_init(|| super::shells::shell_sides(&self.positions, &self.triangles))
    }
    /// The bounding box of the vertices used by triangles.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
    /// The three corners of triangle `t`.
    #[inline]
    pub fn triangle(&self, t: usize) -> [Point3; 3] {
        self.triangles[t].map(|i| self.positions[i as usize])
    }
    /// The unnormalised normal (b − a) × (c − a) of triangle `t`; its length is twice the area.
    #[inline]
    pub fn triangle_normal(&self, t: usize) -> Vector3 {
        let [a, b, c] = self.triangle(t);
        (b - a).cross(&(c - a))
    }

    /// A sentence when the model's size is far from that of furniture in metres, e.g. a 55 m table
    /// (centimetres?) or a 0.5 mm one (normalised?). `None` when the size is plausible.
    pub fn size_note(&self) -> Option<String> {
        let s = self.bounds.size();
        let longest = s.x.max(s.y).max(s.z);
        if longest > 20.0 {
            Some(format!(
                "the model is {longest:.1} units across: if it is furniture in centimetres or millimetres, poses are reported for the model as given (t scales with it)"
            ))
        } else if longest < 0.05 {
            Some(format!(
                "the model is only {longest:.4} units across: if it was normalised or is in kilometres, poses are reported for the model as given (t scales with it)"
            ))
        } else {
            None
        }
    }

    /// The same mesh scaled about the origin by `s` (positive, finite).
    pub fn scaled(&self, s: Real) -> Self {
        let mut m = self.clone();
        for p in &mut m.positions {
            *p = Point3::from(p.coords * s);
        }
        m.bounds = Aabb {
            min: Point3::from(self.bounds.min.coords * s),
            max: Point3::from(self.bounds.max.coords * s),
        };
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Vec<Point3> {
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn a_good_triangle_is_accepted() {
        let m = Mesh::new(tri(), vec![[0, 1, 2]], vec![], vec![]).expect("valid");
        assert_eq!(m.bounds().size(), Vector3::new(1.0, 1.0, 0.0));
        assert_eq!(m.triangle_normal(0), Vector3::new(0.0, 0.0, 1.0));
        assert!(m.size_note().is_none());
    }

    #[test]
    fn bad_meshes_get_their_own_errors() {
        assert_eq!(
            Mesh::new(tri(), vec![], vec![], vec![]),
            Err(MeshError::NoTriangles)
        );
        assert_eq!(
            Mesh::new(tri(), vec![[0, 1, 1]], vec![], vec![]),
            Err(MeshError::AllDegenerate(1))
        );
        assert!(matches!(
            Mesh::new(tri(), vec![[0, 1, 3]], vec![], vec![]),
            Err(MeshError::IndexOutOfRange { index: 3, .. })
        ));
        let mut p = tri();
        p[1].x = f64::NAN;
        assert_eq!(
            Mesh::new(p, vec![[0, 1, 2]], vec![], vec![]),
            Err(MeshError::NotFinite(1))
        );
        assert_eq!(
            Mesh::new(tri(), vec![[0, 1, 2]], vec![1], vec!["a".into()]),
            Err(MeshError::BadPart(0, 1))
        );
    }

    #[test]
    fn size_notes_flag_centimetres_and_normalised_models() {
        let m = Mesh::new(tri(), vec![[0, 1, 2]], vec![], vec![]).expect("valid");
        assert!(
            m.scaled(55.0)
                .size_note()
                .expect("note")
                .contains("centimetres")
        );
        assert!(
            m.scaled(0.001)
                .size_note()
                .expect("note")
                .contains("normalised")
        );
    }
}
