//! The wasm facade in Node (`wasm-pack test --node`): it loads catalog models from .glb bytes and
//! renders them bit-identical to the native renderer (fingerprints in the golden file written by
//! tests/render_fingerprints.rs), and it turns bad input into JS exceptions with a message.
#![cfg(target_arch = "wasm32")]

use finepose::model::catalog::by_name;
use finepose::model::gltf::write_glb;
use finepose::wasm::{Model, Photo, Viewer};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::*;

const GOLDEN: &str = include_str!("data/truth/render_fingerprints.json");

fn js(v: &serde_json::Value) -> JsValue {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .expect("to JsValue")
}
use serde::Serialize;

#[wasm_bindgen_test]
fn facade_renders_are_identical_to_native() {
    let rows: Vec<serde_json::Value> = serde_json::from_str(GOLDEN).expect("golden json");
    assert!(rows.len() >= 24, "every catalog model at 3 views");
    let mut viewer = Viewer::new();
    for row in rows {
        let name = row["model"].as_str().expect("name");
        let m = by_name(name).expect("catalog model");
        let model = Model::from_bytes(&write_glb(&m.mesh, m.name), name)
            .map_err(JsValue::from)
            .expect("loads");
        let fp = viewer
            .fingerprint(&model, js(&row["pose"]), 640, 480)
            .map_err(JsValue::from)
            .expect("renders");
        assert_eq!(
            fp,
            row["fingerprint"].as_str().expect("fingerprint"),
            "{name} at {}",
            row["view"]
        );
    }
}

#[wasm_bindgen_test]
fn bad_inputs_become_errors_with_messages() {
    let text = message(
        Model::from_bytes(b"glTF\x02\x00\x00\x00", "x.glb"),
        "a truncated .glb",
    );
    assert!(
        text.starts_with("the model “x.glb”: ") && text.contains(".glb file is truncated"),
        "{text}"
    );
    let bad = b"not an image at all";
    let text = message(Photo::decode(bad, Some("p.png".into())), "text as a photo");
    assert!(
        text.starts_with("the photo “p.png”: ") && text.contains("not a PNG or JPEG"),
        "{text}"
    );
    let text = message(Photo::decode(bad, None), "text as a photo, no name");
    assert!(text.starts_with("the file is not a PNG or JPEG"), "{text}");
}

/// The message of the JS exception an export returned (its `Error.message`), or a panic if it
/// returned a value: every bad input must come back as an exception with a sentence.
fn message<T>(r: Result<T, wasm_bindgen::JsError>, what: &str) -> String {
    let Err(e) = r else {
        panic!("{what}: accepted, but it is bad input")
    };
    let v = JsValue::from(e);
    assert!(v.is_instance_of::<js_sys::Error>(), "{what}: not an Error");
    let text = js_sys::Error::from(v)
        .message()
        .as_string()
        .unwrap_or_default();
    assert!(
        text.len() > 15 && text.contains(' '),
        "{what}: message {text:?} is not a sentence"
    );
    text
}

fn lack() -> Model {
    let m = by_name("lack").expect("catalog");
    Model::from_bytes(&write_glb(&m.mesh, m.name), "lack.glb")
        .map_err(JsValue::from)
        .expect("loads")
}

#[wasm_bindgen_test]
fn model_from_bytes_turns_every_bad_file_into_an_exception() {
    let good = write_glb(&by_name("lack").expect("catalog").mesh, "lack");
    let mut version = good.clone();
    version[4] = 1;
    let mut chunk = good.clone();
    chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    let zero_area = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data:;base64,AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA"}],
        "bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"type":"VEC3","count":3}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}]}"#;
    let external = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"model.bin"}],
        "bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"type":"VEC3","count":3}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}]}"#;
    let too_many = br#"{"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"type":"VEC3","count":3},
        {"componentType":5125,"type":"SCALAR","count":3000000000}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0}]}"#;
    let cases: [(&str, &[u8], &str); 10] = [
        ("empty", b"", "is empty"),
        ("text", b"hello, I am not a model", "not glTF"),
        ("truncated", &good[..good.len() / 2], "truncated"),
        ("version 1", &version, "version 1"),
        ("chunk past the end", &chunk, "chunk 0 claims"),
        (
            "bad JSON",
            br#"{"asset": {"version": "2.0"}, "nodes": 7}"#,
            "invalid",
        ),
        ("zero area", zero_area, "zero area"),
        ("external buffer", external, "model.bin"),
        ("too many triangles", too_many, "more than the limit"),
        (
            "no triangles",
            br#"{"asset":{"version":"2.0"}}"#,
            "no triangles",
        ),
    ];
    for (what, bytes, says) in cases {
        let text = message(Model::from_bytes(bytes, "x.glb"), what);
        assert!(text.contains(says), "{what}: {text}");
    }
    // After all that, a valid model still loads (no state was left broken).
    assert!(Model::from_bytes(&good, "lack.glb").is_ok());
}

#[wasm_bindgen_test]
fn photo_exports_turn_bad_images_and_pixels_into_exceptions() {
    let mut header = b"\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR".to_vec();
    header.extend_from_slice(&30_000u32.to_be_bytes());
    header.extend_from_slice(&30_000u32.to_be_bytes());
    header.extend_from_slice(&[8, 2, 0, 0, 0, 0, 0, 0, 0]);
    for (what, bytes, says) in [
        ("empty", &b""[..], "empty"),
        (
            "text",
            &b"just text renamed photo.png"[..],
            "not a PNG or JPEG",
        ),
        ("30000 x 30000 header", &header[..], "900 megapixels"),
        ("truncated PNG", &header[..20], "could not be decoded"),
        (
            "truncated JPEG",
            &b"\xFF\xD8\xFF\xE0\x00\x10JFIF"[..],
            "JPEG",
        ),
    ] {
        let text = message(Photo::decode(bytes, None), what);
        assert!(text.contains(says), "{what}: {text}");
    }
    for (what, len, w, h, says) in [
        ("short", 12usize, 2u32, 2u32, "do not make a 2 × 2 image"),
        ("zero size", 0, 0, 5, "no pixels"),
        ("overflowing size", 16, u32::MAX, u32::MAX, "do not make"),
        (
            "over the pixel limit",
            40_000_004 * 4,
            40_000_004,
            1,
            "megapixels",
        ),
    ] {
        let text = message(Photo::from_rgba(&vec![0u8; len], w, h), what);
        assert!(text.contains(says), "{what}: {text}");
    }
    let p = Photo::from_rgba(&[10, 20, 30, 255], 1, 1)
        .map_err(JsValue::from)
        .expect("1 x 1");
    assert_eq!(
        (p.width(), p.height(), p.rgba()),
        (1, 1, vec![10, 20, 30, 255])
    );
}

#[wasm_bindgen_test]
fn pose_and_viewer_exports_turn_bad_numbers_into_exceptions() {
    let model = lack();
    let view = |patch: serde_json::Value| {
        let mut v = serde_json::json!({"azimuth": 30, "elevation": 20, "roll": 0, "distance": 3, "focal": 500, "width": 64, "height": 48, "x": 32, "y": 24});
        if let (Some(v), Some(p)) = (v.as_object_mut(), patch.as_object()) {
            for (k, x) in p {
                v.insert(k.clone(), x.clone());
            }
        }
        js(&v)
    };
    assert!(finepose::wasm::pose_from_orbit(&model, view(serde_json::json!({}))).is_ok());
    let nan = {
        let v = view(serde_json::json!({}));
        js_sys::Reflect::set(&v, &"focal".into(), &JsValue::from_f64(f64::NAN)).expect("set");
        v
    };
    for (what, v, says) in [
        ("not an object", JsValue::from_str("front"), "invalid type"),
        (
            "missing key",
            js(&serde_json::json!({"azimuth": 1})),
            "missing field",
        ),
        ("NaN focal", nan, "focal length"),
        (
            "zero focal",
            view(serde_json::json!({"focal": 0})),
            "focal length",
        ),
        (
            "zero width",
            view(serde_json::json!({"width": 0})),
            "at least 1 × 1",
        ),
        (
            "huge image",
            view(serde_json::json!({"width": 100_000, "height": 100_000})),
            "too large",
        ),
        (
            "overflowing sliders",
            view(serde_json::json!({"focal": 1e-9, "distance": 1e300, "x": 1e300})),
            "NaN or infinite",
        ),
        (
            "string number",
            view(serde_json::json!({"roll": "0"})),
            "invalid type",
        ),
    ] {
        let text = message(finepose::wasm::pose_from_orbit(&model, v), what);
        assert!(text.contains(says), "{what}: {text}");
    }
    let pose = |r: serde_json::Value, t: serde_json::Value, f: serde_json::Value| {
        js(&serde_json::json!({"R": r, "t": t, "f": f}))
    };
    let eye = serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    let t = serde_json::json!([0, 0, 3]);
    let mut viewer = Viewer::new();
    assert!(
        viewer
            .outline(&model, pose(eye.clone(), t.clone(), 500.into()), 64, 48)
            .is_ok()
    );
    for (what, p, w, h, says) in [
        (
            "not a rotation",
            pose(
                serde_json::json!([[2, 0, 0], [0, 1, 0], [0, 0, 1]]),
                t.clone(),
                500.into(),
            ),
            64,
            48,
            "not a rotation",
        ),
        (
            "mirror",
            pose(
                serde_json::json!([[-1, 0, 0], [0, 1, 0], [0, 0, 1]]),
                t.clone(),
                500.into(),
            ),
            64,
            48,
            "not a rotation",
        ),
        (
            "short t",
            pose(eye.clone(), serde_json::json!([0, 0]), 500.into()),
            64,
            48,
            "invalid",
        ),
        (
            "negative focal",
            pose(eye.clone(), t.clone(), (-1).into()),
            64,
            48,
            "focal length",
        ),
        ("null pose", JsValue::NULL, 64, 48, "invalid"),
        (
            "zero height",
            pose(eye.clone(), t.clone(), 500.into()),
            64,
            0,
            "at least 1 × 1",
        ),
        (
            "16384 x 16384",
            pose(eye.clone(), t.clone(), 500.into()),
            16_384,
            16_384,
            "too large",
        ),
        (
            "u32::MAX",
            pose(eye.clone(), t.clone(), 500.into()),
            u32::MAX,
            u32::MAX,
            "too large",
        ),
    ] {
        let text = message(viewer.outline(&model, p.clone(), w, h), what);
        assert!(text.contains(says), "outline, {what}: {text}");
        let text = message(viewer.fingerprint(&model, p, w, h), what);
        assert!(text.contains(says), "fingerprint, {what}: {text}");
    }
    // The viewer still works afterwards, and gives the same outline as before the bad calls.
    // (f = 100 px frames the whole 0.55 m table at 3 m in 64 × 48.)
    let a = viewer
        .outline(&model, pose(eye.clone(), t.clone(), 100.into()), 64, 48)
        .map_err(JsValue::from)
        .expect("ok");
    let b = Viewer::new()
        .outline(&model, pose(eye, t, 100.into()), 64, 48)
        .map_err(JsValue::from)
        .expect("ok");
    assert!(!a.is_empty() && a == b);
}

#[wasm_bindgen_test]
fn the_whole_session_in_wasm_equals_the_native_golden_file() {
    use finepose::eval::scenes::fixture::catalog_scene;
    use finepose::image::decode::Photo as CorePhoto;
    use finepose::session::{Session, SessionOptions, Units};
    let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let (w, h) = scene.image.dimensions();
    let photo = CorePhoto {
        rgb: scene.image.clone(),
        scale: 1.0,
        original_width: w,
        original_height: h,
        exif_focal: None,
    };
    let options = SessionOptions {
        model_name: "lack.glb".into(),
        focal_px: Some(scene.object.focal_px),
        ..SessionOptions::default()
    };
    let mut s = Session::new(mesh, photo, options).expect("session");
    while !s.step(&mut Units(3)).expect("step").finished {}
    let json = finepose::eval::contract::write_detections(s.result().expect("finished"))
        .expect("writable");
    assert_eq!(json, include_str!("data/truth/session_lack.json"));
}

fn from_js(v: JsValue) -> serde_json::Value {
    serde_wasm_bindgen::from_value(v).expect("a JSON value")
}

#[wasm_bindgen_test]
fn the_labelling_exports_pick_fit_and_round_trip_a_label() {
    use finepose::eval::metric::pose_error;
    use finepose::eval::scenes::fixture::catalog_scene;
    use finepose::wasm::{Labeller, export_label, fit_pose, import_label, project_points};
    let (mesh, scene) = catalog_scene("kallax", 9, 2).expect("scene");
    let (w, h) = scene.image.dimensions();
    let truth = &scene.object;
    let model = Model::from_bytes(&write_glb(&mesh, "kallax"), "kallax.glb")
        .map_err(JsValue::from)
        .expect("loads");
    let rgba: Vec<u8> = scene
        .image
        .pixels()
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    let photo = Photo::from_rgba(&rgba, w, h)
        .map_err(JsValue::from)
        .expect("photo");
    let pose = js(
        &serde_json::json!({"R": truth.pose.rows(), "t": truth.pose.t_array(), "f": truth.focal_px}),
    );

    // Shade the model at the true pose and pick every interest point at its projection: a click
    // there snaps to the point itself (when it is visible) and pairs it with that pixel.
    let mut labeller = Labeller::new(&model);
    assert!(
        from_js(
            labeller
                .pick(&model, 10.0, 10.0, true)
                .map_err(JsValue::from)
                .expect("ok")
        )
        .is_null(),
        "nothing before a shade"
    );
    let shaded = labeller
        .shade(&model, pose.clone(), w, h)
        .map_err(JsValue::from)
        .expect("shades");
    assert_eq!(shaded.len(), (w * h * 4) as usize);
    let interest = labeller.interest_points();
    let uv = project_points(pose.clone(), w, h, &interest)
        .map_err(JsValue::from)
        .expect("projects");
    let mut pairs = Vec::new();
    for (k, p) in interest.chunks_exact(3).enumerate() {
        let (u, v) = (uv[2 * k], uv[2 * k + 1]);
        let picked = from_js(
            labeller
                .pick(&model, u, v, true)
                .map_err(JsValue::from)
                .expect("ok"),
        );
        if picked["snap"] == "interest" && picked["point"] == serde_json::json!(p) {
            pairs.extend_from_slice(&[p[0], p[1], p[2], u, v]);
        }
    }
    assert!(
        pairs.len() >= 5 * 6,
        "{} interest points picked back",
        pairs.len() / 5
    );
    let vertex = |fit: &serde_json::Value| {
        let r: [[f64; 3]; 3] = serde_json::from_value(fit["R"].clone()).expect("R");
        let t: [f64; 3] = serde_json::from_value(fit["t"].clone()).expect("t");
        finepose::ModelToCamera::from_rows(r, t).expect("a pose")
    };
    for focal in [Some(truth.focal_px), None] {
        let fit = from_js(
            fit_pose(&pairs, w, h, focal)
                .map_err(JsValue::from)
                .expect("fits"),
        );
        let err = pose_error(mesh.positions(), &vertex(&fit), &truth.pose);
        assert!(err < 1e-6, "focal {focal:?}: Eq. 9 = {err}");
        assert_eq!(
            fit["residuals"].as_array().map(Vec::len),
            Some(pairs.len() / 5)
        );
    }
    // Export and import: the same pairs and pose come back; the file is a ground truth.
    let fit = from_js(
        fit_pose(&pairs, w, h, None)
            .map_err(JsValue::from)
            .expect("fits"),
    );
    let text = export_label(&model, &photo, "0002.png", js(&fit), &pairs, false)
        .map_err(JsValue::from)
        .expect("exports");
    let gt = finepose::eval::contract::read_ground_truth(text.as_bytes(), "0002.json")
        .expect("a ground truth");
    assert_eq!(gt.objects[0].model, "kallax.glb");
    let back = from_js(
        import_label(&model, &photo, &text, "0002.json")
            .map_err(JsValue::from)
            .expect("imports"),
    );
    let got: Vec<f64> = serde_json::from_value(back["pairs"].clone()).expect("pairs");
    assert!(got.len() == pairs.len() && got.iter().zip(&pairs).all(|(a, b)| (a - b).abs() < 1e-9));
    assert_eq!(back["focalKnown"], false);

    // Bad input becomes an exception with a sentence.
    let text3 = message(fit_pose(&pairs[..15], w, h, Some(700.0)), "3 pairs");
    assert!(text3.contains("at least 4"), "{text3}");
    let odd = message(fit_pose(&pairs[..7], w, h, None), "7 numbers");
    assert!(odd.contains("five numbers"), "{odd}");
    let small = Photo::from_rgba(&[0; 16], 2, 2)
        .map_err(JsValue::from)
        .expect("2 x 2");
    let wrong = message(
        import_label(&model, &small, &text, "0002.json"),
        "another photo size",
    );
    assert!(wrong.contains("2 × 2"), "{wrong}");
    let junk = message(
        import_label(&model, &photo, "{\"image\": 1}", "junk.json"),
        "junk",
    );
    assert!(junk.contains("junk.json"), "{junk}");
}

#[wasm_bindgen_test]
fn the_result_views_and_the_score_terms_of_a_finished_detector() {
    use finepose::eval::scenes::fixture::catalog_scene;
    use finepose::session::{VERIFY_DIM, VERIFY_NAMES};
    use finepose::wasm::Detector;
    let (_, scene) = catalog_scene("lack", 11, 0).expect("scene");
    let (w, h) = scene.image.dimensions();
    let rgba: Vec<u8> = scene
        .image
        .pixels()
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    let photo = Photo::from_rgba(&rgba, w, h).expect("photo");
    let mut d = Detector::new(
        &lack(),
        &photo,
        js(&serde_json::json!({"focal": scene.object.focal_px})),
    )
    .expect("detector");
    assert!(
        d.normal_map(0).is_none() && d.novel_view(0, 0.0).is_none(),
        "no views before the result"
    );
    while !from_js(d.step(50.0).expect("step"))["finished"]
        .as_bool()
        .expect("a flag")
    {}
    let result: serde_json::Value =
        serde_json::from_str(&d.result().expect("result").expect("finished")).expect("JSON");
    let reported = result["detections"].as_array().expect("detections");
    assert!(!reported.is_empty());
    assert_eq!(
        result["focal_source"], "given",
        "the result says where the focal length came from, as the native CLI does"
    );

    // Score terms: one per verification feature, summing to each reported score.
    let terms = from_js(d.score_terms(3).expect("terms"));
    assert_eq!(terms["names"].as_array().expect("names").len(), VERIFY_DIM);
    assert_eq!(terms["names"][0], VERIFY_NAMES[0]);
    let rows = terms["detections"].as_array().expect("rows");
    assert_eq!(
        rows.len(),
        reported.len().min(3),
        "every reported detection has its terms"
    );
    for (row, det) in rows.iter().zip(reported) {
        let t: Vec<f64> = row["terms"]
            .as_array()
            .expect("terms")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect();
        assert_eq!(t.len(), VERIFY_DIM);
        let score = det["score"].as_f64().expect("score");
        assert!(
            (t.iter().sum::<f64>() - score).abs() < 1e-9,
            "{t:?} vs {score}"
        );
    }

    // The normal map covers the model inside the reported box.
    let bbox: Vec<f64> = reported[0]["bbox"]
        .as_array()
        .expect("bbox")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    let normals = d.normal_map(0).expect("normals");
    assert_eq!(normals.len(), rgba.len());
    let opaque: Vec<usize> = (0..(w * h) as usize)
        .filter(|&i| normals[4 * i + 3] == 255)
        .collect();
    assert!(opaque.len() > 100, "{} model pixels", opaque.len());
    let inside = |i: usize| {
        let (x, y) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
        x >= bbox[0] && x < bbox[2] && y >= bbox[1] && y < bbox[3]
    };
    assert!(
        opaque.iter().all(|&i| inside(i)),
        "the model's pixels lie in the reported box"
    );
    let outline = d.detection_outline(&lack(), 0).expect("outline");
    assert!(outline.len() >= 4 * 8, "{} numbers", outline.len());
    assert!(
        outline.chunks_exact(2).all(|p| p[0] as f64 >= bbox[0] - 1.0
            && (p[0] as f64) <= bbox[2] + 1.0
            && p[1] as f64 >= bbox[1] - 1.0
            && (p[1] as f64) <= bbox[3] + 1.0),
        "the outline lies in the reported box"
    );

    // Unturned, the novel view is the photo under the model; turned, it is another picture.
    let same = d.novel_view(0, 0.0).expect("novel view");
    let same_pixels: Vec<usize> = (0..(w * h) as usize)
        .filter(|&i| same[4 * i + 3] == 255)
        .collect();
    assert_eq!(same_pixels, opaque, "the same pixels as the normal map");
    assert!(same_pixels.iter().all(|&i| {
        (0..3).all(|c| (i32::from(same[4 * i + c]) - i32::from(rgba[4 * i + c])).abs() <= 1)
    }));
    let turned = d.novel_view(0, 40.0).expect("novel view");
    assert_ne!(turned, same);
    assert_eq!(
        d.novel_view(0, 0.0).expect("novel view again"),
        same,
        "the cached render is the detection's"
    );

    // The LBP view: a colour per pixel from the palette of its legend.
    let lbp = d.lbp_map().expect("LBP map");
    assert_eq!(lbp.len(), rgba.len());
    let palette = finepose::wasm::lbp_palette(8);
    assert_eq!(palette.len(), 3 * 10);
    assert!(
        lbp.chunks_exact(4)
            .all(|p| palette.chunks_exact(3).any(|c| c == &p[..3]) && p[3] == 255)
    );

    // The hits view: each point's best k, the points on the model, each point's template as a picture.
    let points = d.point_count();
    let (one, ten) = (d.hits_per_point(1), d.hits_per_point(10));
    assert!(
        points >= 8 && !one.is_empty() && one.len() % 4 == 0 && one.len() / 4 <= points,
        "{points} points, {} numbers",
        one.len()
    );
    assert!(ten.len() > one.len() && ten.len() / 4 <= 10 * points);
    let all = d.correspondences();
    for hit in one.chunks_exact(4) {
        let best = all
            .chunks_exact(4)
            .filter(|c| c[2] == hit[2])
            .map(|c| c[3])
            .fold(f32::MIN, f32::max);
        assert_eq!(hit[3], best, "point {}'s one hit is its best", hit[2]);
    }
    let uv = d.overview_points(240, 180).expect("overview points");
    assert_eq!(uv.len(), 3 * points);
    assert!(
        uv.chunks_exact(3)
            .all(|p| (0.0..240.0).contains(&p[0]) && (0.0..180.0).contains(&p[1])),
        "the whole model in the inset"
    );
    let shade = d.overview_shade(240, 180).expect("overview");
    assert!(
        shade
            .chunks_exact(4)
            .filter(|p| p[..3] != [34, 34, 34])
            .count()
            > 2000,
        "the model fills part of the inset"
    );
    let point = one[2] as usize;
    let info = from_js(d.template_info(point).expect("info"));
    assert_eq!(info["cells"], 3);
    assert!(info["hits"].as_u64().expect("hits") >= 1);
    let picture = d.template_picture(point, 12).expect("picture");
    assert_eq!(picture.len(), 4 * 36 * (2 * 36 + 2));
    let lit = |rows: std::ops::Range<usize>| {
        rows.flat_map(|y| (0..36).map(move |x| y * 36 + x))
            .filter(|&i| picture[4 * i] > 40)
            .count()
    };
    assert!(
        lit(0..36) >= 6 && lit(38..74) >= 12,
        "patch {}, glyphs {}",
        lit(0..36),
        lit(38..74)
    );
    assert!(
        d.template_picture(points + 5, 12).is_none()
            && d.template_info(points + 5).expect("null").is_null()
    );
}

#[wasm_bindgen_test]
fn a_misspelt_detector_option_throws_naming_it() {
    use finepose::wasm::Detector;
    let photo = Photo::from_rgba(&[128; 64 * 48 * 4], 64, 48).expect("photo");
    let model = lack();
    for (options, names) in [
        (serde_json::json!({"focalPx": 800}), "focalPx"),
        (serde_json::json!({"focal": 800, "sead": 3}), "sead"),
        (serde_json::json!({"use_exif": true}), "use_exif"),
    ] {
        let text = message(
            Detector::new(&model, &photo, js(&options)),
            &options.to_string(),
        );
        assert!(text.contains(names), "{options}: {text}");
    }
    // The right spellings are accepted (and undefined or null is no options at all).
    for options in [
        js(&serde_json::json!({"focal": 800, "seed": 3, "top": 2, "useExif": true})),
        JsValue::UNDEFINED,
        JsValue::NULL,
    ] {
        assert!(Detector::new(&model, &photo, options).is_ok());
    }
}

/// FNV-1a (64-bit) over RGB bytes, as tests/photos.rs computes it.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[wasm_bindgen_test]
fn jpegs_decode_to_the_native_decoders_pixels() {
    use finepose::image::decode::{DecodeLimits, decode_image};
    // The native decoder's checksums, measured and asserted in tests/photos.rs (FNV_0000 and
    // FNV_0000_ORIENTATION_6 there): the wasm decoder must give the very same pixels.
    const NATIVE_0000: u64 = 0xf8b0_c8ac_1830_ea5c;
    const NATIVE_0000_ORIENTATION_6: u64 = 0x13e7_9536_9ab3_d9f6;
    let jpeg: &[u8] = include_bytes!("data/pathtraced/images/0000.jpg");
    // The same file with a minimal Exif APP1 (Orientation 6) after SOI, as tests/photos.rs makes it.
    let mut turned = vec![0xFF, 0xD8, 0xFF, 0xE1, 0, 34];
    turned.extend_from_slice(
        b"Exif\0\0II*\0\x08\0\0\0\x01\0\x12\x01\x03\0\x01\0\0\0\x06\0\0\0\0\0\0\0",
    );
    turned.extend_from_slice(&jpeg[2..]);
    for (bytes, size, native, what) in [
        (jpeg, (640, 480), NATIVE_0000, "0000.jpg"),
        (
            &turned[..],
            (480, 640),
            NATIVE_0000_ORIENTATION_6,
            "0000.jpg with Orientation 6",
        ),
    ] {
        let photo = decode_image(bytes, &DecodeLimits::default()).expect("decodes");
        assert_eq!(photo.rgb.dimensions(), size, "{what}");
        assert_eq!(
            fnv1a(photo.rgb.as_raw()),
            native,
            "{what}: not the native pixels"
        );
        // Through the facade too (what the page calls).
        let p = Photo::decode(bytes, None)
            .map_err(JsValue::from)
            .expect("facade decodes");
        assert_eq!((p.width(), p.height()), size, "{what} through the facade");
    }
}
