//! Verification-score data: the candidates of the session on each scene of a folder, one JSON line
//! each: scene, kind (`pre`: a scored candidate before refinement, with `err_refined` when it was
//! refined; `refined`: a refined, verified candidate, with its pose: R column-major, then t),
//! symmetric Eq. 9 error, and the candidate's features (`verification_features` in
//! src/session/weights.rs), with `extra`, evidence under test that the session does not use
//! ([`extra`]); `pair`: for the verification's best [`PAIR_TOP`] refined candidates, every pair's
//! errors, scores and the evidence of the edges each has and the other lacks ([`own_edges`]).
//! Neither helped (docs/history/RESULTS-log.md, session 11).
//! `collect_verify SCENES N known|unknown [FIRST] > out.jsonl`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::render::{EdgeOptions, RenderOptions, Renderer};
use finepose::score::refine::{render_coverage_counts_of, render_covered_pixels};
use finepose::score::{PhotoFeatures, features::window};
use finepose::session::{Session, SessionOptions, Stage, Units};

/// Candidate verification evidence under test (not in the session): the oriented coverage of the
/// rendered creases and depth edges alone at 1.5/3/5 px and ln(1 + their count); of the silhouette
/// alone at 3 px; of the photo's edges inside the mask (eroded by 3 px), the fraction within 3 px
/// of a rendered edge, and their density (per mask pixel).
fn extra(
    renderer: &mut Renderer,
    mesh: &finepose::Mesh,
    photo: &PhotoFeatures,
    c: &finepose::score::Proposal,
) -> Vec<f64> {
    let (w, h) = (photo.width, photo.height);
    let (Ok(cam), Some(roi)) = (c.camera(w, h), window(mesh, c, w, h)) else {
        return vec![0.0; 8];
    };
    let render = renderer.render_with(mesh, &cam, &RenderOptions::default().roi(roi));
    let inner = EdgeOptions {
        silhouette: false,
        ..EdgeOptions::default()
    };
    let outer = EdgeOptions {
        creases: false,
        depth: false,
        ..EdgeOptions::default()
    };
    let (ci, ni) = render_coverage_counts_of(render, &inner, photo, &[1.5, 3.0, 5.0])
        .unwrap_or((vec![0; 3], 0));
    let (co, no) = render_coverage_counts_of(render, &outer, photo, &[3.0]).unwrap_or((vec![0], 0));
    let f = |a: usize, n: usize| if n > 0 { a as f64 / n as f64 } else { 0.0 };
    let edges = render.edge_map(&EdgeOptions::default());
    let mask = render.mask();
    let [ox, oy] = render.origin;
    let (rw, rh) = (mask.width as i64, mask.height as i64);
    let m = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < rw && y < rh && mask.data[(y * rw + x) as usize] != 0
    };
    let e =
        |x: i64, y: i64| x >= 0 && y >= 0 && x < rw && y < rh && edges.is_edge(x as u32, y as u32);
    let (mut area, mut total, mut explained) = (0usize, 0usize, 0usize);
    for y in 0..rh {
        for x in 0..rw {
            if !(m(x, y) && m(x - 3, y) && m(x + 3, y) && m(x, y - 3) && m(x, y + 3)) {
                continue;
            }
            area += 1;
            if !photo.edges.is_edge(x as u32 + ox, y as u32 + oy) {
                continue;
            }
            total += 1;
            if (-3..=3).any(|dy| (-3..=3).any(|dx| e(x + dx, y + dy))) {
                explained += 1;
            }
        }
    }
    vec![
        f(ci[0], ni),
        f(ci[1], ni),
        f(ci[2], ni),
        (1.0 + ni as f64).ln(),
        f(co[0], no),
        f(explained, total),
        f(total, area),
        (1.0 + total as f64).ln(),
    ]
}

/// Candidates compared pairwise (by verification score).
const PAIR_TOP: usize = 5;

/// The rendered edge pixels of `c` with their coverage at 3 px (photo pixels).
fn covered(
    renderer: &mut Renderer,
    mesh: &finepose::Mesh,
    photo: &PhotoFeatures,
    c: &finepose::score::Proposal,
) -> Vec<([u32; 2], bool)> {
    let (w, h) = (photo.width, photo.height);
    let (Ok(cam), Some(roi)) = (c.camera(w, h), window(mesh, c, w, h)) else {
        return Vec::new();
    };
    render_covered_pixels(
        renderer.render_with(mesh, &cam, &RenderOptions::default().roi(roi)),
        photo,
        3.0,
    )
}

/// Of `a`'s edge pixels, those farther than 3 px (Chebyshev) from every edge pixel of `b`: their
/// number and the fraction of them covered.
fn own_edges(a: &[([u32; 2], bool)], b: &[([u32; 2], bool)], w: u32, h: u32) -> (usize, f64) {
    let mut near = vec![false; (w * h) as usize];
    for &([x, y], _) in b {
        for yy in y.saturating_sub(3)..(y + 4).min(h) {
            for xx in x.saturating_sub(3)..(x + 4).min(w) {
                near[(yy * w + xx) as usize] = true;
            }
        }
    }
    let own: Vec<bool> = a
        .iter()
        .filter(|([x, y], _)| !near[(y * w + x) as usize])
        .map(|&(_, c)| c)
        .collect();
    let n = own.len();
    (
        n,
        if n > 0 {
            own.iter().filter(|&&c| c).count() as f64 / n as f64
        } else {
            0.0
        },
    )
}

fn main() {
    let common::SceneArgs {
        dir,
        n,
        known,
        first,
    } = common::SceneArgs::from_env();
    let dir = dir.as_path();
    for i in first..first + n {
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
            focal_px: known.then_some(o.focal_px),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let sym = detect_symmetry(&mesh);
        let err = |c: &finepose::session::ScoredCandidate| {
            symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose)
        };
        let pre: Vec<_> = s
            .scored()
            .iter()
            .map(|c| (err(c), s.verification_features(c)))
            .collect();
        s.run(|_| {}).unwrap();
        let mut renderer = Renderer::new();
        let scene = format!("{}/{stem}", dir.display());
        for (c, (e, x)) in s.scored().iter().zip(&pre) {
            let Some(x) = x else { continue };
            let refined = c.coverage.is_some().then(|| err(c));
            println!(
                "{}",
                serde_json::json!({"scene": scene, "model": o.model, "kind": "pre", "err": e, "err_refined": refined, "x": x})
            );
        }
        let mut top: Vec<_> = s
            .scored()
            .iter()
            .filter(|c| c.coverage.is_some())
            .filter_map(|c| Some((s.verification_score(c)?, c)))
            .collect();
        top.sort_by(|a, b| b.0.total_cmp(&a.0));
        top.truncate(PAIR_TOP);
        let (pw, ph) = (
            s.photo_features().unwrap().width,
            s.photo_features().unwrap().height,
        );
        let px: Vec<_> = top
            .iter()
            .map(|(_, c)| {
                covered(
                    &mut renderer,
                    s.mesh(),
                    s.photo_features().unwrap(),
                    &c.proposal,
                )
            })
            .collect();
        for i in 0..top.len() {
            for j in i + 1..top.len() {
                let (ni, di) = own_edges(&px[i], &px[j], pw, ph);
                let (nj, dj) = own_edges(&px[j], &px[i], pw, ph);
                let (ci, cj) = (px[i].len(), px[j].len());
                println!(
                    "{}",
                    serde_json::json!({"scene": scene, "model": o.model, "kind": "pair", "ei": err(top[i].1), "ej": err(top[j].1), "si": top[i].0, "sj": top[j].0,
                    "xi": s.verification_features(top[i].1), "xj": s.verification_features(top[j].1), "pair": [ni, di, ci, nj, dj, cj]})
                );
            }
        }
        for c in s.scored().iter().filter(|c| c.coverage.is_some()) {
            let Some(x) = s.verification_features(c) else {
                continue;
            };
            let (r, t) = (c.proposal.pose.rotation, c.proposal.pose.translation);
            let pose: Vec<f64> = r.iter().copied().chain(t.iter().copied()).collect();
            let extra = extra(
                &mut renderer,
                s.mesh(),
                s.photo_features().unwrap(),
                &c.proposal,
            );
            println!(
                "{}",
                serde_json::json!({"scene": scene, "model": o.model, "kind": "refined", "err": err(c), "x": x, "extra": extra, "pose": pose})
            );
        }
    }
}
