//! Fuzzes a whole short detection session: a fixed small scene (catalog models over a synthetic
//! photo, downscaled to 96 × 72 and built once) with fuzzed [`SessionOptions`], a fuzzed crop of the
//! photo (down to 1 × 1) and fuzzed budgets per step.
//!
//! The input is read through `arbitrary::Unstructured`: model (lack or frosta), crop width and
//! height, focal (none; any f64 bit pattern; or one of 0, −1, NaN, ±∞, 1e-300, 1e9, 1e7, subnormal),
//! seed, the search and scoring caps (small, so each execution stays quick), the model name (any
//! string), then a budget of units per step and a step count. `Session::new` must either refuse the
//! options with an error whose message is a sentence or accept them; every step must return
//! progress or an error, never panic.
//! Invariants: progress has `done ≤ total` unless the stage grows; when finished, the result has at
//! most `report_top` detections, all finite, named after the model, sorted best first.
#![no_main]

use finepose::eval::scenes::fixture::catalog_scene;
use finepose::image::decode::Photo;
use finepose::model::mesh::Mesh;
use finepose::session::{Session, SessionOptions, Units};
use libfuzzer_sys::arbitrary::{Result as ArbResult, Unstructured};
use libfuzzer_sys::fuzz_target;
use std::sync::LazyLock;

/// The photo's working size: small, so that the image stages of one execution take microseconds.
const W: u32 = 96;
const H: u32 = 72;
/// Units of work an execution may do at most (the model and detector stages are the slow ones).
const MAX_UNITS: usize = 400;

struct Fixture {
    mesh: Mesh,
    photo: Photo,
}

fn fixture(name: &str, seed: u64) -> Fixture {
    let (mesh, scene) = catalog_scene(name, seed, 0).expect("catalog scene");
    let (w0, h0) = scene.image.dimensions();
    let rgb = image::imageops::resize(&scene.image, W, H, image::imageops::FilterType::Triangle);
    // As decode_image would record it: working pixels per original pixel.
    let photo = Photo { rgb, scale: f64::from(W) / f64::from(w0), original_width: w0, original_height: h0 };
    Fixture { mesh, photo }
}

static FIXTURES: LazyLock<[Fixture; 2]> = LazyLock::new(|| [fixture("lack", 11), fixture("frosta", 12)]);

const SPECIAL_FOCALS: [f64; 10] = [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-300, 1e9, 1e7, f64::MIN_POSITIVE / 2.0, 1.0];

struct Input {
    model: usize,
    crop: (u32, u32),
    options: SessionOptions,
    units_per_step: usize,
    steps: usize,
}

fn input(u: &mut Unstructured<'_>) -> ArbResult<Input> {
    let model = usize::from(u.arbitrary::<bool>()?);
    let crop = (u.int_in_range(1..=W)?, u.int_in_range(1..=H)?);
    let focal_px = match u.int_in_range(0u8..=3)? {
        0 => None,
        1 => Some(f64::from_bits(u.arbitrary::<u64>()?)),
        2 => Some(SPECIAL_FOCALS[u.choose_index(SPECIAL_FOCALS.len())?]),
        // A plausible focal length of the original 640-px photo, 10 px to 10 000 px.
        _ => Some(10.0 + f64::from(u.int_in_range(0u32..=9990)?)),
    };
    let options = SessionOptions {
        focal_px,
        seed: u.arbitrary()?,
        candidates_per_seed: u.int_in_range(0..=6)?,
        iterations_per_seed: u.int_in_range(0..=40)?,
        score_top: u.int_in_range(0..=12)?,
        refine_top: u.int_in_range(0..=3)?,
        refine_iterations: u.int_in_range(0..=3)?,
        report_top: u.int_in_range(0..=6)?,
        model_name: u.arbitrary::<&str>().map(str::to_owned).unwrap_or_default(),
    };
    let units_per_step = u.int_in_range(0..=64)?;
    let steps = u.int_in_range(1..=200)?;
    Ok(Input { model, crop, options, units_per_step, steps })
}

fuzz_target!(|data: &[u8]| {
    let Ok(inp) = input(&mut Unstructured::new(data)) else { return };
    let f = &FIXTURES[inp.model];
    let (cw, ch) = inp.crop;
    let rgb = image::imageops::crop_imm(&f.photo.rgb, (W - cw) / 2, (H - ch) / 2, cw, ch).to_image();
    let photo = Photo { rgb, ..f.photo.clone() };
    let report_top = inp.options.report_top;
    let name = inp.options.model_name.clone();
    let mut s = match Session::new(f.mesh.clone(), photo, inp.options) {
        Ok(s) => s,
        Err(e) => {
            assert!(e.to_string().len() > 10, "{e}");
            return;
        }
    };
    let mut units = 0;
    for _ in 0..inp.steps {
        match s.step(&mut Units(inp.units_per_step)) {
            Ok(p) => {
                if p.finished {
                    let r = s.result().expect("a finished session has a result");
                    assert!(r.detections.len() <= report_top);
                    assert!(r.detections.windows(2).all(|w| w[0].score >= w[1].score), "sorted best first");
                    for d in &r.detections {
                        assert_eq!(d.model, name);
                        assert!(d.score.is_finite() && d.focal_px.is_finite() && d.focal_px > 0.0, "{d:?}");
                        assert!(d.pose.rotation.iter().chain(d.pose.translation.iter()).all(|v| v.is_finite()), "{d:?}");
                        let b = &d.bbox;
                        assert!([b.x0, b.y0, b.x1, b.y1].iter().all(|v| v.is_finite()), "{d:?}");
                    }
                    return;
                }
            }
            Err(e) => {
                assert!(e.to_string().len() > 10, "{e}");
                return;
            }
        }
        // Each step does at least one unit and at most units_per_step + 1.
        units += inp.units_per_step + 1;
        if units > MAX_UNITS {
            return;
        }
    }
});
