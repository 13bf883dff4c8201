//! Experiment: refine every scored candidate and compare rankings after refinement.
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::render::Renderer;
use finepose::score::refine::oriented_coverage;
use finepose::score::{GlobalScorer, RefineOptions, refine_pose};
use finepose::session::{Session, SessionOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let iters: u32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(12);
    let mut renderer = Renderer::new();
    let mut scorer = GlobalScorer::new();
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
        let v = mesh.positions();
        let sym = detect_symmetry(&mesh);
        let pose_error =
            |v: &[finepose::geometry::Point3],
             a: &finepose::ModelToCamera,
             b: &finepose::ModelToCamera| symmetric_pose_error(v, &sym, a, b);
        let pf = s.photo_features().unwrap();
        let t0 = std::time::Instant::now();
        let ro = RefineOptions {
            max_iterations: iters,
            ..RefineOptions::default()
        };
        let mut rows = Vec::new();
        for c in s.scored() {
            let e0 = pose_error(v, &c.proposal.pose, &o.pose);
            let out = refine_pose(&mut renderer, &mesh, pf, &c.proposal, &ro).unwrap();
            let e1 = pose_error(v, &out.candidate.pose, &o.pose);
            let x = scorer
                .features(&mesh, pf, &out.candidate, c.inliers as u32)
                .unwrap();
            let cov =
                oriented_coverage(&mut renderer, &mesh, pf, &out.candidate, 3.0).unwrap_or(0.0);
            let cov0 = oriented_coverage(&mut renderer, &mesh, pf, &c.proposal, 3.0).unwrap_or(0.0);
            let mut x = x;
            x[12] = cov;
            x[13] = cov0;
            rows.push((e0, e1, out.cost_after, x, c.score, c.inliers));
        }
        let dt = t0.elapsed().as_secs_f64() * 1000.0;
        let best0 = rows.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let best1 = rows.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
        let pick = |f: &dyn Fn(&(f64, f64, f64, [f64; 14], f64, usize)) -> f64| {
            rows.iter()
                .max_by(|a, b| f(a).total_cmp(&f(b)))
                .map(|r| r.1)
                .unwrap_or(f64::NAN)
        };
        let by_cost = pick(&|r| -r.2);
        let by_c10 = pick(&|r| -r.3[3]);
        let by_hog = pick(&|r| r.3[1]);
        let by_hog0 = pick(&|r| r.3[0]);
        let by_cov = pick(&|r| r.3[12]);
        let by_cov_inl = pick(&|r| r.3[12] * (r.5 as f64).sqrt());
        let by_cov0 = rows
            .iter()
            .max_by(|a, b| a.3[13].total_cmp(&b.3[13]))
            .map(|r| r.0)
            .unwrap_or(f64::NAN);
        let bi = rows
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
            .map(|x| x.0)
            .unwrap_or(0);
        let ti = rows
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.3[12].total_cmp(&b.1.3[12]))
            .map(|x| x.0)
            .unwrap_or(0);
        println!(
            "   cov best {:.3} (inl {}) cov top {:.3} (inl {}, err {:.3}) | by cov {by_cov:.3} cov*sqrt(inl) {by_cov_inl:.3} cov0(unrefined) {by_cov0:.3}",
            rows[bi].3[12], rows[bi].5, rows[ti].3[12], rows[ti].5, rows[ti].1
        );
        let geo = |p: &finepose::ModelToCamera| {
            let r = p.rotation;
            let c = -(r.transpose() * p.translation);
            (-r[(1, 1)], c.y)
        };
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by(|&a, &b| rows[b].3[12].total_cmp(&rows[a].3[12]));
        for &j in order.iter().take(4) {
            let c = &s.scored()[j];
            let (u, hgt) = geo(&c.proposal.pose);
            println!(
                "      cov {:.3} err {:.3} up {u:.2} camh {hgt:.2} inl {}",
                rows[j].3[12], rows[j].1, rows[j].5
            );
        }
        {
            let (u, hgt) = geo(&o.pose);
            println!("      GT up {u:.2} camh {hgt:.2}");
        }
        {
            let mut sel = std::collections::BTreeSet::new();
            let mut by = |key: &dyn Fn(usize) -> f64, k: usize| {
                let mut o: Vec<usize> = (0..rows.len()).collect();
                o.sort_by(|&a, &b| key(b).total_cmp(&key(a)));
                for &j in o.iter().take(k) {
                    sel.insert(j);
                }
            };
            by(&|j| rows[j].4, 16);
            by(&|j| rows[j].5 as f64 - rows[j].3[3] * 1e-3, 8);
            by(&|j| rows[j].3[13], 8);
            let pickc = sel
                .iter()
                .max_by(|&&a, &&b| rows[a].3[12].total_cmp(&rows[b].3[12]))
                .map(|&j| rows[j].1)
                .unwrap_or(f64::NAN);
            let bsel = sel.iter().map(|&j| rows[j].1).fold(f64::INFINITY, f64::min);
            println!(
                "SUBSET {stem} n {} pick_by_cov {pickc:.3} best_in_subset {bsel:.3}",
                sel.len()
            );
        }
        let n1 = rows.iter().filter(|r| r.1 < 0.1).count();
        println!(
            "{stem} {:16} n {:3} best0 {best0:.3} best1 {best1:.3} n<0.1 {n1:3} | cost {by_cost:.3} c10 {by_c10:.3} hogm {by_hog:.3} hog {by_hog0:.3} | {dt:.0} ms",
            o.model,
            rows.len()
        );
    }
}
