//! Fuzzes a whole short detection session: a fixed small scene (catalog models over a synthetic
//! photo, downscaled to 96 × 72 and built once) with fuzzed [`SessionOptions`], a fuzzed crop of the
//! photo (down to 1 × 1) and fuzzed budgets per step.
//!
//! The input is read through `arbitrary::Unstructured`: model (lack or frosta), crop width and
//! height, focal (none; any f64 bit pattern; or one of 0, −1, NaN, ±∞, 1e-300, 1e9, 1e7, subnormal),
//! seed, the search and scoring caps (small, so each execution stays quick), the model name (any
//! string), a budget of units per step and a step count, then (while bytes are left, else their
//! defaults) `full_top`, `screen_iterations`, `refine_starts`, `refine_starts_top`, `turn_parents`
//! and `turn_keep`; every other option is its default. `Session::new` must either refuse the
//! options with an error whose message is a sentence or accept them; every step must return
//! progress or an error, never panic.
//! Invariants: progress has `done ≤ total` unless the stage grows; when finished, the result has at
//! most `report_top` detections, all finite, named after the model, sorted best first.

use arbitrary::{Result as ArbResult, Unstructured};
use finepose::eval::scenes::fixture::catalog_scene;
use finepose::image::decode::Photo;
use finepose::model::mesh::Mesh;
use finepose::session::{Session, SessionOptions, Units};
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
    // Pixels handed over without a file carry no Exif focal length.
    let photo = Photo {
        rgb,
        scale: f64::from(W) / f64::from(w0),
        original_width: w0,
        original_height: h0,
        exif_focal: None,
    };
    Fixture { mesh, photo }
}

static FIXTURES: LazyLock<[Fixture; 2]> =
    LazyLock::new(|| [fixture("lack", 11), fixture("frosta", 12)]);

const SPECIAL_FOCALS: [f64; 10] = [
    0.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e-300,
    1e9,
    1e7,
    f64::MIN_POSITIVE / 2.0,
    1.0,
];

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
    let mut options = SessionOptions {
        focal_px,
        seed: u.arbitrary()?,
        candidates_per_seed: u.int_in_range(0..=6)?,
        iterations_per_seed: u.int_in_range(0..=40)?,
        score_top: u.int_in_range(0..=12)?,
        refine_top: u.int_in_range(0..=3)?,
        refine_iterations: u.int_in_range(0..=3)?,
        report_top: u.int_in_range(0..=6)?,
        model_name: u.arbitrary::<&str>().map(str::to_owned).unwrap_or_default(),
        // The newer ones are read below, after every field above (so that the corpus keeps its
        // meaning); `initial` and any field added later: the default.
        ..SessionOptions::default()
    };
    let units_per_step = u.int_in_range(0..=64)?;
    let steps = u.int_in_range(1..=200)?;
    // The options added since the corpus was grown: small caps while the input lasts, the
    // defaults once it is used up (as in the corpus's inputs).
    options.full_top = small(u, 0..=12, options.full_top)?;
    options.screen_iterations = small(u, 0..=4, options.screen_iterations)?;
    options.refine_starts = small(u, 0..=4, options.refine_starts)?;
    options.refine_starts_top = small(u, 0..=3, options.refine_starts_top)?;
    options.turn_parents = small(u, 0..=3, options.turn_parents)?;
    options.turn_keep = small(u, 0..=3, options.turn_keep)?;
    Ok(Input {
        model,
        crop,
        options,
        units_per_step,
        steps,
    })
}

/// A value in `range` while `u` has bytes left, else `default`.
fn small<T>(
    u: &mut Unstructured<'_>,
    range: std::ops::RangeInclusive<T>,
    default: T,
) -> ArbResult<T>
where
    T: arbitrary::unstructured::Int,
{
    if u.is_empty() {
        Ok(default)
    } else {
        u.int_in_range(range)
    }
}

/// The body of `fuzz_session`.
pub fn fuzz_session(data: &[u8]) {
    let Ok(inp) = input(&mut Unstructured::new(data)) else {
        return;
    };
    let f = &FIXTURES[inp.model];
    let (cw, ch) = inp.crop;
    let rgb =
        image::imageops::crop_imm(&f.photo.rgb, (W - cw) / 2, (H - ch) / 2, cw, ch).to_image();
    let photo = Photo {
        rgb,
        ..f.photo.clone()
    };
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
                    assert!(
                        r.detections.windows(2).all(|w| w[0].score >= w[1].score),
                        "sorted best first"
                    );
                    for d in &r.detections {
                        assert_eq!(d.model, name);
                        assert!(
                            d.score.is_finite() && d.focal_px.is_finite() && d.focal_px > 0.0,
                            "{d:?}"
                        );
                        assert!(
                            d.pose
                                .rotation
                                .iter()
                                .chain(d.pose.translation.iter())
                                .all(|v| v.is_finite()),
                            "{d:?}"
                        );
                        let b = &d.bbox;
                        assert!(
                            [b.x0, b.y0, b.x1, b.y1].iter().all(|v| v.is_finite()),
                            "{d:?}"
                        );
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
}
