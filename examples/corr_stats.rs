//! Analysis: where the correct detections come from (cluster, scale) and how their centre votes
//! spread under the nearest cluster's seed.
mod common;

use finepose::detect::viewpoints::{ViewpointOptions, viewpoint_clusters};
use finepose::geometry::{Point2, rotation_angle_between};
use finepose::session::{Session, SessionOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    for i in 0..n {
        let Some(common::SceneCase {
            stem,
            object,
            mesh,
            photo,
        }) = common::load_scene(dir, i)
        else {
            break;
        };
        let o = &object;
        let opts = SessionOptions {
            focal_px: Some(o.focal_px),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        s.run(|_| {}).unwrap();
        let clusters = viewpoint_clusters(&mesh, &ViewpointOptions::default());
        let angles: Vec<f64> = clusters
            .iter()
            .map(|c| rotation_angle_between(&c.pose.rotation, &o.pose.rotation).to_degrees())
            .collect();
        let nearest = (0..clusters.len())
            .min_by(|&a, &b| angles[a].total_cmp(&angles[b]))
            .unwrap();
        let k = finepose::Intrinsics::new(o.focal_px, 640, 480).unwrap();
        let cam = finepose::Camera {
            intrinsics: k,
            pose: o.pose,
        };
        // true scale: diameter of the projection vs the cluster's canonical diameter
        let v = mesh.positions();
        let proj: Vec<Point2> = v.iter().filter_map(|x| cam.project(x)).collect();
        let (mut lo, mut hi) = (Point2::new(1e9, 1e9), Point2::new(-1e9, -1e9));
        for p in &proj {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let diag = (hi - lo).norm();
        let b = mesh.bounds();
        let zc = o.pose.apply(&b.centre()).z;
        let true_scale = 120.0 / (o.focal_px * b.size().norm() / zc);
        let mut right = std::collections::BTreeSet::new();
        let mut right_n = 0;
        let mut at_scale = 0;
        for c in s.correspondences() {
            let sr = (c.scale as f64 / true_scale).ln().abs();
            if sr < 0.3 && angles[c.cluster] < 30.0 {
                at_scale += 1;
            }
            if let Some(p) = cam.project(&c.model_xyz) {
                if (p - Point2::new(c.pixel.x, c.pixel.y)).norm() < 10.0
                    && sr < 0.3
                    && angles[c.cluster] < 30.0
                {
                    right.insert(c.point);
                    right_n += 1;
                }
            }
        }
        println!(
            "   true scale {true_scale:.2}: right-view right-scale good pts {} ({} dets of {} at that view+scale)",
            right.len(),
            right_n,
            at_scale
        );
        let mut per_cluster = vec![0usize; clusters.len()];
        let mut scales = Vec::new();
        let mut good_pts = std::collections::BTreeSet::new();
        let mut good_near = std::collections::BTreeSet::new();
        for c in s.correspondences() {
            if let Some(p) = cam.project(&c.model_xyz) {
                if (p - Point2::new(c.pixel.x, c.pixel.y)).norm() < 10.0 {
                    per_cluster[c.cluster] += 1;
                    scales.push(c.scale);
                    good_pts.insert(c.point);
                    if angles[c.cluster] < 35.0 {
                        good_near.insert(c.point);
                    }
                }
            }
        }
        scales.sort_by(f32::total_cmp);
        let mut all_per_cluster = vec![0usize; clusters.len()];
        let mut all_scales = std::collections::BTreeMap::new();
        for c in s.correspondences() {
            all_per_cluster[c.cluster] += 1;
            *all_scales.entry((c.scale * 100.0) as i32).or_insert(0) += 1;
        }
        let _ = (all_per_cluster, all_scales);
        let mut top: Vec<(usize, usize)> = per_cluster
            .iter()
            .cloned()
            .enumerate()
            .filter(|x| x.1 > 0)
            .collect();
        top.sort_by_key(|x| std::cmp::Reverse(x.1));
        let desc: Vec<String> = top
            .iter()
            .take(5)
            .map(|(c, n)| format!("c{c}({:.0}°):{n}", angles[*c]))
            .collect();
        println!(
            "{stem} {:16} diag {diag:.0} nearest c{nearest} {:.0}° | good pts {} (near-view {}) | scales {:?} | {}",
            o.model,
            angles[nearest],
            good_pts.len(),
            good_near.len(),
            scales
                .iter()
                .step_by((scales.len() / 4).max(1))
                .collect::<Vec<_>>(),
            desc.join(" ")
        );
    }
}
#[allow(dead_code)]
fn unused() {}
