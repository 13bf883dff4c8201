//! Which of a model's interest points ([`crate::model::interest`]) a render of it sees: the
//! visibility test of template training ([`super::lda`]) and of the page's overview ([`super::views`]).

use crate::model::interest::InterestPoint;
use crate::render::Render;

/// Whether each point is visible in a render of the same mesh: its projection falls in the render
/// and the depth there (or in its 3 × 3 neighbourhood) is not nearer by more than `rel_tol` of its
/// depth.
pub fn visible_in(points: &[InterestPoint], render: &Render, rel_tol: f64) -> Vec<bool> {
    let cam = &render.camera;
    points
        .iter()
        .map(|p| {
            let pc = cam.pose.apply(&p.position);
            let Some(uv) = cam.intrinsics.project(&pc) else {
                return false;
            };
            let (x, y) = (
                uv.x.floor() as i64 - render.origin[0] as i64,
                uv.y.floor() as i64 - render.origin[1] as i64,
            );
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (xx, yy) = (x + dx, y + dy);
                    if xx < 0 || yy < 0 || xx >= render.width as i64 || yy >= render.height as i64 {
                        return false;
                    }
                    let d = render.depth[yy as usize * render.width as usize + xx as usize] as f64;
                    d >= pc.z * (1.0 - rel_tol)
                })
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point3;
    use crate::model::edges::MeshEdges;
    use crate::model::interest::tests::boxes;
    use crate::model::interest::{InterestOptions, interest_points};

    #[test]
    fn visibility_follows_the_depth_buffer() {
        use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
        let m = boxes(&[([-0.5, 0.0, -0.5], [0.5, 1.0, 0.5])]);
        let e = MeshEdges::new(&m);
        let pts = interest_points(&m, &e, &InterestOptions::default());
        let pose = ModelToCamera::look_at(&Orbit {
            elevation_deg: 30.0,
            azimuth_deg: 45.0,
            roll_deg: 0.0,
            distance_m: 5.0,
            target: Point3::new(0.0, 0.5, 0.0),
        });
        let cam = Camera {
            intrinsics: Intrinsics::new(600.0, 320, 240).expect("valid"),
            pose,
        };
        let r = crate::render::render(&m, &cam);
        let vis = visible_in(&pts, &r, 0.01);
        // Seen from above a corner at (+x, +z): 7 corners visible, the far bottom one (-x, 0, -z) hidden.
        assert_eq!(vis.iter().filter(|v| **v).count(), 7);
        let hidden = pts
            .iter()
            .zip(&vis)
            .find(|(_, v)| !**v)
            .map(|(p, _)| p.position)
            .expect("one hidden");
        assert!(
            (hidden - Point3::new(-0.5, 0.0, -0.5)).norm() < 1e-12,
            "{hidden:?}"
        );
    }
}
