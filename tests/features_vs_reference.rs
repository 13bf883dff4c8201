//! Image features against references nobody here wrote (OpenCV, scikit-image) on real photographs.
//!
//! The references come from `tests/reference/make_refs.py` (run after `scripts/fetch_photos.sh`),
//! in the directory `$FINEPOSE_REFS` (default `tests/data/fetched/refs`). Missing references fail
//! the tests with a message naming the scripts; they are never skipped silently.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use std::path::{Path, PathBuf};

use finepose::image::canny::{EdgeMap, canny};
use finepose::image::distance::distance_transform;
use finepose::image::gray::GrayF32;
use finepose::image::hough::{HoughParams, hough_lines};
use serde_json::Value;

fn refs_dir() -> PathBuf {
    let dir = std::env::var("FINEPOSE_REFS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/fetched/refs")
        });
    if !dir.join("refs.json").exists() {
        panic!(
            "reference outputs are missing in {}: run `bash scripts/fetch_photos.sh` and then \
             `$FINEPOSE_PYTHON tests/reference/make_refs.py` (a Python with opencv-python-headless and \
             scikit-image), or point FINEPOSE_REFS at a directory that holds refs.json",
            dir.display()
        );
    }
    dir
}

fn meta() -> (PathBuf, Vec<Value>) {
    let dir = refs_dir();
    let text = std::fs::read_to_string(dir.join("refs.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    (dir, v["photos"].as_array().unwrap().clone())
}

fn gray(dir: &Path, name: &str) -> GrayF32 {
    let img = image::open(dir.join(format!("{name}_gray.png")))
        .unwrap()
        .to_luma8();
    GrayF32::from_luma8(&img).unwrap()
}

fn ref_edges(dir: &Path, name: &str) -> EdgeMap {
    let img = image::open(dir.join(format!("{name}_canny.png")))
        .unwrap()
        .to_luma8();
    let (w, h) = img.dimensions();
    EdgeMap::from_raw(w, h, img.into_raw()).unwrap()
}

fn read_le<const N: usize, T>(path: PathBuf, f: fn([u8; N]) -> T) -> Vec<T> {
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bytes
        .chunks_exact(N)
        .map(|c| f(c.try_into().unwrap()))
        .collect()
}

/// Fraction of `a`'s edge pixels within one pixel (8-neighbourhood) of an edge of `b`.
fn matched_fraction(a: &EdgeMap, b: &EdgeMap) -> f64 {
    let pts = a.points();
    let hit = pts
        .iter()
        .filter(|&&(x, y)| {
            (-1i64..=1).any(|dy| {
                (-1i64..=1).any(|dx| {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    nx >= 0 && ny >= 0 && b.is_edge(nx as u32, ny as u32)
                })
            })
        })
        .count();
    if pts.is_empty() {
        1.0
    } else {
        hit as f64 / pts.len() as f64
    }
}

#[test]
#[ignore = "needs the OpenCV / scikit-image references (scripts/prepare-test-data.sh, Python); scripts/test.sh runs it"]
fn canny_matches_opencv_with_the_same_thresholds() {
    let (dir, photos) = meta();
    for p in &photos {
        let name = p["name"].as_str().unwrap();
        let (low, high) = (
            p["canny"]["low"].as_f64().unwrap() as f32,
            p["canny"]["high"].as_f64().unwrap() as f32,
        );
        let ours = canny(&gray(&dir, name), low, high).unwrap();
        let theirs = ref_edges(&dir, name);
        let precision = matched_fraction(&ours, &theirs);
        let recall = matched_fraction(&theirs, &ours);
        let f1 = 2.0 * precision * recall / (precision + recall);
        let exact = ours
            .data
            .iter()
            .zip(&theirs.data)
            .filter(|(a, b)| a == b)
            .count() as f64
            / ours.data.len() as f64;
        println!(
            "canny {name}: F1 {f1:.4} (P {precision:.4}, R {recall:.4}), pixel agreement {exact:.5}, edges {} vs {}",
            ours.count(),
            theirs.count()
        );
        assert!(f1 >= 0.95, "{name}: Canny F1 {f1} < 0.95");
    }
}

#[test]
#[ignore = "needs the OpenCV / scikit-image references (scripts/prepare-test-data.sh, Python); scripts/test.sh runs it"]
fn distance_transform_matches_opencv_precise() {
    let (dir, photos) = meta();
    for p in &photos {
        let name = p["name"].as_str().unwrap();
        let edges = ref_edges(&dir, name);
        let theirs = read_le(dir.join(format!("{name}_dist.f32")), f32::from_le_bytes);
        let dt = distance_transform(&edges);
        let ours = dt.distances();
        assert_eq!(ours.len(), theirs.len());
        let max_err = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        println!(
            "distance {name}: max |ours − cv2| = {max_err:e} px over {} px",
            ours.len()
        );
        assert!(
            max_err <= 1e-3,
            "{name}: distance transform error {max_err} px > 1e-3"
        );
        // Nearest edges are edges at the reported distance.
        for i in (0..ours.len()).step_by(97) {
            let (x, y) = (
                (i % edges.width as usize) as u32,
                (i / edges.width as usize) as u32,
            );
            let (nx, ny) = dt.nearest_edge(x, y).unwrap();
            assert!(edges.is_edge(nx, ny));
            let d = ((nx as f32 - x as f32).powi(2) + (ny as f32 - y as f32).powi(2)).sqrt();
            assert!((d - ours[i]).abs() < 1e-4);
        }
    }
}

#[test]
#[ignore = "needs the OpenCV / scikit-image references (scripts/prepare-test-data.sh, Python); scripts/test.sh runs it"]
fn hough_lines_match_opencv_on_the_same_edge_map() {
    let (dir, photos) = meta();
    for p in &photos {
        let name = p["name"].as_str().unwrap();
        let edges = ref_edges(&dir, name);
        let hp = &p["hough"];
        let params = HoughParams {
            theta_step_deg: hp["theta_deg"].as_f64().unwrap(),
            rho_step: hp["rho"].as_f64().unwrap(),
            threshold: hp["threshold"].as_u64().unwrap() as u32,
            max_lines: 10_000,
            suppress_theta_deg: 0.0,
            suppress_rho_px: 0.0,
        };
        let ours = hough_lines(&edges, &params).unwrap();
        let theirs: Vec<(f64, f64, u32)> = hp["lines"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| {
                let (rho, th) = (l[0].as_f64().unwrap(), l[1].as_f64().unwrap());
                // OpenCV votes with pixel indices; ours with pixel centres (k + 0.5).
                (
                    rho + 0.5 * (th.cos() + th.sin()),
                    th,
                    l[2].as_u64().unwrap() as u32,
                )
            })
            .collect();
        let top = theirs.len().min(10);
        assert!(
            top >= 10 || theirs.len() == ours.len(),
            "{name}: only {} reference lines",
            theirs.len()
        );
        let floor_votes = theirs[top - 1].2;
        let candidates: Vec<_> = ours.iter().filter(|l| l.votes >= floor_votes).collect();
        let mut exact_votes = 0;
        for (k, &(rho, th, votes)) in theirs[..top].iter().enumerate() {
            let m = candidates
                .iter()
                .find(|l| (l.theta - th).abs() <= 1f64.to_radians() && (l.rho - rho).abs() <= 1.0);
            let m = m.unwrap_or_else(|| panic!("{name}: OpenCV line {k} (θ {th}, ρ {rho}, {votes} votes) has no match among our strongest"));
            exact_votes += (m.votes == votes) as usize;
        }
        println!(
            "hough {name}: the {top} strongest OpenCV lines all matched (same votes for {exact_votes})"
        );
    }
}

fn boundaries(labels: &[u32], w: usize, h: usize) -> EdgeMap {
    let mut b = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let l = labels[y * w + x];
            if (x + 1 < w && labels[y * w + x + 1] != l)
                || (y + 1 < h && labels[(y + 1) * w + x] != l)
            {
                b[y * w + x] = 1;
            }
        }
    }
    EdgeMap::from_raw(w as u32, h as u32, b).unwrap()
}

/// Fraction of `a`'s pixels within Chebyshev distance `tol` of a pixel of `b`.
fn within(a: &EdgeMap, b: &EdgeMap, tol: f32) -> f64 {
    let dt = distance_transform(b);
    let pts = a.points();
    pts.iter()
        .filter(|&&(x, y)| dt.dist(x, y) <= tol * std::f32::consts::SQRT_2 + 1e-3)
        .count() as f64
        / pts.len().max(1) as f64
}

#[test]
#[ignore = "needs the OpenCV / scikit-image references (scripts/prepare-test-data.sh, Python); scripts/test.sh runs it"]
fn superpixels_match_skimage_felzenszwalb() {
    use finepose::image::superpixels::{SuperpixelParams, felzenszwalb_rgb};
    let (dir, photos) = meta();
    for p in &photos {
        let name = p["name"].as_str().unwrap();
        let fh = &p["felzenszwalb"];
        let params = SuperpixelParams {
            scale: fh["scale"].as_f64().unwrap() as f32,
            sigma: fh["sigma"].as_f64().unwrap() as f32,
            min_size: fh["min_size"].as_u64().unwrap() as u32,
        };
        let rgb = image::open(dir.join(format!("{name}_rgb.png")))
            .unwrap()
            .to_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        let ours = felzenszwalb_rgb(&rgb, &params).unwrap();
        let theirs: Vec<u32> = read_le(dir.join(format!("{name}_fh.i32")), i32::from_le_bytes)
            .into_iter()
            .map(|v| v as u32)
            .collect();
        let n_ref = fh["segments"].as_u64().unwrap() as f64;
        let rel = (ours.count as f64 - n_ref).abs() / n_ref;
        let (bo, bt) = (boundaries(&ours.labels, w, h), boundaries(&theirs, w, h));
        let (r1, r2) = (within(&bt, &bo, 1.0), within(&bt, &bo, 2.0));
        let same = ours
            .labels
            .iter()
            .zip(&theirs)
            .filter(|(a, b)| a == b)
            .count() as f64
            / theirs.len() as f64;
        println!(
            "superpixels {name}: {} segments vs {n_ref} ({:.1} %), boundary recall {r1:.4} (1 px) {r2:.4} (2 px), same label {same:.4}",
            ours.count,
            100.0 * rel
        );
        assert!(
            rel <= 0.10,
            "{name}: {} segments vs skimage's {n_ref}",
            ours.count
        );
        assert!(r1 >= 0.9, "{name}: boundary recall {r1} < 0.9 at 1 px");
    }
}

#[test]
#[ignore = "needs the OpenCV / scikit-image references (scripts/prepare-test-data.sh, Python); scripts/test.sh runs it"]
fn lbp_codes_match_skimage() {
    use finepose::image::lbp::{LbpMethod, local_binary_pattern};
    let (dir, photos) = meta();
    for p in &photos {
        let name = p["name"].as_str().unwrap();
        let g = gray(&dir, name);
        for l in p["lbp"].as_array().unwrap() {
            let method = match l["method"].as_str().unwrap() {
                "default" => LbpMethod::Default,
                "ror" => LbpMethod::RotationInvariant,
                "uniform" => LbpMethod::Uniform,
                m => panic!("unknown method {m}"),
            };
            let (pp, r) = (l["p"].as_u64().unwrap() as u32, l["r"].as_f64().unwrap());
            let ours = local_binary_pattern(&g, pp, r, method).unwrap();
            let theirs = read_le(dir.join(l["file"].as_str().unwrap()), u16::from_le_bytes);
            let diff = ours
                .codes
                .iter()
                .zip(&theirs)
                .filter(|(a, b)| a != b)
                .count();
            println!(
                "lbp {name} P={pp} R={r} {method:?}: {diff} of {} codes differ",
                theirs.len()
            );
            assert_eq!(
                diff, 0,
                "{name}: LBP P={pp} R={r} {method:?} differs from skimage at {diff} pixels"
            );
        }
    }
}

/// F1 of two edge maps with a tolerance of `tol` pixels (Euclidean).
fn f1_tol(a: &EdgeMap, b: &EdgeMap, tol: f32) -> f64 {
    let (da, db) = (distance_transform(a), distance_transform(b));
    let frac = |pts: Vec<(u32, u32)>, dt: &finepose::image::distance::DistanceMap| {
        pts.iter()
            .filter(|&&(x, y)| dt.dist(x, y) <= tol + 1e-3)
            .count() as f64
            / pts.len().max(1) as f64
    };
    let (p, r) = (frac(a.points(), &db), frac(b.points(), &da));
    if p + r == 0.0 {
        0.0
    } else {
        2.0 * p * r / (p + r)
    }
}

#[test]
#[ignore = "needs the OpenCV / scikit-image references (scripts/prepare-test-data.sh, Python); scripts/test.sh runs it"]
fn automatic_canny_thresholds_survive_dim_bright_noisy_and_jpeg_photos() {
    use finepose::image::canny::{CannyParams, canny_auto};
    let (dir, photos) = meta();
    let params = CannyParams::default();
    for p in &photos {
        let name = p["name"].as_str().unwrap();
        let g = gray(&dir, name);
        let (base, _) = canny_auto(&g, &params).unwrap();
        let map = |f: &dyn Fn(f32, usize) -> f32| {
            GrayF32::from_raw(
                g.width,
                g.height,
                g.data
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| f(v, i).round().clamp(0.0, 255.0))
                    .collect(),
            )
            .unwrap()
        };
        let dim = map(&|v, _| v * 0.25);
        let bright = map(&|v, _| 160.0 + v * 0.375);
        let mut rng = finepose::rng::Pcg32::new(11, 4);
        let noise: Vec<f32> = (0..g.data.len())
            .map(|_| rng.normal() as f32 * 6.0)
            .collect();
        let noisy = map(&|v, i| v + noise[i]);
        let luma = image::GrayImage::from_raw(
            g.width,
            g.height,
            g.data.iter().map(|&v| v as u8).collect(),
        )
        .unwrap();
        let mut jpeg = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 30)
            .encode_image(&luma)
            .unwrap();
        let jpg = GrayF32::from_luma8(&image::load_from_memory(&jpeg).unwrap().to_luma8()).unwrap();
        for (what, img, min_f1) in [
            ("dim", dim, 0.85),
            ("bright", bright, 0.85),
            ("noisy", noisy, 0.6),
            ("jpeg q30", jpg, 0.6),
        ] {
            let (e, t) = canny_auto(&img, &params).unwrap();
            let f1 = f1_tol(&e, &base, 2.0);
            let ratio = e.count() as f64 / base.count().max(1) as f64;
            println!(
                "canny_auto {name} {what}: F1 {f1:.3} vs the original's edges (2 px), {:.2}× as many edges, thresholds {:.1}/{:.1}",
                ratio, t.low, t.high
            );
            assert!(f1 >= min_f1, "{name} {what}: F1 {f1} < {min_f1}");
            assert!(
                (0.5..2.0).contains(&ratio),
                "{name} {what}: {ratio}× as many edges"
            );
        }
    }
}
