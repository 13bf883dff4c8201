//! The hostile-input corpus of the two loaders (glTF, images), each input built in code: every one
//! must give an `Err` with a sentence naming the problem (or a correct `Ok`), quickly, without a
//! panic or a huge allocation. The elapsed-time checks are generous hang guards, not benchmarks;
//! the memory checks are real: a counting allocator (this test binary only) measures the peak bytes
//! each hostile input makes the loader hold, per thread.
//!
//! Length: a corpus, one test per kind of hostile input, each built in code.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

/// The system allocator, counting live and peak bytes of the current thread.
struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn count(delta: isize) {
    let _ = LIVE.try_with(|l| {
        let now = l.get() + delta;
        l.set(now);
        let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
    });
}

// SAFETY: every call is forwarded to `System` unchanged; the counters are const-initialised
// thread-locals without destructors, so updating them never allocates or re-enters the allocator.
#[allow(
    unsafe_code,
    reason = "a global allocator is an unsafe trait; the package denies unsafe elsewhere"
)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// `f()` and the most bytes it held at once beyond what was live before it (this thread only).
fn peak_bytes<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let start = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(start));
    let out = f();
    (out, (PEAK.with(|p| p.get()) - start).max(0) as usize)
}

const MIB: usize = 1 << 20;

use finepose::image::decode::{DecodeLimits, ImageLoadError, decode_image, rgba_to_photo};
use finepose::model::gltf::{GltfError, load_model};
use serde_json::{Value, json};

fn none(_: &str) -> Option<Vec<u8>> {
    None
}

/// A .glb of `json` and `bin`.
fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
    let mut out = b"glTF".to_vec();
    for v in [2u32, total as u32, j.len() as u32, 0x4E4F_534A] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&j);
    if !b.is_empty() {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&b);
    }
    out
}

/// A one-triangle model: its JSON (edit it) and its binary.
fn triangle() -> (Value, Vec<u8>) {
    let bin: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let json = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": 3}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}]
    });
    (json, bin)
}

fn gltf_err(bytes: &[u8]) -> GltfError {
    let t = Instant::now();
    let r = load_model(bytes, &none);
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
    let e = r.expect_err("hostile input must be refused");
    assert!(!e.to_string().is_empty());
    e
}

#[test]
fn empty_truncated_and_mislabelled_glb_files_are_refused() {
    let (j, b) = triangle();
    let good = glb(&j, &b);
    assert!(load_model(&good, &none).is_ok());
    assert_eq!(gltf_err(b""), GltfError::Empty);
    assert!(matches!(gltf_err(b"glTF"), GltfError::Truncated { .. }));
    assert!(matches!(gltf_err(b"gl"), GltfError::Truncated { .. }));
    // Every truncation of a valid file fails cleanly.
    for n in 0..good.len() {
        let e = gltf_err(&good[..n]);
        assert!(
            matches!(
                e,
                GltfError::Truncated { .. }
                    | GltfError::NotGltf
                    | GltfError::BadChunk(_)
                    | GltfError::Empty
            ),
            "{n}: {e}"
        );
    }
    let mut magic = good.clone();
    magic[3] = b'X';
    assert_eq!(gltf_err(&magic), GltfError::NotGltf);
    let mut version = good.clone();
    version[4] = 3;
    assert!(gltf_err(&version).to_string().contains("version 3"));
    // The JSON chunk's length, then the BIN chunk's, past the end.
    let mut c0 = good.clone();
    c0[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(gltf_err(&c0), GltfError::BadChunk(m) if m.contains("chunk 0 claims")));
    let jlen = u32::from_le_bytes([good[12], good[13], good[14], good[15]]) as usize;
    let mut c1 = good.clone();
    c1[20 + jlen..24 + jlen].copy_from_slice(&1_000_000u32.to_le_bytes());
    assert!(matches!(gltf_err(&c1), GltfError::BadChunk(m) if m.contains("chunk 1 claims")));
    assert_eq!(gltf_err(b"this is text renamed .glb"), GltfError::NotGltf);
}

#[test]
fn accessors_views_and_counts_past_their_data_are_refused() {
    let (mut j, b) = triangle();
    j["accessors"][0]["byteOffset"] = json!(4);
    assert!(matches!(
        gltf_err(&glb(&j, &b)),
        GltfError::AccessorOutOfRange { accessor: 0, .. }
    ));
    let (mut j, b) = triangle();
    j["bufferViews"][0]["byteOffset"] = json!(u64::MAX);
    assert!(matches!(
        gltf_err(&glb(&j, &b)),
        GltfError::BufferViewOutOfRange { view: 0, .. }
    ));
    let (mut j, b) = triangle();
    j["accessors"][0]["count"] = json!(u64::MAX / 2);
    let e = gltf_err(&glb(&j, &b));
    assert!(matches!(e, GltfError::TooManyTriangles { .. }), "{e}");
    // Huge counts with no buffer view at all (zeros): refused from the count, nothing allocated.
    let (mut j, b) = triangle();
    j["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5126, "type": "VEC3", "count": 4_000_000_000u64}));
    j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(1);
    j["meshes"][0]["primitives"][0]["indices"] = json!(2);
    j["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5125, "type": "SCALAR", "count": 3}));
    assert!(matches!(
        gltf_err(&glb(&j, &b)),
        GltfError::TooManyVertices { .. }
    ));
    // Millions of triangles through 1000 node instances of one mesh of 2100 triangles (indices
    // without a buffer view), counted before anything is read.
    let (mut j, b) = triangle();
    j["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5125, "type": "SCALAR", "count": 6300}));
    j["meshes"][0]["primitives"][0]["indices"] = json!(1);
    j["nodes"] = Value::Array((0..1000).map(|_| json!({"mesh": 0})).collect());
    j["scenes"][0]["nodes"] = json!((0..1000).collect::<Vec<_>>());
    assert!(matches!(
        gltf_err(&glb(&j, &b)),
        GltfError::TooManyTriangles {
            count: 2_100_000,
            ..
        }
    ));
    // Index out of range; NaN position.
    let (mut j, mut b) = triangle();
    b.extend_from_slice(&[0, 0, 1, 0, 9, 0, 0, 0]);
    j["buffers"][0]["byteLength"] = json!(44);
    j["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": 36, "byteLength": 6}));
    j["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 1, "componentType": 5123, "type": "SCALAR", "count": 3}));
    j["meshes"][0]["primitives"][0]["indices"] = json!(1);
    assert!(matches!(
        gltf_err(&glb(&j, &b)),
        GltfError::IndexOutOfRange { index: 9, .. }
    ));
    let (j, mut b) = triangle();
    b[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(
        gltf_err(&glb(&j, &b))
            .to_string()
            .contains("NaN or infinite")
    );
}

#[test]
fn cycles_deep_nesting_and_compression_are_refused() {
    let (mut j, b) = triangle();
    j["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [2]}, {"children": [1]}]);
    assert!(matches!(gltf_err(&glb(&j, &b)), GltfError::Cycle(1)));
    let (mut j, b) = triangle();
    j["nodes"] = json!([{"mesh": 0, "children": [0]}]);
    assert!(matches!(gltf_err(&glb(&j, &b)), GltfError::Cycle(0)));
    // No scene and every node in a cycle.
    let (mut j, b) = triangle();
    j.as_object_mut().unwrap().remove("scenes");
    j["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    assert!(matches!(gltf_err(&glb(&j, &b)), GltfError::Cycle(_)));
    // 10 000 levels.
    let (mut j, b) = triangle();
    j["nodes"] = Value::Array(
        (0..10_000)
            .map(|i| {
                if i < 9_999 {
                    json!({"children": [i + 1]})
                } else {
                    json!({"mesh": 0})
                }
            })
            .collect(),
    );
    assert!(matches!(gltf_err(&glb(&j, &b)), GltfError::TooDeep(_)));
    for ext in ["KHR_draco_mesh_compression", "EXT_meshopt_compression"] {
        let (mut j, b) = triangle();
        j["extensionsRequired"] = json!([ext]);
        assert!(gltf_err(&glb(&j, &b)).to_string().contains(ext));
    }
    // JSON nested 100 000 deep (serde's recursion limit), wrong types, huge numbers.
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let deep = format!("{{\"asset\":{{\"version\":\"2.0\"}},\"x\":{deep}}}");
    let _ = gltf_err(deep.as_bytes()); // any error, and no stack overflow
    assert!(matches!(
        gltf_err(br#"{"asset":{"version":"2.0"},"nodes":"many"}"#),
        GltfError::Json(_)
    ));
    assert!(matches!(
        gltf_err(br#"{"asset":{"version":"2.0"},"scene":1e300}"#),
        GltfError::Json(_)
    ));
    assert!(matches!(
        gltf_err(br#"{"asset":{"version":"2.0"}}"#),
        GltfError::NoTriangles(_)
    ));
}

#[test]
fn data_uris_valid_and_broken_and_external_buffers() {
    let (mut j, b) = triangle();
    use base64::Engine as _;
    j["buffers"][0]["uri"] = json!(format!(
        "data:application/gltf-buffer;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&b)
    ));
    let good = serde_json::to_vec(&j).unwrap();
    assert_eq!(load_model(&good, &none).unwrap().mesh.triangles().len(), 1);
    j["buffers"][0]["uri"] = json!("data:application/gltf-buffer;base64,@@@@");
    assert!(matches!(
        gltf_err(&serde_json::to_vec(&j).unwrap()),
        GltfError::Base64 { .. }
    ));
    j["buffers"][0]["uri"] = json!("data:application/gltf-buffer;base64,AAAA");
    assert!(matches!(
        gltf_err(&serde_json::to_vec(&j).unwrap()),
        GltfError::BufferTooShort {
            declared: 36,
            actual: 3,
            ..
        }
    ));
    j["buffers"][0]["uri"] = json!("tri.bin");
    let ext = serde_json::to_vec(&j).unwrap();
    assert!(
        gltf_err(&ext)
            .to_string()
            .contains("external buffers are unsupported here")
    );
    let resolver = |u: &str| (u == "tri.bin").then(|| b.clone());
    assert_eq!(
        load_model(&ext, &resolver).unwrap().mesh.triangles().len(),
        1
    );
}

#[test]
fn kilometre_and_micrometre_models_load_with_a_note() {
    for (s, word) in [(1e6, "centimetres"), (1e-6, "normalised")] {
        let (mut j, b) = triangle();
        j["nodes"][0]["scale"] = json!([s, s, s]);
        let m = load_model(&glb(&j, &b), &none).unwrap();
        assert!(m.notes.iter().any(|n| n.contains(word)), "{:?}", m.notes);
    }
}

#[test]
fn real_exporter_files_load() {
    // Made by tests/data/models/make_trimesh_models.py (trimesh 4.x/5.x glTF exporter).
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/models/");
    let box_ = load_model(
        &std::fs::read(format!("{dir}trimesh_box.glb")).unwrap(),
        &none,
    )
    .unwrap();
    assert_eq!(box_.mesh.triangles().len(), 12);
    let s = box_.mesh.bounds().size();
    assert!((s.x - 0.55).abs() < 1e-6 && (s.y - 0.45).abs() < 1e-6 && (s.z - 0.55).abs() < 1e-6);
    let scene = load_model(
        &std::fs::read(format!("{dir}trimesh_scene.glb")).unwrap(),
        &none,
    )
    .unwrap();
    assert_eq!(scene.mesh.triangles().len(), 128 + 80);
    assert_eq!(scene.mesh.part_names().len(), 2);
    // trimesh's own bounds after node transforms (printed by the script).
    let b = scene.mesh.bounds();
    assert!(
        (b.max.x - 1.2).abs() < 1e-6
            && (b.max.y - 0.6).abs() < 1e-6
            && (b.min.y + 0.2).abs() < 1e-6,
        "{b:?}"
    );
}

// ------------------------------------------------------------------------------------------------
// Images

fn png(img: image::DynamicImage) -> Vec<u8> {
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

fn img_err(bytes: &[u8], limits: &DecodeLimits) -> ImageLoadError {
    let t = Instant::now();
    let r = decode_image(bytes, limits);
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
    r.expect_err("hostile image must be refused")
}

/// A PNG signature and IHDR claiming `w × h` RGB8, and nothing else.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut v = b"\x89PNG\r\n\x1a\n".to_vec();
    v.extend_from_slice(&13u32.to_be_bytes());
    v.extend_from_slice(b"IHDR");
    v.extend_from_slice(&w.to_be_bytes());
    v.extend_from_slice(&h.to_be_bytes());
    v.extend_from_slice(&[8, 2, 0, 0, 0, 0, 0, 0, 0]);
    v
}

#[test]
fn oversized_bombs_truncated_and_foreign_images_are_refused() {
    let d = DecodeLimits::default();
    let t = Instant::now();
    let e = img_err(&png_header(30_000, 30_000), &d);
    let took = t.elapsed();
    assert!(matches!(
        e,
        ImageLoadError::TooManyPixels {
            width: 30_000,
            height: 30_000,
            ..
        }
    ));
    assert!(e.to_string().contains("900 megapixels"), "{e}");
    println!("30000 × 30000 header refused in {took:?}");
    // A real decompression bomb: 6400 × 6400 zeros (41 MP) in a few tens of kB.
    let bomb = png(image::DynamicImage::ImageLuma8(image::GrayImage::new(
        6400, 6400,
    )));
    assert!(bomb.len() < 300_000, "{}", bomb.len());
    assert!(matches!(
        img_err(&bomb, &d),
        ImageLoadError::TooManyPixels { .. }
    ));
    // Within the pixel limit but over the memory budget.
    let tight = DecodeLimits {
        max_alloc: 1 << 20,
        ..d
    };
    let big = png(image::DynamicImage::ImageRgb8(image::RgbImage::new(
        1000, 1000,
    )));
    assert!(matches!(
        img_err(&big, &tight),
        ImageLoadError::TooMuchMemory {
            needed: 3_000_000,
            ..
        }
    ));
    // Truncated PNG and JPEG: an error, never a panic.
    let small = png(image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(
        64,
        64,
        |x, y| image::Rgb([x as u8 * 4, y as u8 * 4, 9]),
    )));
    for n in [0, 8, 20, 33, small.len() / 2, small.len() - 13] {
        let _ = decode_image(&small[..n], &d).expect_err("truncated PNG");
    }
    let mut jpg = Vec::new();
    image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(64, 64, |x, y| {
        image::Rgb([x as u8 * 4, y as u8 * 4, 9])
    }))
    .write_to(
        &mut std::io::Cursor::new(&mut jpg),
        image::ImageFormat::Jpeg,
    )
    .unwrap();
    assert!(decode_image(&jpg, &d).is_ok());
    for n in [3, 10, jpg.len() / 3, jpg.len() / 2, jpg.len() - 2] {
        // zune-jpeg fills a truncated scan with grey: Ok with the right size is a correct answer too.
        match decode_image(&jpg[..n], &d) {
            Ok(p) => assert_eq!((p.original_width, p.original_height), (64, 64)),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
    // Cut before its first scan, the JPEG has no pixels: an error of one line (zune-jpeg's message
    // ended with a newline, which the page showed as a blank line under the message).
    let sos = jpg
        .windows(2)
        .position(|w| w == [0xFF, 0xDA])
        .expect("a scan");
    let e = img_err(&jpg[..sos], &d).to_string();
    assert!(
        e.starts_with("the JPEG image could not be decoded") && !e.contains('\n') && e == e.trim(),
        "{e:?}"
    );
    let e = img_err(b"just some text, renamed photo.png", &d);
    assert!(
        matches!(e, ImageLoadError::UnknownFormat(_))
            && e.to_string().contains("not a PNG or JPEG")
    );
    assert_eq!(img_err(b"", &d), ImageLoadError::Empty);
    assert!(matches!(
        img_err(&png_header(0, 10), &d),
        ImageLoadError::NoPixels(0, 10)
    ));
    let e = rgba_to_photo(&[0; 12], 2, 2, &d).unwrap_err();
    assert!(matches!(e, ImageLoadError::BadRgba { expected: 16, .. }));
}

#[test]
fn tiny_and_very_wide_images_come_out_right() {
    let d = DecodeLimits::default();
    let one = png(image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(
        1,
        1,
        image::Rgb([1, 2, 3]),
    )));
    let p = decode_image(&one, &d).unwrap();
    assert_eq!(
        (p.rgb.dimensions(), p.scale, p.rgb.get_pixel(0, 0).0),
        ((1, 1), 1.0, [1, 2, 3])
    );
    // 20000 × 100: left half white, right half black → 1024 × 6 at scale 1024/20000.
    let wide = image::RgbImage::from_fn(20_000, 100, |x, _| {
        if x < 10_000 {
            image::Rgb([255; 3])
        } else {
            image::Rgb([0; 3])
        }
    });
    let p = decode_image(&png(image::DynamicImage::ImageRgb8(wide)), &d).unwrap();
    assert_eq!(p.rgb.dimensions(), (1024, 6));
    assert_eq!(p.scale, 1024.0 / 20_000.0);
    assert_eq!((p.original_width, p.original_height), (20_000, 100));
    assert_eq!(p.rgb.get_pixel(0, 0).0, [255; 3]);
    assert_eq!(p.rgb.get_pixel(1023, 5).0, [0; 3]);
    // Working column 511 covers original [9980.5, 10000) (white), 512 covers [10000, 10019.5) (black).
    assert_eq!(p.rgb.get_pixel(511, 0).0, [255; 3]);
    assert_eq!(p.rgb.get_pixel(512, 0).0, [0; 3]);
}

#[test]
fn sixteen_bit_grey_alpha_palette_progressive_and_cmyk_decode() {
    let d = DecodeLimits::default();
    // 16-bit RGB: 0x8080 → 128; 16-bit RGBA half-transparent black over white → 128.
    let rgb16 =
        image::ImageBuffer::<image::Rgb<u16>, _>::from_pixel(3, 2, image::Rgb([0x8080, 0, 65535]));
    let p = decode_image(&png(image::DynamicImage::ImageRgb16(rgb16)), &d).unwrap();
    assert_eq!(p.rgb.get_pixel(2, 1).0, [128, 0, 255]);
    let rgba16 =
        image::ImageBuffer::<image::Rgba<u16>, _>::from_pixel(2, 2, image::Rgba([0, 0, 0, 32768]));
    assert_eq!(
        decode_image(&png(image::DynamicImage::ImageRgba16(rgba16)), &d)
            .unwrap()
            .rgb
            .get_pixel(0, 0)
            .0,
        [127; 3]
    );
    // Grey + alpha: grey 100 at alpha 0 → white; at 255 → 100.
    let la = image::GrayAlphaImage::from_fn(2, 1, |x, _| {
        image::LumaA([100, if x == 0 { 0 } else { 255 }])
    });
    let p = decode_image(&png(image::DynamicImage::ImageLumaA8(la)), &d).unwrap();
    assert_eq!(
        (p.rgb.get_pixel(0, 0).0, p.rgb.get_pixel(1, 0).0),
        ([255; 3], [100; 3])
    );
    // Files written by Pillow (tests/data/images/make_images.py): four flat quadrants.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/images/");
    let quads = [
        ((8, 6), [220, 30, 30]),
        ((24, 6), [30, 200, 60]),
        ((8, 18), [40, 50, 210]),
        ((24, 18), [128, 128, 128]),
    ];
    for (file, tol) in [
        ("quadrants_palette.png", 0),
        ("quadrants_progressive.jpg", 3),
        ("quadrants_cmyk.jpg", 3),
    ] {
        let p = decode_image(&std::fs::read(format!("{dir}{file}")).unwrap(), &d).unwrap();
        assert_eq!(p.rgb.dimensions(), (32, 24), "{file}");
        for ((x, y), want) in quads {
            let got = p.rgb.get_pixel(x, y).0;
            for c in 0..3 {
                assert!(
                    (got[c] as i32 - want[c]).abs() <= tol,
                    "{file} at ({x}, {y}): {got:?} vs {want:?}"
                );
            }
        }
    }
    // Canvas pixels: alpha over white, downscaled the same way.
    let rgba: Vec<u8> = (0..2048 * 2).flat_map(|_| [0u8, 0, 0, 0]).collect();
    let p = rgba_to_photo(&rgba, 2048, 2, &d).unwrap();
    assert_eq!(
        (p.rgb.dimensions(), p.scale, p.rgb.get_pixel(0, 0).0),
        ((1024, 1), 0.5, [255; 3])
    );
}

// ------------------------------------------------------------------------------------------------
// Additions for issue 11: sizes, degenerate models, memory bounds, more buffers, more PNG kinds,
// JSON contracts.

/// A one-mesh model of float positions `p` (non-indexed triangles), as a .glb.
fn positions_glb(p: &[[f32; 3]], node: Value) -> Vec<u8> {
    let bin: Vec<u8> = p.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let json = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": p.len()}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [node],
        "scenes": [{"nodes": [0]}]
    });
    glb(&json, &bin)
}

#[test]
fn a_thousand_kilometre_and_a_micrometre_model_load_at_their_size_with_a_note() {
    // The unit triangle scaled by 1e6 (1000 km) and 1e-6 (1 µm): the mesh keeps the file's size
    // exactly (powers of ten times 0 or 1), and a note says why the size is odd.
    for (s, word) in [
        (1e6, "1000000.0 units across"),
        (1e-6, "only 0.0000 units across"),
    ] {
        let (mut j, b) = triangle();
        j["nodes"][0]["scale"] = json!([s, s, s]);
        let t = Instant::now();
        let m = load_model(&glb(&j, &b), &none).unwrap();
        assert!(t.elapsed() < Duration::from_secs(5));
        let size = m.mesh.bounds().size();
        assert_eq!((size.x, size.y, size.z), (s, s, 0.0));
        assert!(m.notes.iter().any(|n| n.contains(word)), "{:?}", m.notes);
    }
    // The same from the positions themselves (no node scale).
    let big = load_model(
        &positions_glb(
            &[[0.0, 0.0, 0.0], [1e6, 0.0, 0.0], [0.0, 1e6, 0.0]],
            json!({"mesh": 0}),
        ),
        &none,
    )
    .unwrap();
    assert_eq!(big.mesh.bounds().size().x, 1e6);
    assert!(big.notes.iter().any(|n| n.contains("centimetres")));
}

#[test]
fn zero_area_models_are_refused_and_a_single_triangle_loads() {
    let cases: [(&str, [[f32; 3]; 6]); 3] = [
        ("coincident", [[1.0, 2.0, 3.0]; 6]),
        (
            "collinear",
            [
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0],
                [2.0, 2.0, 2.0],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [5.0, 0.0, 0.0],
            ],
        ),
        (
            "tiny but zero",
            [
                [0.0, 0.0, 0.0],
                [1e-30, 0.0, 0.0],
                [2e-30, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
            ],
        ),
    ];
    for (what, p) in cases {
        let e = gltf_err(&positions_glb(&p, json!({"mesh": 0})));
        assert_eq!(
            e,
            GltfError::Mesh(finepose::MeshError::AllDegenerate(2)),
            "{what}"
        );
        assert_eq!(
            e.to_string(),
            "the model has 2 triangles but all of them have zero area",
            "{what}"
        );
    }
    // A node scale of zero flattens a good triangle to nothing.
    let (mut j, b) = triangle();
    j["nodes"][0]["scale"] = json!([0, 0, 0]);
    assert!(matches!(
        gltf_err(&glb(&j, &b)),
        GltfError::Mesh(finepose::MeshError::AllDegenerate(1))
    ));
    // One good triangle: loads as exactly itself, one part, no note.
    let m = load_model(
        &positions_glb(
            &[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.25, 0.0]],
            json!({"mesh": 0, "name": "tri"}),
        ),
        &none,
    )
    .unwrap();
    assert_eq!(m.mesh.triangles(), &[[0, 1, 2]]);
    assert_eq!(m.mesh.part_names(), &["tri".to_owned()]);
    assert!((m.mesh.triangle_normal(0).z - 0.125).abs() < 1e-12);
    assert!(m.notes.is_empty(), "{:?}", m.notes);
    // A good triangle among degenerate ones also loads (degenerate ones are harmless).
    let mut p = [[0.0f32; 3]; 9];
    p[3..6].copy_from_slice(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_eq!(
        load_model(&positions_glb(&p, json!({"mesh": 0})), &none)
            .unwrap()
            .mesh
            .triangles()
            .len(),
        3
    );
}

#[test]
fn millions_of_triangles_above_the_cap_are_refused_quickly_without_allocating() {
    // Counts only (no data that large exists), through three routes: one huge index accessor, node
    // instances of a mesh, and a triangle strip; each must be refused before anything is sized by
    // the count. The peak memory is measured.
    let (mut huge, b) = triangle();
    huge["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5125, "type": "SCALAR", "count": 3u64 * 50_000_000}));
    huge["meshes"][0]["primitives"][0]["indices"] = json!(1);
    let (mut inst, _) = triangle();
    inst["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5125, "type": "SCALAR", "count": 30_000}));
    inst["meshes"][0]["primitives"][0]["indices"] = json!(1);
    inst["nodes"] = Value::Array((0..1000).map(|_| json!({"mesh": 0})).collect());
    inst["scenes"][0]["nodes"] = json!((0..1000).collect::<Vec<_>>());
    let (mut strip, _) = triangle();
    strip["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5125, "type": "SCALAR", "count": 2_000_003}));
    strip["meshes"][0]["primitives"][0]["indices"] = json!(1);
    strip["meshes"][0]["primitives"][0]["mode"] = json!(5);
    for (what, j, count) in [
        ("indices", huge, 50_000_000u64),
        ("instances", inst, 10_000_000),
        ("strip", strip, 2_000_001),
    ] {
        let bytes = glb(&j, &b);
        let t = Instant::now();
        let (r, peak) = peak_bytes(|| load_model(&bytes, &none));
        let took = t.elapsed();
        let e = r.expect_err(what);
        assert!(
            matches!(e, GltfError::TooManyTriangles { count: c, .. } if c == count),
            "{what}: {e}"
        );
        assert!(
            e.to_string().contains("more than the limit of 2000000"),
            "{e}"
        );
        // What the JSON itself needs (a few hundred kB for 1000 nodes), nothing like 6 × 10⁷ indices.
        assert!(peak < 4 * MIB, "{what}: peak {peak} bytes");
        assert!(took < Duration::from_secs(2), "{what}: {took:?}");
        println!("{what}: refused in {took:?}, peak {} kB", peak / 1024);
    }
}

#[test]
fn hostile_images_are_refused_within_bounded_memory() {
    let d = DecodeLimits::default();
    let (r, peak) = peak_bytes(|| decode_image(&png_header(30_000, 30_000), &d));
    assert!(matches!(r, Err(ImageLoadError::TooManyPixels { .. })));
    assert!(peak < MIB, "30000² header: peak {peak}");
    // The bomb (6400² of zeros in a few tens of kB) is refused from its header.
    let bomb = png(image::DynamicImage::ImageLuma8(image::GrayImage::new(
        6400, 6400,
    )));
    let (r, peak) = peak_bytes(|| decode_image(&bomb, &d));
    assert!(matches!(r, Err(ImageLoadError::TooManyPixels { .. })));
    assert!(peak < MIB, "bomb: peak {peak}");
    // A bomb under the pixel limit (5000 × 5000 grey, 25 MB decoded from ~25 kB) decodes within what
    // it needs: the decoded image plus the working copy, not a multiple of it.
    let bomb = png(image::DynamicImage::ImageLuma8(image::GrayImage::new(
        5000, 5000,
    )));
    assert!(bomb.len() < 300_000, "{}", bomb.len());
    let (r, peak) = peak_bytes(|| decode_image(&bomb, &d));
    assert_eq!(r.unwrap().rgb.dimensions(), (1024, 1024));
    assert!(
        peak < 25 * MIB + 16 * MIB,
        "5000² bomb: peak {} MiB",
        peak / MIB
    );
    // JPEG claiming 65500 × 65500 (patched SOF0): refused from the frame header.
    let mut jpg = Vec::new();
    image::DynamicImage::ImageRgb8(image::RgbImage::new(16, 16))
        .write_to(
            &mut std::io::Cursor::new(&mut jpg),
            image::ImageFormat::Jpeg,
        )
        .unwrap();
    let sof = jpg
        .windows(2)
        .position(|w| w == [0xFF, 0xC0])
        .expect("baseline SOF0");
    jpg[sof + 5..sof + 9].copy_from_slice(&[0xFF, 0xDC, 0xFF, 0xDC]);
    let (r, peak) = peak_bytes(|| decode_image(&jpg, &d));
    let e = r.unwrap_err();
    assert!(
        matches!(
            e,
            ImageLoadError::TooManyPixels {
                width: 65500,
                height: 65500,
                ..
            }
        ),
        "{e}"
    );
    assert!(peak < 4 * MIB, "huge JPEG header: peak {peak}");
}

#[test]
fn data_uri_and_external_buffer_variants() {
    use base64::Engine as _;
    let (mut j, b) = triangle();
    let b64 = base64::engine::general_purpose::STANDARD.encode(&b);
    let load = |j: &Value| load_model(&serde_json::to_vec(j).unwrap(), &none);
    // Valid: wrapped lines and spaces; padding dropped; another media type.
    let wrapped: String = b64
        .as_bytes()
        .chunks(10)
        .map(|c| format!("{}\n ", String::from_utf8_lossy(c)))
        .collect();
    for uri in [
        format!("data:application/octet-stream;base64,{wrapped}"),
        format!("data:;base64,{}", b64.trim_end_matches('=')),
        format!("data:application/gltf-buffer;base64,{b64}"),
    ] {
        j["buffers"][0]["uri"] = json!(uri);
        assert_eq!(load(&j).unwrap().mesh.triangles().len(), 1, "{uri}");
    }
    // Broken: no comma, not base64-encoded, characters outside the alphabet, an empty payload.
    for (uri, says) in [
        ("data:application/octet-stream;base64", "no ','"),
        ("data:text/plain,hello", "only base64"),
        (
            "data:application/octet-stream;base64,AAAA!!!!",
            "not valid base64",
        ),
        (
            "data:application/octet-stream;base64,",
            "should hold 36 bytes but has only 0",
        ),
    ] {
        j["buffers"][0]["uri"] = json!(uri);
        let bytes = serde_json::to_vec(&j).unwrap();
        let e = gltf_err(&bytes);
        assert!(e.to_string().contains(says), "{uri}: {e}");
    }
    // External: the resolver's answer too short; percent-encoded names; a second, missing buffer.
    j["buffers"][0]["uri"] = json!("parts/tri%C3%A9.bin");
    let bytes = serde_json::to_vec(&j).unwrap();
    let short = |u: &str| (u == "parts/trié.bin").then(|| vec![0u8; 12]);
    let e = load_model(&bytes, &short).unwrap_err();
    assert_eq!(
        e,
        GltfError::BufferTooShort {
            buffer: 0,
            declared: 36,
            actual: 12
        }
    );
    let good = |u: &str| (u == "parts/trié.bin").then(|| b.clone());
    assert_eq!(load_model(&bytes, &good).unwrap().mesh.triangles().len(), 1);
    j["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": 4, "uri": "gone.bin"}));
    j["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 1, "byteLength": 4}));
    j["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 1, "componentType": 5121, "type": "SCALAR", "count": 3}));
    j["meshes"][0]["primitives"][0]["indices"] = json!(1);
    let e = load_model(&serde_json::to_vec(&j).unwrap(), &good).unwrap_err();
    assert!(
        matches!(&e, GltfError::ExternalUnavailable { buffer: 1, uri } if uri == "gone.bin"),
        "{e}"
    );
}

/// A PNG written by hand: `IHDR` for `w × h` at `depth` bits, colour type `colour`, the given
/// filtered rows (filter byte 0 is added), optional PLTE and tRNS, zlib with stored blocks. For the
/// kinds the `image` crate cannot write (palette, transparency chunks, 1/2-bit grey).
fn png_raw(
    w: u32,
    h: u32,
    depth: u8,
    colour: u8,
    rows: &[&[u8]],
    plte: Option<&[u8]>,
    trns: Option<&[u8]>,
) -> Vec<u8> {
    fn crc32(data: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    }
    let raw: Vec<u8> = rows
        .iter()
        .flat_map(|r| std::iter::once(0u8).chain(r.iter().copied()))
        .collect();
    // zlib: header, one stored block (raw ≤ 65535 bytes here), Adler-32.
    let mut z = vec![0x78, 0x01, 1];
    z.extend_from_slice(&(raw.len() as u16).to_le_bytes());
    z.extend_from_slice(&(!(raw.len() as u16)).to_le_bytes());
    z.extend_from_slice(&raw);
    let (mut a, mut b) = (1u32, 0u32);
    for &x in &raw {
        a = (a + u32::from(x)) % 65521;
        b = (b + a) % 65521;
    }
    z.extend_from_slice(&((b << 16) | a).to_be_bytes());
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[depth, colour, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    if let Some(p) = plte {
        chunk(&mut out, b"PLTE", p);
    }
    if let Some(t) = trns {
        chunk(&mut out, b"tRNS", t);
    }
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[test]
fn palette_transparency_low_bit_and_sixteen_bit_grey_alpha_pngs_decode_to_the_right_colours() {
    let d = DecodeLimits::default();
    let px = |bytes: &[u8]| {
        let p = decode_image(bytes, &d).unwrap();
        (0..p.rgb.width())
            .map(|x| p.rgb.get_pixel(x, 0).0)
            .collect::<Vec<_>>()
    };
    // 2-bit palette of four colours, entry 1 half transparent and entry 3 fully (tRNS): over white,
    // (30, 200, 60) at alpha 128 → (c·128 + 255·127 + 127) / 255.
    let plte = [220, 30, 30, 30, 200, 60, 40, 50, 210, 128, 128, 128];
    let over = |c: u32, a: u32| ((c * a + 255 * (255 - a) + 127) / 255) as u8;
    let got = px(&png_raw(
        4,
        1,
        2,
        3,
        &[&[0b00_01_10_11]],
        Some(&plte),
        Some(&[255, 128, 255, 0]),
    ));
    assert_eq!(
        got,
        vec![
            [220, 30, 30],
            [over(30, 128), over(200, 128), over(60, 128)],
            [40, 50, 210],
            [255, 255, 255]
        ]
    );
    // 8-bit palette, no transparency, 1 × 1.
    assert_eq!(
        px(&png_raw(1, 1, 8, 3, &[&[2]], Some(&plte), None)),
        vec![[40, 50, 210]]
    );
    // 1-bit grey: 0 → black, 1 → white.
    assert_eq!(
        px(&png_raw(8, 1, 1, 0, &[&[0b1010_0000]], None, None)),
        [
            [255; 3], [0; 3], [255; 3], [0; 3], [0; 3], [0; 3], [0; 3], [0; 3]
        ]
    );
    // 4-bit grey: 15 → 255, 8 → 136 (8 · 17).
    assert_eq!(
        px(&png_raw(2, 1, 4, 0, &[&[0xF8]], None, None)),
        vec![[255; 3], [136; 3]]
    );
    // 16-bit grey + alpha: grey 0x8080 opaque → 128; grey 0 at alpha 0 → white; grey 0 at half → 127/128.
    let row: Vec<u8> = [0x8080u16, 0xFFFF, 0, 0, 0, 0x8000]
        .iter()
        .flat_map(|v| v.to_be_bytes())
        .collect();
    let got = px(&png_raw(3, 1, 16, 4, &[&row], None, None));
    assert_eq!(got, vec![[128; 3], [255; 3], [127; 3]]);
    // 16-bit grey 1 × 1.
    assert_eq!(
        px(&png_raw(1, 1, 16, 0, &[&[0xFF, 0xFF]], None, None)),
        vec![[255; 3]]
    );
    // A palette index past the palette is an error or a defined colour, never a panic.
    let _ = decode_image(&png_raw(1, 1, 8, 3, &[&[200]], Some(&plte), None), &d);
    // A palette image without PLTE: an error with a sentence.
    let e = decode_image(&png_raw(1, 1, 8, 3, &[&[0]], None, None), &d).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("the PNG image could not be decoded"),
        "{e}"
    );
}

#[test]
fn one_pixel_jpeg_and_very_wide_jpeg_and_tall_png_come_out_right() {
    let d = DecodeLimits::default();
    let jpeg = |img: image::RgbImage| {
        let mut out = Vec::new();
        image::DynamicImage::ImageRgb8(img)
            .write_to(
                &mut std::io::Cursor::new(&mut out),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        out
    };
    let p = decode_image(
        &jpeg(image::RgbImage::from_pixel(
            1,
            1,
            image::Rgb([200, 100, 50]),
        )),
        &d,
    )
    .unwrap();
    assert_eq!((p.rgb.dimensions(), p.scale), ((1, 1), 1.0));
    let got = p.rgb.get_pixel(0, 0).0;
    assert!(
        got.iter()
            .zip([200, 100, 50])
            .all(|(&g, w)| (i32::from(g) - w).abs() <= 4),
        "{got:?}"
    );
    // 20000 × 16 JPEG, left half white: 1024 × 1 at scale 1024/20000 (ceil(16 · 0.0512) = 1).
    let wide = image::RgbImage::from_fn(20_000, 16, |x, _| {
        if x < 10_000 {
            image::Rgb([255; 3])
        } else {
            image::Rgb([0; 3])
        }
    });
    let p = decode_image(&jpeg(wide), &d).unwrap();
    assert_eq!(
        (p.rgb.dimensions(), p.scale),
        ((1024, 1), 1024.0 / 20_000.0)
    );
    assert!(
        p.rgb.get_pixel(100, 0).0.iter().all(|&v| v >= 250)
            && p.rgb.get_pixel(900, 0).0.iter().all(|&v| v <= 5)
    );
    // 3 × 20000 PNG: 1 × 1024 (ceil(3 · 0.0512) = 1), top half black.
    let tall = image::GrayImage::from_fn(3, 20_000, |_, y| {
        image::Luma([if y < 10_000 { 0 } else { 255 }])
    });
    let p = decode_image(&png(image::DynamicImage::ImageLuma8(tall)), &d).unwrap();
    assert_eq!(
        (p.rgb.dimensions(), p.scale),
        ((1, 1024), 1024.0 / 20_000.0)
    );
    assert_eq!(
        (p.rgb.get_pixel(0, 511).0, p.rgb.get_pixel(0, 512).0),
        ([0; 3], [255; 3])
    );
}

#[test]
fn ground_truth_and_detections_json_with_missing_keys_wrong_types_and_huge_numbers() {
    use finepose::eval::contract::{read_detections, read_ground_truth};
    let gt = json!({"image": "0001.png", "width": 640, "height": 480,
        "objects": [{"model": "lack.glb", "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0.0, 0.1, 3.0],
                     "f": 700.0, "bbox": [10, 20, 110, 220], "visible_fraction": 1.0}]});
    let det = json!({"detections": [{"model": "lack.glb", "score": 1.7, "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        "t": [0.0, 0.1, 3.0], "f": 700.0, "bbox": [10, 20, 110, 220]}], "timings_ms": {"edges": 1.5}});
    let gt_err = |v: &Value| {
        let t = Instant::now();
        let e = read_ground_truth(&serde_json::to_vec(v).unwrap(), "0001.json")
            .expect_err("must be refused")
            .to_string();
        assert!(t.elapsed() < Duration::from_secs(2));
        assert!(e.starts_with("0001.json"), "{e}");
        e
    };
    let det_err = |v: &Value| {
        read_detections(&serde_json::to_vec(v).unwrap(), "0001.json")
            .expect_err("must be refused")
            .to_string()
    };
    assert!(read_ground_truth(&serde_json::to_vec(&gt).unwrap(), "g").is_ok());
    assert!(read_detections(&serde_json::to_vec(&det).unwrap(), "d").is_ok());
    // Every key missing, one at a time: the message names it.
    for key in ["image", "width", "height", "objects"] {
        let mut v = gt.clone();
        v.as_object_mut().unwrap().remove(key);
        assert!(
            gt_err(&v).contains(&format!("missing field `{key}`")),
            "{key}"
        );
    }
    for key in ["model", "R", "t", "f", "bbox", "visible_fraction"] {
        let mut v = gt.clone();
        v["objects"][0].as_object_mut().unwrap().remove(key);
        assert!(
            gt_err(&v).contains(&format!("missing field `{key}`")),
            "{key}"
        );
        if key != "visible_fraction" {
            let mut v = det.clone();
            v["detections"][0].as_object_mut().unwrap().remove(key);
            assert!(
                det_err(&v).contains(&format!("missing field `{key}`")),
                "{key}"
            );
        }
    }
    // Wrong types.
    for (path, bad) in [
        ("/width", json!("640")),
        ("/objects", json!({})),
        ("/objects/0/R", json!([[1, 0, 0], [0, 1, 0]])),
        ("/objects/0/t", json!([0, 0])),
        ("/objects/0/f", json!(null)),
        ("/objects/0/bbox", json!("0 0 1 1")),
        ("/image", json!(1)),
        ("/width", json!(-1)),
        ("/width", json!(1.5)),
    ] {
        let mut v = gt.clone();
        *v.pointer_mut(path).unwrap() = bad.clone();
        let e = gt_err(&v);
        assert!(
            e.contains("invalid") || e.contains("expected"),
            "{path} = {bad}: {e}"
        );
    }
    // Huge numbers: beyond f64 (serde refuses), beyond u32, beyond the sanity limits.
    let text = serde_json::to_string(&gt).unwrap();
    for (from, to, says) in [
        ("3.0]", "1e400]", "0001.json"),
        ("3.0]", "1e300]", "beyond the limit"),
        ("700.0", "1e300", "focal length"),
        ("\"width\":640", "\"width\":10000000000", "invalid value"),
        ("[10,20,110,220]", "[10,20,1e300,220]", "bbox"),
        (
            "\"visible_fraction\":1.0",
            "\"visible_fraction\":1e300",
            "visible_fraction",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let e = read_ground_truth(text.replace(from, to).as_bytes(), "0001.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{to}: {e}");
    }
    let dtext = serde_json::to_string(&det).unwrap();
    assert!(read_detections(dtext.replace("1.7", "1e999").as_bytes(), "d").is_err());
    assert!(
        read_detections(dtext.replace("1.5", "\"fast\"").as_bytes(), "d")
            .unwrap_err()
            .to_string()
            .contains("invalid type")
    );
    // Not JSON, empty, nested 100 000 deep (the parser's recursion limit, no stack overflow).
    for bytes in [
        b"".to_vec(),
        b"\xFF\xFE garbage".to_vec(),
        format!("{}{}", "[".repeat(100_000), "]".repeat(100_000)).into_bytes(),
    ] {
        assert!(
            read_ground_truth(&bytes, "x.json")
                .unwrap_err()
                .to_string()
                .starts_with("x.json is not a valid ground truth file")
        );
        assert!(read_detections(&bytes, "x.json").is_err());
    }
    // 100 000 detections: read in bounded time and memory (about 1 kB each, no blow-up).
    let one = serde_json::to_string(&det["detections"][0]).unwrap();
    let many = format!("{{\"detections\": [{}]}}", vec![one; 100_000].join(","));
    let t = Instant::now();
    let (r, peak) = peak_bytes(|| read_detections(many.as_bytes(), "many.json"));
    assert_eq!(r.unwrap().detections.len(), 100_000);
    assert!(
        peak < 64 * MIB && t.elapsed() < Duration::from_secs(5),
        "peak {} MiB in {:?}",
        peak / MIB,
        t.elapsed()
    );
}

#[test]
fn rgba_sizes_whose_byte_count_overflows_u64_are_a_length_error() {
    // u32::MAX × u32::MAX × 4 bytes overflows u64: the expected length saturates instead of wrapping
    // (which gave a wrong number in release builds and an overflow panic in debug builds).
    let e = rgba_to_photo(&[0; 16], u32::MAX, u32::MAX, &DecodeLimits::default()).unwrap_err();
    assert_eq!(
        e,
        ImageLoadError::BadRgba {
            len: 16,
            width: u32::MAX,
            height: u32::MAX,
            expected: u64::MAX
        }
    );
    assert!(
        e.to_string()
            .contains("do not make a 4294967295 × 4294967295 image"),
        "{e}"
    );
}
