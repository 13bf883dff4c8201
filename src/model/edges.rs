//! The edges of a mesh, analysed once per mesh ([`MeshEdges`]): welded vertex pairs, the faces on
//! either side and the dihedral angle between them. Interest points and 3D lines
//! ([`super::interest`]) and drawn outlines ([`crate::render::outline`]) are built from them.
//!
//! Vertices are welded by exact position before edges are matched, because exporters split vertices
//! along creases (one copy per face normal or UV seam); without welding every crease of a box would
//! look like a boundary. The dihedral turn between the two faces of an edge accounts for inconsistent
//! winding (an edge traversed the same way by both faces flips one normal), so meshes with mixed
//! orientation get the same creases as clean ones.

use super::mesh::Mesh;
use crate::geometry::{Point3, Vector3, det};

/// One welded mesh edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshEdge {
    /// The two end vertices (indices into [`Mesh::positions`], the lowest index of each welded group),
    /// smaller first.
    pub vertices: [u32; 2],
    /// The triangles on either side; `faces[1] == u32::MAX` on a boundary edge. On a non-manifold edge
    /// (three or more triangles) the first two.
    pub faces: [u32; 2],
    /// Whether the two faces traverse the edge in the same direction (inconsistent winding).
    pub flipped: bool,
    /// The angle in degrees by which the surface turns across the edge (0 = flat, 90 = a box corner);
    /// 0 on boundary edges.
    pub angle_deg: f64,
    /// Three or more triangles share this edge.
    pub non_manifold: bool,
}

impl MeshEdge {
    /// True when only one triangle has this edge.
    pub fn is_boundary(&self) -> bool {
        self.faces[1] == u32::MAX
    }
}

/// Each vertex's representative: the lowest index of the vertices at exactly its position (−0 as
/// +0). Exporters split vertices along creases and seams; welding joins them again.
pub(crate) fn weld(pos: &[Point3]) -> Vec<u32> {
    let key = |i: usize| {
        pos[i]
            .coords
            .map(|c| if c == 0.0 { 0u64 } else { c.to_bits() })
    };
    let mut order: Vec<usize> = (0..pos.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (key(a), key(b));
        (ka.x, ka.y, ka.z, a).cmp(&(kb.x, kb.y, kb.z, b))
    });
    let mut rep: Vec<u32> = (0..pos.len() as u32).collect();
    let mut g = 0;
    for k in 1..order.len() {
        if key(order[k]) == key(order[g]) {
            rep[order[k]] = order[g] as u32;
        } else {
            g = k;
        }
    }
    rep
}

/// The edges of a mesh with their faces and dihedral angles, built once per mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshEdges {
    /// Every unique welded edge, sorted by vertex pair.
    pub edges: Vec<MeshEdge>,
    /// Unit normals of the triangles in the model frame (zero for zero-area triangles).
    pub face_normals: Vec<Vector3>,
}

impl MeshEdges {
    /// Welds vertices by exact position, matches triangle edges, and measures dihedral angles.
    pub fn new(mesh: &Mesh) -> Self {
        let rep = weld(mesh.positions());
        let face_normals: Vec<Vector3> = (0..mesh.triangles().len())
            .map(|t| {
                let n = mesh.triangle_normal(t);
                let l = n.norm();
                if l > 0.0 && l.is_finite() {
                    n / l
                } else {
                    Vector3::zeros()
                }
            })
            .collect();
        // (lo, hi, triangle, forward) for every edge of every triangle with area.
        let mut half: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(mesh.triangles().len() * 3);
        for (t, tri) in mesh.triangles().iter().enumerate() {
            if face_normals[t] == Vector3::zeros() {
                continue;
            }
            for e in 0..3 {
                let (a, b) = (rep[tri[e] as usize], rep[tri[(e + 1) % 3] as usize]);
                if a != b {
                    half.push((a.min(b), a.max(b), t as u32, a < b));
                }
            }
        }
        half.sort_unstable();
        let mut edges = Vec::new();
        let mut i = 0;
        while i < half.len() {
            let mut j = i + 1;
            while j < half.len() && half[j].0 == half[i].0 && half[j].1 == half[i].1 {
                j += 1;
            }
            let (lo, hi, f0, fw0) = half[i];
            let edge = if j - i == 1 {
                MeshEdge {
                    vertices: [lo, hi],
                    faces: [f0, u32::MAX],
                    flipped: false,
                    angle_deg: 0.0,
                    non_manifold: false,
                }
            } else {
                let (_, _, f1, fw1) = half[i + 1];
                let flipped = fw0 == fw1;
                let n1 = if flipped {
                    -face_normals[f1 as usize]
                } else {
                    face_normals[f1 as usize]
                };
                let angle_deg = det::acos(face_normals[f0 as usize].dot(&n1)).to_degrees();
                MeshEdge {
                    vertices: [lo, hi],
                    faces: [f0, f1],
                    flipped,
                    angle_deg,
                    non_manifold: j - i > 2,
                }
            };
            edges.push(edge);
            i = j;
        }
        Self {
            edges,
            face_normals,
        }
    }

    /// The boundary edges (one face only).
    pub fn boundary(&self) -> impl Iterator<Item = &MeshEdge> {
        self.edges.iter().filter(|e| e.is_boundary())
    }

    /// The edges where the surface turns by more than `deg` degrees (and every non-manifold edge).
    pub fn creases(&self, deg: f64) -> impl Iterator<Item = &MeshEdge> {
        self.edges
            .iter()
            .filter(move |e| !e.is_boundary() && (e.non_manifold || e.angle_deg > deg))
    }
}
