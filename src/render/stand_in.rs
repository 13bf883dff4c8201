//! A stand-in for a heavy model: a simplified mesh ([`crate::model::simplify`]) whose renders are
//! checked to look like the model's before the pipeline renders it instead.
//!
//! The simplifier's error bound is geometric; what the pipeline reads are silhouettes and edge maps,
//! and some meshes (wire shelving modelled as thin open strips, coincident double-sided panels)
//! lose visible parts under a bound of a tenth of a millimetre. So [`stand_in`] renders the model
//! and each simplification (every level of [`STAND_IN_LEVELS`], plain and regularised), lightest
//! first, at [`CHECK_VIEWS`] views with the model about 400 px across, and takes the first whose
//! silhouette and edges agree with the model's ([`StandInCheck`]); none, when none does or none
//! saves a third of the triangles.

use super::edges::{EdgeOptions, RenderedEdges};
use super::raster::Renderer;
use crate::geometry::Point3;
use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
use crate::model::mesh::Mesh;
use crate::model::simplify::simplify;

/// Models with more triangles than this get a stand-in; below it a render's cost is in its pixels,
/// not its triangles (the catalog's models have 92–604).
pub const STAND_IN_ABOVE: usize = 2000;

/// The simplification levels tried, coarsest first (fractions of the model's largest extent).
pub const STAND_IN_LEVELS: [f64; 4] = [0.004, 0.002, 0.001, 0.0005];

/// Views of the check (azimuths 45° apart, elevations alternating 15° and 40°).
pub const CHECK_VIEWS: usize = 8;

/// Silhouette IoU every check view must reach.
pub const MIN_IOU: f64 = 0.985;

/// Share of edge pixels (either mesh's, over all views) that must lie within 1 px of the other's.
pub const MIN_EDGE_SHARE: f64 = 0.985;

/// How the chosen stand-in compares with the model.
#[derive(Debug, Clone, PartialEq)]
pub struct StandInCheck {
    /// The simplification level (fraction of the model's largest extent).
    pub error_rel: f64,
    /// Whether the simplifier's regularisation made it ([`simplify`]).
    pub regularized: bool,
    /// The lowest silhouette IoU over the views.
    pub worst_iou: f64,
    /// The lower of the two edge shares (model's edges near the stand-in's, and the reverse).
    pub edge_share: f64,
}

/// The stand-in for `mesh` (module docs), or `None` when it is light or no level passes.
pub fn stand_in(mesh: &Mesh) -> Option<(Mesh, StandInCheck)> {
    let n = mesh.triangles().len();
    if n <= STAND_IN_ABOVE {
        return None;
    }
    // Every level, plain and regularised ([`simplify`]), lightest first.
    let mut tries: Vec<(Mesh, f64, bool)> = STAND_IN_LEVELS
        .iter()
        .flat_map(|&level| [(level, false), (level, true)])
        .filter_map(|(level, reg)| Some((simplify(mesh, level, reg).ok()?, level, reg)))
        .filter(|(s, _, _)| 3 * s.triangles().len() <= 2 * n)
        .collect();
    if tries.is_empty() {
        return None;
    }
    tries.sort_by_key(|(s, _, _)| s.triangles().len());
    let mut looks = Looks::of(mesh);
    tries.into_iter().find_map(|(s, level, regularized)| {
        let check = StandInCheck {
            regularized,
            ..looks.compare(&s, level)
        };
        check.passes().then_some((s, check))
    })
}

impl StandInCheck {
    /// Whether the stand-in looks like the model: [`MIN_IOU`] and [`MIN_EDGE_SHARE`] reached.
    pub fn passes(&self) -> bool {
        self.worst_iou >= MIN_IOU && self.edge_share >= MIN_EDGE_SHARE
    }
}

/// The model's silhouettes and edge maps at the check's views, to compare stand-ins with.
pub struct Looks {
    cameras: Vec<Camera>,
    model: Vec<(super::raster::Mask, RenderedEdges)>,
    renderer: Renderer,
}

impl Looks {
    /// Renders `mesh` at the check's views.
    pub fn of(mesh: &Mesh) -> Self {
        let mut renderer = Renderer::new();
        let cameras = check_cameras(mesh);
        let model = cameras
            .iter()
            .map(|cam| {
                let r = renderer.render(mesh, cam);
                (r.mask(), r.edge_map(&EdgeOptions::default()))
            })
            .collect();
        Self {
            cameras,
            model,
            renderer,
        }
    }

    /// How `other` (a stand-in made at `level`) compares with the model.
    pub fn compare(&mut self, other: &Mesh, level: f64) -> StandInCheck {
        let (mut worst_iou, mut hits, mut totals) = (1.0f64, [0usize; 2], [0usize; 2]);
        for (cam, (mask, edges)) in self.cameras.iter().zip(&self.model) {
            let r = self.renderer.render(other, cam);
            worst_iou = worst_iou.min(mask.iou(&r.mask()));
            let e = r.edge_map(&EdgeOptions::default());
            for (k, (a, b)) in [(edges, &e), (&e, edges)].into_iter().enumerate() {
                let (h, t) = near_share(a, b);
                hits[k] += h;
                totals[k] += t;
            }
        }
        let share = |k: usize| hits[k] as f64 / totals[k].max(1) as f64;
        StandInCheck {
            error_rel: level,
            regularized: false,
            worst_iou,
            edge_share: share(0).min(share(1)),
        }
    }
}

/// The check's cameras: 640 × 480, f = 800 px, the model's bounding sphere about 400 px across.
fn check_cameras(mesh: &Mesh) -> Vec<Camera> {
    let b = mesh.bounds();
    let radius = (b.size().norm() * 0.5).max(1e-9);
    let target: Point3 = b.centre();
    (0..CHECK_VIEWS)
        .filter_map(|k| {
            Some(Camera {
                intrinsics: Intrinsics::new(800.0, 640, 480).ok()?,
                pose: ModelToCamera::look_at(&Orbit {
                    elevation_deg: if k % 2 == 0 { 15.0 } else { 40.0 },
                    azimuth_deg: 45.0 * k as f64 + 10.0,
                    roll_deg: 0.0,
                    distance_m: radius * 4.0,
                    target,
                }),
            })
        })
        .collect()
}

/// How many of `a`'s edge pixels have an edge pixel of `b` within 1 px (3 × 3), and how many
/// edge pixels `a` has.
fn near_share(a: &RenderedEdges, b: &RenderedEdges) -> (usize, usize) {
    let (w, h) = (a.width as usize, a.height as usize);
    let (mut hit, mut total) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            if a.data[y * w + x] == 0 {
                continue;
            }
            total += 1;
            let near = (y.saturating_sub(1)..(y + 2).min(h))
                .any(|yy| (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| b.data[yy * w + xx] != 0));
            hit += usize::from(near);
        }
    }
    (hit, total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Real;

    /// A dense closed cylinder of radius 0.3 and height 1 (flat caps), vertices shared.
    fn cylinder(segments: usize, rings: usize) -> Mesh {
        let mut p = Vec::new();
        for r in 0..=rings {
            for s in 0..segments {
                let a = 2.0 * std::f64::consts::PI * s as Real / segments as Real;
                p.push(Point3::new(
                    0.3 * a.cos(),
                    r as Real / rings as Real,
                    0.3 * a.sin(),
                ));
            }
        }
        let mut t = Vec::new();
        let at = |r: usize, s: usize| (r * segments + s % segments) as u32;
        for r in 0..rings {
            for s in 0..segments {
                t.push([at(r, s), at(r + 1, s), at(r + 1, s + 1)]);
                t.push([at(r, s), at(r + 1, s + 1), at(r, s + 1)]);
            }
        }
        let (bottom, top) = (p.len() as u32, p.len() as u32 + 1);
        p.push(Point3::new(0.0, 0.0, 0.0));
        p.push(Point3::new(0.0, 1.0, 0.0));
        for s in 0..segments {
            t.push([bottom, at(0, s + 1), at(0, s)]);
            t.push([top, at(rings, s), at(rings, s + 1)]);
        }
        Mesh::new(p, t, vec![], vec![]).expect("valid cylinder")
    }

    #[test]
    fn a_finely_ringed_cylinder_gets_a_lighter_stand_in_that_looks_the_same() {
        // 64 segments × 40 rings: the rings are flat bands, which simplify away; the segments draw the
        // round silhouette.
        let m = cylinder(64, 40);
        let (s, check) = stand_in(&m).expect("a stand-in");
        assert!(
            s.triangles().len() * 3 < m.triangles().len(),
            "{} triangles",
            s.triangles().len()
        );
        assert!(
            check.worst_iou >= MIN_IOU && check.edge_share >= MIN_EDGE_SHARE,
            "{check:?}"
        );
        assert_eq!(s.bounds(), m.bounds());
    }

    #[test]
    fn light_models_get_none_and_the_check_sees_a_lost_part() {
        assert!(stand_in(&cylinder(16, 4)).is_none(), "light model");
        // A shelf of two boards: the stand-in without the upper board, or with it 1 % of the
        // height lower, fails the check; the model itself passes.
        let shelf = |upper_y: Real, with_upper: bool| {
            let mut list = vec![([-0.4, 0.0, -0.2], [0.4, 0.02, 0.2])];
            if with_upper {
                list.push(([-0.4, upper_y, -0.2], [0.4, upper_y + 0.02, 0.2]));
            }
            // A post keeps the box (and so the views) the same in every variant.
            list.push(([-0.4, 0.0, -0.2], [-0.38, 1.0, -0.18]));
            crate::model::interest::tests::boxes(&list)
        };
        let model = shelf(0.6, true);
        let mut looks = Looks::of(&model);
        assert!(looks.compare(&model, 0.0).passes());
        for (name, other) in [
            ("no upper board", shelf(0.6, false)),
            ("board 1 cm lower", shelf(0.59, true)),
        ] {
            let c = looks.compare(&other, 0.0);
            assert!(!c.passes(), "{name}: {c:?}");
        }
    }
}
