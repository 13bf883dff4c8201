//! Closed shells: the parts of a mesh whose back faces no camera outside them can see.
//!
//! A shell is a set of triangles joined across their edges (vertices welded by exact position,
//! [`super::edges`]). It is **closed** when every edge of its triangles is shared by exactly two of
//! them, traversed in opposite directions (a consistently wound 2-manifold without boundary). A ray
//! from a point outside a closed shell enters it (through a face turned towards the ray's origin)
//! before it can leave it, so whatever the shell's back faces cover, one of its front faces covers
//! nearer: a renderer may skip them ([`crate::render::RenderOptions::cull_back_faces`]). Which
//! side is the front follows from the sign of the shell's volume (positive: wound
//! counter-clockwise seen from outside, glTF's convention; negative: inside out).
//!
//! Everything else keeps all its faces: open surfaces, shells with a boundary, flipped or
//! non-manifold edges (a triangle on an edge with three or more is in no closed shell), and
//! shells of no volume (a double-sided sheet: two coincident faces back to back).

use super::edges::weld;
use crate::geometry::Point3;

/// A triangle's side in its shell, per triangle: +1 in a closed shell wound counter-clockwise seen
/// from outside (its back faces are those whose winding turns away from the camera), −1 in a closed
/// shell wound the other way, 0 in none (never skipped).
pub fn shell_sides(positions: &[Point3], triangles: &[[u32; 3]]) -> Vec<i8> {
    let n = triangles.len();
    let rep = weld(positions);
    // (lo, hi, triangle, forward) for every edge of every triangle; a triangle with two welded
    // corners equal is in no shell.
    let mut bad = vec![false; n];
    let mut half: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(3 * n);
    for (t, tri) in triangles.iter().enumerate() {
        let r = tri.map(|i| rep[i as usize]);
        if r[0] == r[1] || r[1] == r[2] || r[0] == r[2] {
            bad[t] = true;
            continue;
        }
        for e in 0..3 {
            let (a, b) = (r[e], r[(e + 1) % 3]);
            half.push((a.min(b), a.max(b), t as u32, a < b));
        }
    }
    half.sort_unstable();
    // Join the two triangles of every proper edge; mark the triangles of every other edge.
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let up = parent[parent[i as usize] as usize];
            parent[i as usize] = up;
            i = up;
        }
        i
    }
    for edge in half.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        if let [(_, _, s, fs), (_, _, t, ft)] = *edge
            && fs != ft
        {
            let (a, b) = (root(&mut parent, s), root(&mut parent, t));
            parent[a.max(b) as usize] = a.min(b);
        } else {
            for h in edge {
                bad[h.2 as usize] = true;
            }
        }
    }
    // Per shell: any bad triangle, the volume (six times, about the mesh's first vertex to keep
    // the sums small) and the area (twice).
    let origin = positions.first().copied().unwrap_or_else(Point3::origin);
    let mut shell_bad = vec![false; n];
    let (mut volume, mut area) = (vec![0.0f64; n], vec![0.0f64; n]);
    for (t, tri) in triangles.iter().enumerate() {
        let s = root(&mut parent, t as u32) as usize;
        shell_bad[s] |= bad[t];
        let [a, b, c] = tri.map(|i| positions[i as usize] - origin);
        let cross = (b - a).cross(&(c - a));
        volume[s] += a.dot(&b.cross(&c));
        area[s] += cross.norm();
    }
    (0..n)
        .map(|t| {
            let s = root(&mut parent, t as u32) as usize;
            // A volume below a millionth of the area's cube root is a sheet, not a solid: (6V) / (2A)^1.5.
            let solid = volume[s].abs() > 1e-6 * area[s].powf(1.5);
            match (shell_bad[s], solid) {
                (false, true) if volume[s] > 0.0 => 1,
                (false, true) => -1,
                _ => 0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::shell_sides;
    use crate::geometry::Point3;

    /// A unit cube's 8 corners and 12 triangles, counter-clockwise seen from outside.
    fn cube(offset: [f64; 3]) -> (Vec<Point3>, Vec<[u32; 3]>) {
        let p = (0..8)
            .map(|i| {
                Point3::new(
                    offset[0] + f64::from(i & 1),
                    offset[1] + f64::from((i >> 1) & 1),
                    offset[2] + f64::from((i >> 2) & 1),
                )
            })
            .collect();
        let quads = [
            [0, 2, 3, 1], // z = 0, facing −z
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (p, t)
    }

    #[test]
    fn a_cube_is_a_closed_shell_and_inside_out_it_is_one_the_other_way() {
        let (p, t) = cube([0.0; 3]);
        assert_eq!(shell_sides(&p, &t), vec![1; 12]);
        let inverted: Vec<[u32; 3]> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
        assert_eq!(shell_sides(&p, &inverted), vec![-1; 12]);
    }

    #[test]
    fn split_vertices_are_welded() {
        // Every triangle with its own three vertices, as exporters write flat-shaded meshes.
        let (p, t) = cube([2.0, -1.0, 0.5]);
        let (mut q, mut u) = (Vec::new(), Vec::new());
        for tri in &t {
            let k = q.len() as u32;
            q.extend(tri.iter().map(|&i| p[i as usize]));
            u.push([k, k + 1, k + 2]);
        }
        assert_eq!(shell_sides(&q, &u), vec![1; 12]);
    }

    #[test]
    fn open_flipped_and_flat_shells_keep_their_faces() {
        let (p, t) = cube([0.0; 3]);
        // One face missing: a boundary.
        assert_eq!(shell_sides(&p, &t[..10]), vec![0; 10]);
        // One triangle wound the other way.
        let mut flipped = t.clone();
        flipped[3] = [flipped[3][0], flipped[3][2], flipped[3][1]];
        assert_eq!(shell_sides(&p, &flipped), vec![0; 12]);
        // A double-sided square: closed, but no volume.
        let sheet = vec![[0, 1, 3], [0, 3, 2], [0, 3, 1], [0, 2, 3]];
        assert_eq!(shell_sides(&p, &sheet), vec![0; 4]);
        // A double-sided triangle: every edge shared by two faces, opposite ways, but no volume.
        assert_eq!(shell_sides(&p, &[[0, 1, 3], [0, 3, 1]]), vec![0; 2]);
    }

    #[test]
    fn each_shell_is_judged_alone() {
        // A closed cube, and beside it an open one: only the closed one's faces may be skipped.
        let (mut p, mut t) = cube([0.0; 3]);
        let (q, u) = cube([3.0, 0.0, 0.0]);
        let k = p.len() as u32;
        p.extend(q);
        t.extend(u[..10].iter().map(|tri| tri.map(|i| i + k)));
        let sides = shell_sides(&p, &t);
        assert_eq!(&sides[..12], &[1; 12]);
        assert_eq!(&sides[12..], &[0; 10]);
        // A fin on an edge of the closed cube: three faces on that edge, no closed shell there.
        let (p, mut t) = cube([0.0; 3]);
        let mut p = p;
        p.push(Point3::new(0.5, -1.0, -1.0));
        t.push([0, 1, 8]);
        let sides = shell_sides(&p, &t);
        assert_eq!(sides, vec![0; 13]);
    }
}
