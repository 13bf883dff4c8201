//! A lighter mesh with the same look: the heavy CAD models users bring (tens of thousands of
//! triangles, most of them bevels, screw threads and finely tessellated curves) cost the pipeline
//! per triangle in every one of its ~2 000 renders, while at the photo's scale a pixel spans a
//! few millimetres.
//!
//! [`simplify`] welds vertices at equal positions (exporters split them per face and per UV seam,
//! which would pin every edge as a border), then collapses edges by quadric error
//! ([meshoptimizer](https://github.com/zeux/meshoptimizer)'s simplifier, through its pure-Rust port
//! `meshoptimizer-rs`, without SIMD so that native and wasm give the same triangles) part by part,
//! within `max_error_rel` of the model's largest extent, and keeps the model's box.

use super::mesh::{Mesh, MeshError};
use crate::geometry::Point3;
use meshoptimizer_rs::{Positions, SimplifyOptions, SimplifySettings, Workspace};
use std::collections::HashMap;

/// The default error bound of [`simplify`]: 0.2 % of the model's largest extent (0.4–1 px for a
/// model 200–500 px across in the photo).
pub const SIMPLIFY_ERROR_REL: f64 = 0.002;

/// `mesh` with its triangles simplified part by part within `max_error_rel` × its largest extent
/// (module docs); its box is the model's ([`Mesh::reduced`]). Parts the simplifier cannot reduce
/// keep their triangles.
///
/// `regularize` asks the simplifier for its stronger positional regularisation: on some meshes
/// (a wire shelf of 26 714 triangles) the plain quadric metric collapses visible parts under any
/// bound (70 triangles left, silhouette IoU 0.46 at one view) and the regularised one does not
/// (5 972 at 0.2 %, IoU ≥ 0.99); on others it keeps more triangles for the same look.
pub fn simplify(mesh: &Mesh, max_error_rel: f64, regularize: bool) -> Result<Mesh, MeshError> {
    let size = mesh.bounds().size();
    let extent = size.x.max(size.y).max(size.z);
    let centre = mesh.bounds().centre();
    // 1. Weld: one vertex per distinct position, in order of first use.
    let mut welded: Vec<Point3> = Vec::new();
    let mut index_of: HashMap<[u64; 3], u32> = HashMap::new();
    let mut remap = vec![u32::MAX; mesh.positions().len()];
    for tri in mesh.triangles() {
        for &i in tri {
            if remap[i as usize] != u32::MAX {
                continue;
            }
            let p = mesh.positions()[i as usize];
            let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            let next = welded.len() as u32;
            remap[i as usize] = *index_of.entry(key).or_insert_with(|| {
                welded.push(p);
                next
            });
        }
    }
    // f32 positions about the box centre (the simplifier's precision).
    let local: Vec<[f32; 3]> = welded
        .iter()
        .map(|p| {
            let d = p - centre;
            [d.x as f32, d.y as f32, d.z as f32]
        })
        .collect();
    // 2. Each part on its own (a part's triangles keep their part).
    let parts = mesh.part_names().len();
    let mut by_part: Vec<Vec<u32>> = vec![Vec::new(); parts];
    for (tri, &p) in mesh.triangles().iter().zip(mesh.triangle_parts()) {
        by_part[p as usize].extend(tri.map(|i| remap[i as usize]));
    }
    let settings = SimplifySettings {
        target_index_count: 0,
        target_error: (max_error_rel * extent) as f32,
        options: if regularize {
            SimplifyOptions::ERROR_ABSOLUTE | SimplifyOptions::SPARSE | SimplifyOptions::REGULARIZE
        } else {
            SimplifyOptions::ERROR_ABSOLUTE | SimplifyOptions::SPARSE
        },
    };
    let mut workspace = Workspace::default();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut triangle_parts: Vec<u32> = Vec::new();
    for (p, indices) in by_part.iter().enumerate() {
        if indices.is_empty() {
            continue;
        }
        let kept = meshoptimizer_rs::simplify(
            indices,
            Positions::from_packed(&local),
            settings,
            &mut workspace,
        )
        .map(|s| s.indices)
        .ok()
        .filter(|k| !k.is_empty())
        .unwrap_or_else(|| indices.clone());
        for t in kept.chunks_exact(3) {
            triangles.push([t[0], t[1], t[2]]);
            triangle_parts.push(p as u32);
        }
    }
    // 3. Only the vertices the triangles use, in order of first use.
    let mut compact = vec![u32::MAX; welded.len()];
    let mut positions = Vec::new();
    for t in &mut triangles {
        for i in t.iter_mut() {
            if compact[*i as usize] == u32::MAX {
                compact[*i as usize] = positions.len() as u32;
                positions.push(welded[*i as usize]);
            }
            *i = compact[*i as usize];
        }
    }
    mesh.reduced(positions, triangles, triangle_parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Real;
    use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};

    /// A unit sphere (UV, `rings` × `segments`) with every triangle's vertices split, as exporters
    /// write flat-shaded meshes, in two parts (upper and lower half).
    fn split_sphere(rings: usize, segments: usize) -> Mesh {
        let at = |r: usize, s: usize| {
            let th = std::f64::consts::PI * r as Real / rings as Real;
            let ph = 2.0 * std::f64::consts::PI * s as Real / segments as Real;
            Point3::new(th.sin() * ph.cos(), th.cos() + 1.0, th.sin() * ph.sin())
        };
        let (mut p, mut t, mut parts) = (Vec::new(), Vec::new(), Vec::new());
        for r in 0..rings {
            for s in 0..segments {
                let q = [at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s + 1)];
                for tri in [[0, 1, 2], [0, 2, 3]] {
                    let n = p.len() as u32;
                    p.extend(tri.map(|k| q[k]));
                    t.push([n, n + 1, n + 2]);
                    parts.push(u32::from(r >= rings / 2));
                }
            }
        }
        Mesh::new(p, t, parts, vec!["top".into(), "bottom".into()]).expect("valid sphere")
    }

    #[test]
    fn a_dense_sphere_loses_most_triangles_and_keeps_its_silhouette() {
        let m = split_sphere(64, 128);
        let s = simplify(&m, SIMPLIFY_ERROR_REL * 5.0, false).expect("simplified");
        assert_eq!(s.bounds(), m.bounds(), "the box is the model's");
        let (before, after) = (m.triangles().len(), s.triangles().len());
        assert!(after * 4 < before, "{before} -> {after} triangles");
        // Both parts keep triangles, each in its own half.
        for part in 0..2u32 {
            let tris: Vec<usize> = (0..after)
                .filter(|&i| s.triangle_parts()[i] == part)
                .collect();
            assert!(!tris.is_empty(), "part {part} lost");
            for &i in &tris {
                let y = s.triangle(i).iter().map(|v| v.y).sum::<Real>() / 3.0;
                assert_eq!(y < 1.0, part == 1, "triangle {i} of part {part} at y {y}");
            }
        }
        // The silhouettes at a few views agree to within a thin band.
        for az in [0.0, 40.0, 95.0] {
            let cam = Camera {
                intrinsics: Intrinsics::new(500.0, 200, 200).expect("valid"),
                pose: ModelToCamera::look_at(&Orbit {
                    elevation_deg: 25.0,
                    azimuth_deg: az,
                    roll_deg: 0.0,
                    distance_m: 6.0,
                    target: Point3::new(0.0, 1.0, 0.0),
                }),
            };
            let (a, b) = (
                crate::render::render(&m, &cam).mask(),
                crate::render::render(&s, &cam).mask(),
            );
            assert!(a.iou(&b) > 0.97, "IoU {} at azimuth {az}", a.iou(&b));
        }
    }

    #[test]
    fn a_box_keeps_its_corners() {
        // Twelve triangles cannot lose one without changing the shape.
        let b = crate::model::interest::tests::boxes(&[([-0.5, 0.0, -0.5], [0.5, 1.0, 0.5])]);
        let s = simplify(&b, SIMPLIFY_ERROR_REL, false).expect("simplified");
        assert_eq!(s.triangles().len(), b.triangles().len());
        assert_eq!(s.bounds(), b.bounds());
    }
}
