//! The wasm facade's API called in random orders (issue 30, item 1), in Node
//! (`wasm-pack test --node --release -- --test wasm_orders`). The facade's types take and return
//! `JsValue`s, so a native libFuzzer target cannot call them; this is a seeded random-call-order
//! test instead. For each seed it makes a catalog model and a small photo (96 × 72, a generated
//! scene of the model, so a full run is quick), then calls the `Detector`'s exports in a random
//! order — two detectors on one model, a detector whose model was dropped, steps of 0, 1 and 5 ms,
//! stop, result, every stage view, the result views and the teaching calls, each before, during and
//! after the run, with random arguments (ranks, indices and sizes in and out of range, good and
//! bad poses).
//!
//! What must hold after every call: no panic (a panic in wasm aborts the test); every call returns
//! a value or an `Error` whose message is a sentence; `result()` is `undefined` until the run has
//! finished and then the same JSON on every call, whatever is called after (steps too); a step
//! after the end stays finished; `scorePose`/`snapPose` throw "has not finished" before the end
//! and answer after it; the result views answer exactly for the reported ranks.
//!
//! What Rust cannot express: JS's `model.free()` followed by a use (or a use of a freed
//! `Detector`) is refused by wasm-bindgen's glue before it reaches the facade ("null pointer
//! passed to rust"); in Rust the borrow checker forbids it. What is expressible is done: the
//! `Model` a detector was made from is dropped while the detector runs on.
//!
//! Length: the call table (one arm per export) and its invariants, one program.
#![cfg(target_arch = "wasm32")]

use finepose::eval::scenes::fixture::synthetic_backgrounds;
use finepose::eval::scenes::{SceneConfig, SceneModel, generate};
use finepose::model::catalog::by_name;
use finepose::model::gltf::write_glb;
use finepose::wasm::{Detector, Model, Photo, pose_from_orbit};
use serde::Serialize;
use std::collections::BTreeMap;
use wasm_bindgen::{JsCast, JsError, JsValue};
use wasm_bindgen_test::*;

/// The photo's size: small, so that a whole run takes well under a second.
const W: u32 = 96;
const H: u32 = 72;
/// Seeds (each a model, a photo and its own call order).
const SEEDS: u64 = 6;
/// Random calls per seed while the detectors run (then the runs are driven to their end and as
/// many again are made after it).
const CALLS: usize = 220;

/// xorshift64: the test's own generator, so that each seed is one fixed call order.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())]
    }
}

fn js(v: &serde_json::Value) -> JsValue {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .expect("to JsValue")
}

fn from_js(v: JsValue) -> serde_json::Value {
    serde_wasm_bindgen::from_value(v).expect("a JSON value")
}

/// The message of an export's exception, checked to be a sentence.
fn sentence(e: JsError, what: &str) -> String {
    let v = JsValue::from(e);
    assert!(v.is_instance_of::<js_sys::Error>(), "{what}: not an Error");
    let text = js_sys::Error::from(v)
        .message()
        .as_string()
        .unwrap_or_default();
    assert!(
        text.trim().len() > 10 && text.contains(' ') && !text.contains("unreachable"),
        "{what}: the message {text:?} is not a sentence"
    );
    text
}

/// Calls made, by export: (answered, thrown).
#[derive(Default)]
struct Tally {
    calls: BTreeMap<&'static str, (usize, usize)>,
}

impl Tally {
    /// Counts `r` under `name`; an exception must carry a sentence.
    fn check<T>(
        &mut self,
        name: &'static str,
        what: &str,
        r: Result<T, JsError>,
    ) -> Result<T, String> {
        let e = self.calls.entry(name).or_default();
        match r {
            Ok(v) => {
                e.0 += 1;
                Ok(v)
            }
            Err(err) => {
                e.1 += 1;
                Err(sentence(err, &format!("{what}: {name}")))
            }
        }
    }
    /// Counts a call that cannot throw.
    fn answered(&mut self, name: &'static str) {
        self.calls.entry(name).or_default().0 += 1;
    }
    fn total(&self) -> usize {
        self.calls.values().map(|(a, b)| a + b).sum()
    }
}

fn catalog_model(name: &str) -> Model {
    let m = by_name(name).expect("catalog");
    Model::from_bytes(&write_glb(&m.mesh, m.name), &format!("{name}.glb"))
        .map_err(JsValue::from)
        .expect("loads")
}

/// A generated scene of LACK at 96 × 72: its RGBA pixels, its true focal length and pose.
struct Scene {
    rgba: Vec<u8>,
    focal: f64,
    truth: serde_json::Value,
}

fn scene(index: u64) -> Scene {
    let m = by_name("lack").expect("catalog");
    let config = SceneConfig {
        width: W,
        height: H,
        focal_px: (75.0, 180.0),
        height_px: (30.0, 60.0),
        degrade: false,
        occluded_share: 0.0,
        ..SceneConfig::default()
    };
    let s = generate(
        &[SceneModel {
            name: "lack.glb",
            mesh: &m.mesh,
        }],
        &synthetic_backgrounds(),
        &config,
        17,
        index,
    )
    .expect("scene");
    let rgba = s
        .image
        .pixels()
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    let truth = serde_json::json!({
        "R": s.object.pose.rows(),
        "t": s.object.pose.t_array(),
        "f": s.object.focal_px,
    });
    Scene {
        rgba,
        focal: s.object.focal_px,
        truth,
    }
}

/// How a pose given to `scorePose`/`snapPose` must be answered once the run has finished.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Kind {
    /// The model in view: answered.
    Good,
    /// A legal pose the model may be out of view at: answered or a sentence.
    Odd,
    /// Not a pose (a zero focal length, a matrix that is no rotation, no object): always thrown.
    Bad,
}

/// Random poses for the teaching calls: through `poseFromOrbit` (good and odd sliders) and made by
/// hand (the truth, bad ones).
fn random_pose(
    rng: &mut Rng,
    model: &Model,
    truth: &serde_json::Value,
    tally: &mut Tally,
) -> (JsValue, Kind) {
    match rng.below(6) {
        0 => (js(truth), Kind::Good),
        1 | 2 => {
            let odd = rng.chance(0.3);
            let view = if odd {
                serde_json::json!({
                    "azimuth": rng.range(-720.0, 720.0), "elevation": rng.range(-90.0, 90.0),
                    "roll": rng.range(-180.0, 180.0), "distance": rng.pick(&[-2.0, 0.0, 0.01, 0.2, 40.0, 1e6]),
                    "focal": rng.pick(&[1e-3, 1.0, 100.0, 1e5]), "width": W, "height": H,
                    "x": rng.range(-500.0, 500.0), "y": rng.range(-500.0, 500.0),
                })
            } else {
                serde_json::json!({
                    "azimuth": rng.range(-180.0, 180.0), "elevation": rng.range(5.0, 45.0),
                    "roll": rng.range(-5.0, 5.0), "distance": rng.range(1.5, 3.0),
                    "focal": rng.range(90.0, 160.0), "width": W, "height": H,
                    "x": rng.range(40.0, 56.0), "y": rng.range(30.0, 42.0),
                })
            };
            match tally.check(
                "poseFromOrbit",
                "a random orbit",
                pose_from_orbit(model, js(&view)),
            ) {
                Ok(p) => (p, if odd { Kind::Odd } else { Kind::Good }),
                Err(_) => (js(truth), Kind::Good),
            }
        }
        3 => {
            // The truth moved and turned by hand: legal, perhaps out of view or behind the camera.
            let mut p = truth.clone();
            p["t"][2] = serde_json::json!(rng.pick(&[-1.0, 0.0, 1e-6, 0.3, 1e4]));
            p["t"][0] = serde_json::json!(rng.range(-5.0, 5.0));
            (js(&p), Kind::Odd)
        }
        _ => {
            let bad = match rng.below(7) {
                0 => serde_json::json!({"R": truth["R"], "t": truth["t"], "f": 0}),
                1 => serde_json::json!({"R": truth["R"], "t": truth["t"], "f": -120}),
                2 => {
                    serde_json::json!({"R": [[0, 0, 0], [0, 0, 0], [0, 0, 0]], "t": truth["t"], "f": 120})
                }
                3 => {
                    serde_json::json!({"R": [[2, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 2], "f": 120})
                }
                4 => serde_json::json!({"t": truth["t"], "f": 120}),
                5 => serde_json::json!("front"),
                _ => {
                    let v = js(truth);
                    js_sys::Reflect::set(&v, &"f".into(), &JsValue::from_f64(f64::NAN))
                        .expect("set");
                    return (v, Kind::Bad);
                }
            };
            if rng.chance(0.15) {
                return (JsValue::UNDEFINED, Kind::Bad);
            }
            (js(&bad), Kind::Bad)
        }
    }
}

/// A detector and what the test knows of it.
struct Tracked {
    d: Detector,
    name: String,
    /// Its options (the same key, the same options).
    key: String,
    /// A step said finished (or stop returned a result).
    finished: bool,
    /// The result JSON, once finished: every later `result()` must equal it.
    result: Option<String>,
    /// How many detections it reported.
    reported: usize,
    /// Its run was ended by `stop()` before the end.
    stopped: bool,
}

/// Random detector options: mostly good, some refused (an unknown field, a bad focal length, no
/// detections to report). Returns the options, whether they are good, and a key that is the same
/// for the same options (undefined, null and `{}` are all no options).
fn random_options(rng: &mut Rng, s: &Scene) -> (JsValue, bool, String) {
    let (v, good) = match rng.below(9) {
        0 => return (JsValue::UNDEFINED, true, "{}".into()),
        1 => return (JsValue::NULL, true, "{}".into()),
        2 | 3 => (serde_json::json!({"focal": s.focal}), true),
        4 => (
            serde_json::json!({"focal": s.focal, "seed": rng.below(1000), "top": rng.pick(&[1, 2, 5, 40])}),
            true,
        ),
        5 => (
            serde_json::json!({"focal": s.focal, "initial": s.truth, "useExif": true}),
            true,
        ),
        6 => (serde_json::json!({"focalPx": s.focal}), false),
        7 => (
            match rng.below(3) {
                0 => serde_json::json!({"focal": 0.0}),
                1 => serde_json::json!({"focal": -5.0}),
                _ => serde_json::json!({"top": 0}),
            },
            false,
        ),
        _ => (serde_json::json!({"seed": rng.below(5), "top": 3}), true),
    };
    (js(&v), good, v.to_string())
}

/// A new detector on `model`, or the sentence it was refused with (only for refused options).
fn new_detector(
    rng: &mut Rng,
    tally: &mut Tally,
    model: &Model,
    photo: &Photo,
    s: &Scene,
    name: String,
) -> Option<Tracked> {
    let (options, good, key) = random_options(rng, s);
    let r = tally.check("new Detector", &name, Detector::new(model, photo, options));
    match r {
        Ok(d) => Some(Tracked {
            d,
            name,
            key,
            finished: false,
            result: None,
            reported: 0,
            stopped: false,
        }),
        Err(text) => {
            assert!(!good, "{name}: good options refused: {text}");
            None
        }
    }
}

/// One random call on `t`, with its checks.
fn random_call(
    rng: &mut Rng,
    tally: &mut Tally,
    t: &mut Tracked,
    model: &Model,
    s: &Scene,
    step_weight: usize,
) {
    let what = t.name.clone();
    let what = what.as_str();
    let pixels = (W * H) as usize;
    let rank = rng.pick(&[0usize, 0, 1, 2, 4, 5, 17, usize::MAX]);
    let choice = rng.below(step_weight + 26);
    let choice = if choice < step_weight {
        0
    } else {
        choice - step_weight + 1
    };
    match choice {
        0 => {
            let budget = rng.pick(&[0.0, 0.0, 1.0, 1.0, 5.0, 5.0, 5.0, -1.0, f64::NAN]);
            let p = from_js(
                tally
                    .check("step", what, t.d.step(budget))
                    .expect("a step answers"),
            );
            let finished = p["finished"].as_bool().expect("finished is a flag");
            assert!(
                !t.finished || finished,
                "{what}: a step after the end is not finished: {p}"
            );
            assert!(
                p["done"].as_u64().expect("done") <= p["total"].as_u64().expect("total")
                    || !finished,
                "{what}: {p}"
            );
            if finished && !t.finished {
                t.finished = true;
            }
        }
        1 => {
            let r = tally.check("stop", what, t.d.stop()).expect("stop answers");
            match r {
                Some(json) => {
                    t.stopped |= !t.finished;
                    t.finished = true;
                    if let Some(first) = &t.result {
                        assert_eq!(
                            &json, first,
                            "{what}: stop after the end changed the result"
                        );
                    }
                }
                None => assert!(!t.finished, "{what}: stop after the end gave no result"),
            }
        }
        4 => {
            let o = t.d.best_so_far_outline(model);
            tally.answered("bestSoFarOutline");
            assert!(
                o.len() % 4 == 0,
                "{what}: bestSoFarOutline of {} numbers",
                o.len()
            );
        }
        5 => {
            let o = t.d.detection_outline(model, rank);
            tally.answered("detectionOutline");
            assert_eq!(
                o.is_some(),
                t.finished && rank < t.reported,
                "{what}: detectionOutline({rank})"
            );
            assert!(o.is_none_or(|o| o.len() % 4 == 0));
        }
        6 => {
            let n = rng.pick(&[0usize, 1, 3, 5, 1000, usize::MAX]);
            let v = from_js(
                tally
                    .check("scoreTerms", what, t.d.score_terms(n))
                    .expect("answers"),
            );
            let rows = v["detections"].as_array().expect("rows").len();
            let want = if t.finished { t.reported.min(n) } else { 0 };
            assert_eq!(rows, want, "{what}: scoreTerms({n})");
        }
        7 => {
            let n = rng.pick(&[0usize, 1, 4, 128, usize::MAX]);
            let o = t.d.candidate_outlines(model, n);
            tally.answered("candidateOutlines");
            // [k, 4k numbers, k, ...]
            let (mut i, mut outlines) = (0, 0);
            while i < o.len() {
                let k = o[i] as usize;
                i += 1 + 4 * k;
                outlines += 1;
            }
            assert_eq!(
                i,
                o.len(),
                "{what}: candidateOutlines({n}) is not [k, 4k numbers, ...]"
            );
            assert!(outlines <= n);
        }
        8 => {
            let m = t.d.normal_map(rank);
            tally.answered("normalMap");
            assert_eq!(
                m.is_some(),
                t.finished && rank < t.reported,
                "{what}: normalMap({rank})"
            );
            assert!(m.is_none_or(|m| m.len() == 4 * pixels));
        }
        9 => {
            let angle = rng.pick(&[0.0, 30.0, -90.0, 720.0, 1e9, f64::NAN, f64::INFINITY]);
            let m = t.d.novel_view(rank, angle);
            tally.answered("novelView");
            assert_eq!(
                m.is_some(),
                t.finished && rank < t.reported,
                "{what}: novelView({rank}, {angle})"
            );
            assert!(m.is_none_or(|m| m.len() == 4 * pixels));
        }
        10 => {
            let m = t.d.plain_edge_map();
            tally.answered("plainEdgeMap");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no plainEdgeMap after the end"
            );
            assert!(m.is_none_or(|m| m.len() == pixels));
        }
        11 => {
            let m = t.d.inhibited_edge_map();
            tally.answered("inhibitedEdgeMap");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no inhibitedEdgeMap after the end"
            );
            assert!(m.is_none_or(|m| m.len() == pixels));
        }
        12 => {
            let m = t.d.hog_glyphs();
            tally.answered("hogGlyphs");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no hogGlyphs after the end"
            );
            assert!(m.is_none_or(|m| m.len() == 4 * pixels));
        }
        13 => {
            let cap = rng.pick(&[0.0f32, -3.0, 1.0, 20.0, f32::NAN, f32::INFINITY]);
            let m = t.d.distance_map(cap);
            tally.answered("distanceMap");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no distanceMap after the end"
            );
            assert!(m.is_none_or(|m| m.len() == 4 * pixels));
        }
        14 => {
            let c = rng.next().to_le_bytes();
            let m = t.d.superpixel_boundaries(c[0], c[1], c[2], c[3]);
            tally.answered("superpixelBoundaries");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no superpixelBoundaries after the end"
            );
            assert!(m.is_none_or(|m| m.len() == 4 * pixels));
        }
        15 => {
            let m = t.d.lbp_map();
            tally.answered("lbpMap");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no lbpMap after the end"
            );
            assert!(m.is_none_or(|m| m.len() == 4 * pixels));
        }
        16 => {
            let m = tally
                .check("houghSegments", what, t.d.hough_segments())
                .expect("answers");
            assert!(
                m.is_some() || !t.finished,
                "{what}: no houghSegments after the end"
            );
            assert!(m.is_none_or(|m| m.len() % 4 == 0));
        }
        17 => {
            let c = t.d.correspondences();
            tally.answered("correspondences");
            assert!(c.len() % 4 == 0);
        }
        18 => {
            let k = rng.pick(&[0usize, 1, 10, usize::MAX]);
            let c = t.d.hits_per_point(k);
            tally.answered("hitsPerPoint");
            assert!(
                c.len() % 4 == 0 && (k > 0 || c.is_empty()),
                "{what}: hitsPerPoint({k})"
            );
        }
        19 => {
            let points = t.d.point_count();
            tally.answered("pointCount");
            let point = rng.pick(&[
                0usize,
                1,
                points.saturating_sub(1),
                points,
                points + 7,
                usize::MAX,
            ]);
            let info = tally
                .check("templateInfo", what, t.d.template_info(point))
                .expect("answers");
            if point >= points {
                assert!(
                    info.is_null(),
                    "{what}: templateInfo({point}) of {points} points"
                );
            }
            let cell = rng.pick(&[0u32, 1, 12, 32, 33, u32::MAX]);
            let pic = t.d.template_picture(point, cell);
            tally.answered("templatePicture");
            assert_eq!(
                pic.is_some(),
                !info.is_null(),
                "{what}: templatePicture({point}, {cell})"
            );
        }
        20 => {
            let (w, h) = rng.pick(&[
                (0u32, 0u32),
                (1, 1),
                (40, 30),
                (240, 180),
                (5000, 5000),
                (u32::MAX, 2),
            ]);
            if rng.chance(0.5) {
                if let Ok(v) = tally.check("overviewShade", what, t.d.overview_shade(w, h)) {
                    assert_eq!(v.len() as u64, 4 * u64::from(w) * u64::from(h));
                }
            } else if let Ok(v) = tally.check("overviewPoints", what, t.d.overview_points(w, h)) {
                assert_eq!(v.len(), 3 * t.d.point_count());
            }
        }
        21 => {
            let v = tally
                .check("standIn", what, t.d.stand_in())
                .expect("answers");
            assert!(v.is_null() || v.is_object());
        }
        2 | 3 | 22 | 23 => {
            let (pose, kind) = random_pose(rng, model, &s.truth, tally);
            let call = rng.pick(&["scorePose", "scorePose", "quickPoseTerms", "snapPose"]);
            let name = match (call, t.finished) {
                ("snapPose", false) => "snapPose (running)",
                ("snapPose", true) => "snapPose (finished)",
                ("quickPoseTerms", false) => "quickPoseTerms (running)",
                ("quickPoseTerms", true) => "quickPoseTerms (finished)",
                (_, false) => "scorePose (running)",
                (_, true) => "scorePose (finished)",
            };
            let r = match call {
                "snapPose" => tally.check(name, what, t.d.snap_pose(pose)),
                "quickPoseTerms" => tally.check(name, what, t.d.quick_pose_terms(pose)),
                _ => tally.check(name, what, t.d.score_pose(pose)),
            };
            match (&r, kind, t.finished) {
                (Err(text), Kind::Good | Kind::Odd, false) => {
                    assert!(
                        text.contains("has not finished"),
                        "{what}: {call} before the end: {text}"
                    )
                }
                (Ok(_), _, false) => panic!("{what}: {call} answered before the end ({kind:?})"),
                (Err(text), Kind::Good, true) => {
                    panic!("{what}: {call} of a good pose after the end: {text}")
                }
                (Ok(_), Kind::Bad, _) => panic!("{what}: {call} accepted a bad pose"),
                _ => {}
            }
            if let Ok(v) = r {
                let v = from_js(v);
                let ok = match call {
                    "snapPose" => v["f"].as_f64().is_some_and(|f| f > 0.0),
                    "quickPoseTerms" => {
                        v["score"].is_null()
                            && !v["pending"].as_array().expect("pending").is_empty()
                    }
                    _ => {
                        v["score"].as_f64().is_some()
                            && v["pending"].as_array().expect("pending").is_empty()
                    }
                };
                assert!(ok, "{what}: {call} gave {v}");
            }
        }
        24 => {
            let v = from_js(
                tally
                    .check("candidateTerms", what, t.d.candidate_terms())
                    .expect("answers"),
            );
            let n = v["candidates"].as_array().expect("candidates").len();
            assert!(
                !t.finished || n >= t.reported,
                "{what}: {n} verified, {} reported",
                t.reported
            );
        }
        25 => {
            let e = t.d.search_errors(rank);
            tally.answered("searchErrors");
            assert!(
                e.is_empty() || (t.finished && rank < t.reported),
                "{what}: searchErrors({rank})"
            );
        }
        _ => {
            let v = from_js(
                tally
                    .check("walkCounts", what, t.d.walk_counts())
                    .expect("answers"),
            );
            let reported = v["reported"].as_u64().expect("reported") as usize;
            assert_eq!(
                reported,
                if t.finished { t.reported } else { 0 },
                "{what}: walkCounts {v}"
            );
        }
    }
    // After every call: the result is there exactly when finished, and once there it stays.
    let r = tally
        .check("result", what, t.d.result())
        .expect("result answers");
    assert_eq!(
        r.is_some(),
        t.finished,
        "{what}: result() {} but finished is {}",
        r.is_some(),
        t.finished
    );
    if let Some(json) = r {
        match &t.result {
            Some(first) => assert_eq!(&json, first, "{what}: the result changed after the end"),
            None => {
                let v: serde_json::Value = serde_json::from_str(&json).expect("detections JSON");
                t.reported = v["detections"].as_array().expect("detections").len();
                t.result = Some(json);
            }
        }
    }
}

/// What one seed did, for the summary.
#[derive(Default)]
struct Stats {
    /// Detectors made (and refused: options that must be refused).
    made: usize,
    refused: usize,
    /// Runs that reached their end (by steps, or by `stop()` once something was verified).
    finished: usize,
    stopped: usize,
    /// Models dropped under running detectors, detectors dropped (alive, running or finished).
    models_dropped: usize,
    detectors_dropped: usize,
    /// Pairs of runs with the same options whose detections were compared.
    compared: usize,
}

/// One seed: a model, a photo, detectors made, run, stopped and dropped in a random order (phase
/// 0), every run still going driven to its end by random slices (phase 1), then random calls after
/// the end, steps and stops among them (phase 2).
fn one_seed(seed: u64, tally: &mut Tally, stats: &mut Stats) {
    let mut rng = Rng::new(seed);
    let s = scene(seed % 3);
    let photo = Photo::from_rgba(&s.rgba, W, H).expect("photo");
    // The detectors' model, dropped at some point; a copy made from the same bytes and another
    // catalog model stand in for it in the calls that take a model.
    let mut model = Some(catalog_model("lack"));
    let copy = catalog_model("lack");
    let other = catalog_model("frosta");
    let mut dets: Vec<Tracked> = Vec::new();
    // The detections (without the timings) of each run that reached its end by steps, by options.
    let mut ends: Vec<(String, String, serde_json::Value)> = Vec::new();
    let mut count_end = |t: &Tracked, stats: &mut Stats| {
        stats.finished += usize::from(t.finished);
        stats.stopped += usize::from(t.stopped);
        if let (Some(json), false) = (&t.result, t.stopped) {
            let mut v: serde_json::Value = serde_json::from_str(json).expect("detections JSON");
            v["timings_ms"] = serde_json::Value::Null;
            ends.push((t.key.clone(), t.name.clone(), v));
        }
    };
    for _ in 0..CALLS {
        // Two detectors on one model at least; a third now and then; one dropped now and then.
        if dets.len() < 2 || (dets.len() < 3 && rng.chance(0.03)) {
            let m = model.as_ref().unwrap_or(&copy);
            let name = format!("seed {seed}, detector {}", stats.made + stats.refused);
            match new_detector(&mut rng, tally, m, &photo, &s, name) {
                Some(t) => {
                    stats.made += 1;
                    dets.push(t);
                }
                None => stats.refused += 1,
            }
            continue;
        }
        if model.is_some() && rng.chance(0.01) {
            drop(model.take());
            stats.models_dropped += 1;
            continue;
        }
        if rng.chance(0.01) {
            let t = dets.swap_remove(rng.below(dets.len()));
            count_end(&t, stats);
            stats.detectors_dropped += 1;
            continue;
        }
        let k = rng.below(dets.len());
        let m = match rng.below(4) {
            0 => &other,
            1 => &copy,
            _ => model.as_ref().unwrap_or(&copy),
        };
        random_call(&mut rng, tally, &mut dets[k], m, &s, 12);
    }
    let m = model.as_ref().unwrap_or(&copy);
    while let Some(t) = dets.iter_mut().find(|t| !t.finished) {
        random_call(&mut rng, tally, t, m, &s, 200);
    }
    for _ in 0..CALLS {
        if dets.is_empty() {
            break;
        }
        let k = rng.below(dets.len());
        let m = match rng.below(4) {
            0 => &other,
            1 => &copy,
            _ => model.as_ref().unwrap_or(&copy),
        };
        random_call(&mut rng, tally, &mut dets[k], m, &s, 3);
    }
    for t in &dets {
        count_end(t, stats);
    }
    // Detectors on one model share nothing: the same options give the same detections, whatever
    // was called on the others in between (and whether the model was dropped under them).
    for (i, (key, name, v)) in ends.iter().enumerate() {
        for (k2, n2, v2) in &ends[i + 1..] {
            if key == k2 {
                stats.compared += 1;
                assert_eq!(v, v2, "{name} and {n2}, both with options {key}");
            }
        }
    }
}

/// Found by the random orders (seed 1): a step after the end added a `"done"` entry to the result's
/// `timings_ms` (the step's time was counted to the stage it started in, and that was the end), so
/// `result()` was not the same JSON after it.
#[wasm_bindgen_test]
fn a_step_after_the_end_leaves_the_result_as_it_was() {
    let s = scene(0);
    let photo = Photo::from_rgba(&s.rgba, W, H).expect("photo");
    let mut d = Detector::new(
        &catalog_model("lack"),
        &photo,
        js(&serde_json::json!({"focal": s.focal})),
    )
    .expect("detector");
    while !from_js(d.step(50.0).expect("step"))["finished"]
        .as_bool()
        .expect("a flag")
    {}
    let first = d.result().expect("result").expect("finished");
    for budget in [0.0, 5.0, 0.0] {
        let p = from_js(d.step(budget).expect("step"));
        assert_eq!(p["finished"], true, "{p}");
        assert_eq!(d.result().expect("result").expect("finished"), first);
    }
    assert_eq!(d.stop().expect("stop").expect("finished"), first);
    assert_eq!(d.result().expect("result").expect("finished"), first);
}

#[wasm_bindgen_test]
fn the_detector_exports_in_random_orders_keep_their_contract() {
    let start = js_sys::Date::now();
    let mut tally = Tally::default();
    let mut stats = Stats::default();
    for seed in 1..=SEEDS {
        one_seed(seed, &mut tally, &mut stats);
    }
    let lines: Vec<String> = tally
        .calls
        .iter()
        .map(|(name, (ok, err))| format!("{name} {ok}/{err}"))
        .collect();
    console_log!(
        "{SEEDS} seeds: {} detectors made ({} options refused), {} runs finished ({} of them by stop), \
         {} models and {} detectors dropped, {} pairs of runs with the same options alike; {} calls in {:.1} s (answered/thrown): {}",
        stats.made,
        stats.refused,
        stats.finished,
        stats.stopped,
        stats.models_dropped,
        stats.detectors_dropped,
        stats.compared,
        tally.total(),
        (js_sys::Date::now() - start) / 1000.0,
        lines.join(", ")
    );
    assert!(
        stats.finished >= 2 * SEEDS as usize,
        "{} runs finished",
        stats.finished
    );
}
