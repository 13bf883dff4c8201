//! Photos as they come (issue 28): a JPEG whose pixels are stored turned, with an Exif Orientation
//! of 6 ("turn 90° clockwise to view"), as phones write them. Every command reads it through the
//! pipeline's decoder, so it is the upright photo everywhere: `decode_image` gives the upright size
//! and (nearly: the turned pixels were JPEG-encoded once more) the upright pixels, `finepose overlay`
//! and `finepose detect --overlay` draw over the upright photo at its size, and `finepose detect`
//! finds the same pose as on the upright file.
//!
//! It also pins the native decoder's pixels of two JPEGs by a checksum, which tests/wasm.rs checks
//! the wasm decoder against.
#![cfg(not(target_arch = "wasm32"))]

use std::path::{Path, PathBuf};
use std::process::Command;

use finepose::eval::contract::read_detections;
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::image::decode::{DecodeLimits, decode_image};
use finepose::model::catalog::by_name;

/// The committed upright scene (path-traced lack, 640 × 480) and its true focal length.
const SCENE: &str = "tests/data/pathtraced/images/0004.jpg";
const MODEL: &str = "lack";

/// FNV-1a (64-bit) of the native decoder's RGB bytes of `tests/data/pathtraced/images/0000.jpg`
/// (640 × 480), measured once natively; tests/wasm.rs asserts the wasm decoder gives the same.
pub const FNV_0000: u64 = 0xf8b0_c8ac_1830_ea5c;
/// The same for `0000.jpg` with an Exif Orientation 6 segment inserted ([`with_orientation`]):
/// the same pixels turned 90° clockwise, 480 × 640.
pub const FNV_0000_ORIENTATION_6: u64 = 0x13e7_9536_9ab3_d9f6;

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// `jpeg` with a minimal Exif APP1 segment right after SOI: "Exif\0\0", a little-endian TIFF header,
/// IFD0 with one entry (Orientation, 0x0112, SHORT, count 1) and no next IFD.
fn with_orientation(jpeg: &[u8], orientation: u16) -> Vec<u8> {
    assert_eq!(&jpeg[..2], &[0xFF, 0xD8], "a JPEG starts with SOI");
    let mut tiff = Vec::new();
    tiff.extend_from_slice(b"II*\0");
    tiff.extend_from_slice(&8u32.to_le_bytes()); // IFD0 right after the header
    tiff.extend_from_slice(&1u16.to_le_bytes()); // one entry
    tiff.extend_from_slice(&0x0112u16.to_le_bytes());
    tiff.extend_from_slice(&3u16.to_le_bytes()); // SHORT
    tiff.extend_from_slice(&1u32.to_le_bytes());
    tiff.extend_from_slice(&orientation.to_le_bytes());
    tiff.extend_from_slice(&[0, 0]); // the value field's unused half
    tiff.extend_from_slice(&0u32.to_le_bytes()); // no IFD1
    let mut app1 = b"Exif\0\0".to_vec();
    app1.extend_from_slice(&tiff);
    let mut out = vec![0xFF, 0xD8, 0xFF, 0xE1];
    out.extend_from_slice(&(app1.len() as u16 + 2).to_be_bytes());
    out.extend_from_slice(&app1);
    out.extend_from_slice(&jpeg[2..]);
    out
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn decode(bytes: &[u8]) -> finepose::image::decode::Photo {
    decode_image(bytes, &DecodeLimits::default()).expect("decodes")
}

/// The scene's pixels stored turned 90° counter-clockwise (so that a viewer applying Orientation 6,
/// 90° clockwise, sees them upright), JPEG-encoded, with Orientation 6 in its Exif.
fn turned_scene() -> Vec<u8> {
    let upright = decode(&std::fs::read(root().join(SCENE)).expect("the scene"));
    let stored = image::imageops::rotate270(&upright.rgb);
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95)
        .encode_image(&stored)
        .expect("encodes");
    with_orientation(&jpeg, 6)
}

#[test]
fn native_decoder_checksums_of_the_jpegs_the_wasm_test_decodes() {
    let jpeg = std::fs::read(root().join("tests/data/pathtraced/images/0000.jpg")).expect("jpeg");
    let plain = decode(&jpeg);
    let turned = decode(&with_orientation(&jpeg, 6));
    assert_eq!(plain.rgb.dimensions(), (640, 480));
    assert_eq!(turned.rgb.dimensions(), (480, 640));
    assert_eq!((turned.original_width, turned.original_height), (480, 640));
    assert_eq!(turned.rgb, image::imageops::rotate90(&plain.rgb));
    eprintln!(
        "FNV-1a: 0000.jpg {:#018x}, with Orientation 6 {:#018x}",
        fnv1a(plain.rgb.as_raw()),
        fnv1a(turned.rgb.as_raw())
    );
    assert_eq!(fnv1a(plain.rgb.as_raw()), FNV_0000);
    assert_eq!(fnv1a(turned.rgb.as_raw()), FNV_0000_ORIENTATION_6);
}

#[test]
fn an_orientation_6_jpeg_is_the_upright_photo_to_every_command() {
    let scene = root().join(SCENE);
    let turned_bytes = turned_scene();
    // The decoder: upright size, nearly the upright pixels.
    let upright = decode(&std::fs::read(&scene).expect("the scene"));
    let turned = decode(&turned_bytes);
    assert_eq!(turned.rgb.dimensions(), upright.rgb.dimensions());
    assert_eq!(
        (turned.original_width, turned.original_height),
        (upright.original_width, upright.original_height)
    );
    let diff: u64 = turned
        .rgb
        .as_raw()
        .iter()
        .zip(upright.rgb.as_raw())
        .map(|(&a, &b)| u64::from(a.abs_diff(b)))
        .sum();
    let mean = diff as f64 / upright.rgb.as_raw().len() as f64;
    eprintln!("mean |turned − upright| = {mean:.3} levels");
    assert!(
        mean < 2.0,
        "the turned photo decodes {mean:.2} levels off the upright one"
    );

    let work = std::env::temp_dir().join(format!("finepose-photos-{}", std::process::id()));
    std::fs::create_dir_all(&work).expect("work dir");
    let turned_path = work.join("turned.jpg");
    std::fs::write(&turned_path, &turned_bytes).expect("write the turned JPEG");
    let bin = env!("CARGO_BIN_EXE_finepose");
    let models = work.join("models");
    let out = Command::new(bin)
        .args(["models", "--out"])
        .arg(&models)
        .output()
        .expect("finepose models");
    assert!(out.status.success(), "finepose models failed");
    let model = models.join(format!("{MODEL}.glb"));
    let gt = finepose::eval::contract::read_ground_truth(
        &std::fs::read(root().join("tests/data/pathtraced/gt/0004.json")).expect("gt"),
        "0004",
    )
    .expect("ground truth");
    assert_eq!(gt.objects[0].model, format!("{MODEL}.glb"));
    let focal = gt.objects[0].focal_px.to_string();
    // Both detections at once (two cores); the turned one also draws its overlay.
    let detect = |image: &Path, json: &PathBuf, overlay: Option<&PathBuf>| {
        let mut c = Command::new(bin);
        c.arg("detect")
            .arg("--model")
            .arg(&model)
            .arg("--image")
            .arg(image)
            .args(["--focal", &focal, "--out"])
            .arg(json);
        if let Some(o) = overlay {
            c.arg("--overlay").arg(o);
        }
        c.spawn().expect("finepose detect")
    };
    let (up_json, turned_json) = (work.join("upright.json"), work.join("turned.json"));
    let detect_overlay = work.join("detect_overlay.png");
    let mut a = detect(&scene, &up_json, None);
    let mut b = detect(&turned_path, &turned_json, Some(&detect_overlay));
    assert!(
        a.wait().expect("wait").success(),
        "detect on the upright file"
    );
    assert!(
        b.wait().expect("wait").success(),
        "detect on the turned file"
    );
    let top = |p: &Path| {
        read_detections(&std::fs::read(p).expect("detections"), "d")
            .expect("valid detections")
            .detections
            .first()
            .expect("a detection")
            .clone()
    };
    let (up_top, turned_top) = (top(&up_json), top(&turned_json));
    let mesh = by_name(MODEL).expect("catalog model").mesh;
    let error = symmetric_pose_error(
        mesh.positions(),
        &detect_symmetry(&mesh),
        &turned_top.pose,
        &up_top.pose,
    );
    eprintln!("top pose on the turned file vs the upright one: Eq. 9 {error:.4}");
    // A photo read sideways gives no correct pose at all. Read upright, the two files' pixels
    // differ by the JPEG's re-encoding, and the pipeline may settle on two correct poses a few
    // hundredths apart (session 23: 0.040 and 0.010 off the truth, 0.043 apart; 0.02 was the bound
    // before): both must be correct to 0.05, and within 0.06 of each other.
    let sym = detect_symmetry(&mesh);
    let truth = &gt.objects[0].pose;
    for (name, d) in [("upright", &up_top), ("turned", &turned_top)] {
        let e = symmetric_pose_error(mesh.positions(), &sym, &d.pose, truth);
        eprintln!("{name} file's top pose: Eq. 9 {e:.4} off the truth");
        assert!(
            e < 0.05,
            "the {name} file's top pose is {e:.3} (Eq. 9) off the truth"
        );
    }
    assert!(
        error < 0.06,
        "the turned file's top pose is {error:.3} (Eq. 9) off the upright one's"
    );

    // The overlays: upright, at the upright size.
    let overlay = work.join("overlay.png");
    let out = Command::new(bin)
        .arg("overlay")
        .arg("--image")
        .arg(&turned_path)
        .arg("--model")
        .arg(&model)
        .arg("--pose")
        .arg(&turned_json)
        .arg("--out")
        .arg(&overlay)
        .output()
        .expect("finepose overlay");
    assert!(
        out.status.success(),
        "finepose overlay failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for p in [&overlay, &detect_overlay] {
        let img = image::open(p).expect("the overlay PNG").to_rgb8();
        assert_eq!(img.dimensions(), (640, 480), "{}", p.display());
        // Away from the outline the overlay is the upright photo.
        let (mut same, mut n) = (0usize, 0usize);
        for (o, u) in img.pixels().zip(upright.rgb.pixels()) {
            n += 1;
            if o.0.iter().zip(u.0).all(|(&x, y)| x.abs_diff(y) <= 12) {
                same += 1;
            }
        }
        let share = same as f64 / n as f64;
        assert!(
            share > 0.9,
            "{}: only {share:.3} of it is the upright photo",
            p.display()
        );
    }

    // A file that is no photo is a sentence, not a panic (a truncated JPEG decodes, grey below
    // the cut, as in browsers).
    let broken = work.join("broken.jpg");
    std::fs::write(&broken, b"<html>not a photo</html>").expect("write");
    let out = Command::new(bin)
        .arg("overlay")
        .arg("--image")
        .arg(&broken)
        .arg("--model")
        .arg(&model)
        .arg("--pose")
        .arg(&turned_json)
        .arg("--out")
        .arg(work.join("broken.png"))
        .output()
        .expect("finepose overlay");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "a file that is no photo was drawn over"
    );
    assert!(
        stderr.starts_with("finepose: cannot read the image") && !stderr.contains("panicked"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&work);
}
