//! Prints the time of each image-feature stage on one photo (median of N runs, one thread),
//! beside one-thread OpenCV / scikit-image times from `scripts/bench_opencv.py` when a Python with
//! them is available (`$FINEPOSE_PYTHON`, else `.venv/bin/python`).
//!
//! Usage: `cargo run --release --bin bench_features -- [PHOTO] [N]`
//! (default `tests/data/fetched/photos/stuff.jpg`, 640×480, fetched by `scripts/fetch_photos.sh`; N = 21).
//!
//! `cargo run --release --bin bench_features -- --json [PHOTO] [N]` instead runs the stages of
//! [`finepose::bench::FeatureBench`] (the work the wasm bench of `scripts/bench/features.mjs` times)
//! and prints one JSON object `{photo, width, height, runs, stages: {name: [ms, ...]}}`.

use std::collections::BTreeMap;
use std::time::Instant;

use finepose::image::canny::{CannyParams, canny, canny_auto};
use finepose::image::distance::distance_transform;
use finepose::image::gaussian::gaussian_blur;
use finepose::image::gradient::sobel;
use finepose::image::gray::rgb_to_gray;
use finepose::image::hog::{PyramidParams, hog, hog_pyramid};
use finepose::image::hough::{HoughParams, hough_lines, line_segments};
use finepose::image::lbp::{LbpMethod, local_binary_pattern};
use finepose::image::superpixels::{SuperpixelParams, felzenszwalb_rgb};

fn median_ms<T>(n: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut ts: Vec<f64> = (0..n)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts[ts.len() / 2]
}

/// The `--json` mode: every [`finepose::bench::FEATURE_STAGES`] stage `n` times, interleaved
/// (stage 0, 1, ..., then again) so that a burst of load on the machine spreads over all stages.
fn stages_json(photo: &str, n: usize) {
    let bench = std::fs::read(photo)
        .map_err(|e| format!("cannot read {photo}: {e} (run scripts/fetch_photos.sh first)"))
        .and_then(|bytes| {
            let p = finepose::image::decode::decode_image(&bytes, &Default::default())
                .map_err(|e| e.to_string())?;
            finepose::bench::FeatureBench::new(p.rgb).map_err(|e| e.to_string())
        });
    let bench = match bench {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let stages = finepose::bench::FEATURE_STAGES;
    let mut times = vec![Vec::with_capacity(n); stages.len()];
    for _ in 0..n {
        for (i, t) in times.iter_mut().enumerate() {
            let t0 = Instant::now();
            if let Err(e) = std::hint::black_box(bench.run(i)) {
                eprintln!("{}: {e}", stages[i]);
                std::process::exit(1);
            }
            t.push(t0.elapsed().as_secs_f64() * 1e3);
        }
    }
    let (w, h) = bench.size();
    let map: serde_json::Map<String, serde_json::Value> = stages
        .iter()
        .zip(times)
        .map(|(s, t)| ((*s).to_owned(), serde_json::json!(t)))
        .collect();
    println!(
        "{}",
        serde_json::json!({"photo": photo, "width": w, "height": h, "runs": n, "stages": map})
    );
}

fn main() {
    let mut args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--json") {
        args.remove(1);
        let photo = args
            .get(1)
            .cloned()
            .unwrap_or_else(|| "tests/data/fetched/photos/stuff.jpg".into());
        let n: usize = args
            .get(2)
            .and_then(|s| s.parse().ok())
            .unwrap_or(21)
            .max(1);
        return stages_json(&photo, n);
    }
    let photo = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| "tests/data/fetched/photos/stuff.jpg".into());
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(21);
    // Through the pipeline's decoder (Exif orientation, limits): the working image it times.
    let rgb = match std::fs::read(&photo)
        .map_err(|e| e.to_string())
        .and_then(|b| {
            finepose::image::decode::decode_image(&b, &Default::default())
                .map_err(|e| e.to_string())
        }) {
        Ok(p) => p.rgb,
        Err(e) => {
            eprintln!("cannot read {photo}: {e} (run scripts/fetch_photos.sh first)");
            std::process::exit(1);
        }
    };
    let g = rgb_to_gray(&rgb).expect("a decoded photo is not empty");
    let g8 = image::DynamicImage::ImageRgb8(rgb.clone()).to_luma8();
    let gq = finepose::image::gray::GrayF32::from_luma8(&g8).expect("not empty");
    let edges = canny(&gq, 50.0, 150.0).expect("valid thresholds");
    let (auto_edges, _) = canny_auto(&g, &CannyParams::default()).expect("valid params");
    let eg = auto_edges.to_gray();
    let (w, h) = (g.width, g.height);
    let hp = HoughParams::default();
    let lines = hough_lines(&edges, &hp).expect("valid params");
    let small = ((w as f64 * 0.87) as u32, (h as f64 * 0.87) as u32);

    let mut rows: Vec<(&str, f64, usize)> = Vec::new();
    let few = (n / 4).max(3);
    rows.push(("gray", median_ms(n, || rgb_to_gray(&rgb)), n));
    rows.push(("gaussian σ=1.4", median_ms(n, || gaussian_blur(&g, 1.4)), n));
    rows.push(("sobel", median_ms(n, || sobel(&g)), n));
    rows.push(("canny 50/150", median_ms(n, || canny(&gq, 50.0, 150.0)), n));
    rows.push((
        "canny auto (σ=1.4, q=0.9)",
        median_ms(n, || canny_auto(&g, &CannyParams::default())),
        n,
    ));
    rows.push((
        "distance transform",
        median_ms(n, || distance_transform(&edges)),
        n,
    ));
    rows.push((
        "resize (one level)",
        median_ms(n, || eg.resize_area(small.0, small.1)),
        n,
    ));
    rows.push(("hog 8 px", median_ms(n, || hog(&eg, 8)), n));
    rows.push((
        "hog pyramid (5/octave)",
        median_ms(few, || hog_pyramid(&eg, &PyramidParams::default())),
        few,
    ));
    rows.push(("fine hog 2 px", median_ms(n, || hog(&eg, 2)), n));
    rows.push(("hough lines", median_ms(n, || hough_lines(&edges, &hp)), n));
    rows.push((
        "segments (all lines)",
        median_ms(n, || {
            lines
                .iter()
                .map(|l| line_segments(&edges, l, 20.0, 3.0).len())
                .sum::<usize>()
        }),
        n,
    ));
    rows.push((
        "superpixels",
        median_ms(few, || felzenszwalb_rgb(&rgb, &SuperpixelParams::default())),
        few,
    ));
    rows.push((
        "lbp 8,1 uniform",
        median_ms(few, || local_binary_pattern(&g, 8, 1.0, LbpMethod::Uniform)),
        few,
    ));

    let python = std::env::var("FINEPOSE_PYTHON").ok().or_else(|| {
        std::path::Path::new(".venv/bin/python")
            .exists()
            .then(|| ".venv/bin/python".to_string())
    });
    let reference: BTreeMap<String, f64> = python
        .and_then(|py| {
            let out = std::process::Command::new(py)
                .args(["scripts/bench_opencv.py", &photo, &n.to_string()])
                .output()
                .ok()?;
            if !out.status.success() {
                eprintln!(
                    "bench_opencv.py failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                return None;
            }
            serde_json::from_slice(&out.stdout).ok()
        })
        .unwrap_or_default();
    let alias = |s: &str| -> Option<f64> {
        reference.get(s).copied().or_else(|| match s {
            "superpixels" => reference.get("superpixels (skimage)").copied(),
            "lbp 8,1 uniform" => reference.get("lbp 8,1 uniform (skimage)").copied(),
            _ => None,
        })
    };
    println!("image features on {photo} ({w}×{h}), one thread, median of N runs");
    println!(
        "{:<28} {:>4} {:>11} {:>13} {:>9}",
        "stage", "N", "finepose ms", "reference ms", "ratio"
    );
    for (name, ms, runs) in rows {
        match alias(name) {
            Some(r) => println!("{name:<28} {runs:>4} {ms:>11.3} {r:>13.3} {:>8.2}×", ms / r),
            None => println!("{name:<28} {runs:>4} {ms:>11.3} {:>13} {:>9}", "–", ""),
        }
    }
    println!(
        "reference: OpenCV {} one thread (cv2.setNumThreads(1)); superpixels and LBP: scikit-image",
        if reference.is_empty() {
            "(not run)"
        } else {
            ""
        }
    );
}
