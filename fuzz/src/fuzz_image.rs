//! Fuzzes image decoding with limits (`decode_image`) and canvas pixels (`rgba_to_photo`) with fuzzed
//! sizes and limits.
//!
//! Byte 0 picks the working long side (1 + b0·4, so 1..=1021), byte 1 the pixel limit (b1 = 0: the
//! default 40 MP; else b1 × 65 536 pixels), bytes 2..6 a width and height (u16 each) for
//! `rgba_to_photo`; the rest is the file. Inputs shorter than 6 bytes are decoded as they are.
//! Invariants on success: the working image fits the long side, its size is `ceil(side · scale)`,
//! `scale` is in (0, 1], an Exif focal length is within 0.2–20 times the long side, and canvas
//! pixels carry none.

use finepose::image::decode::{DecodeLimits, Photo, decode_image, rgba_to_photo};

fn check(p: &Photo, limits: &DecodeLimits) {
    let (w, h) = p.rgb.dimensions();
    if let Some(e) = p.exif_focal {
        // Exif's focal length is kept only within 0.2–20 times the long side.
        let long = f64::from(p.original_width.max(p.original_height));
        assert!(
            e.focal_px.is_finite() && e.focal_px >= 0.2 * long && e.focal_px <= 20.0 * long,
            "{e:?}"
        );
    }
    assert!(w >= 1 && h >= 1);
    assert!(
        w.max(h) <= limits.max_long_side,
        "{w}×{h} over {}",
        limits.max_long_side
    );
    assert!(p.scale > 0.0 && p.scale <= 1.0);
    let long = p.original_width.max(p.original_height);
    if long > limits.max_long_side {
        assert_eq!(p.scale, f64::from(limits.max_long_side) / f64::from(long));
    }
    let want = |s: u32| {
        ((u64::from(s) * u64::from(limits.max_long_side.min(long))).div_ceil(u64::from(long)))
            .max(1) as u32
    };
    // Orientation may swap the sides; compare as sets.
    let (a, b) = (want(p.original_width), want(p.original_height));
    assert!((w, h) == (a, b) || (w, h) == (b, a), "{w}×{h} vs {a}×{b}");
}

/// `check` for canvas pixels, which come without Exif.
fn check_pixels(p: &Photo, limits: &DecodeLimits) {
    assert!(p.exif_focal.is_none());
    check(p, limits);
}

/// The body of `fuzz_image`.
pub fn fuzz_image(data: &[u8]) {
    let d = DecodeLimits::default();
    if data.len() < 6 {
        if let Ok(p) = decode_image(data, &d) {
            check(&p, &d);
        }
        return;
    }
    let limits = DecodeLimits {
        max_long_side: 1 + u32::from(data[0]) * 4,
        // Small pixel limits keep each execution fast; 0 stands for the default.
        max_pixels: if data[1] == 0 {
            d.max_pixels
        } else {
            u64::from(data[1]) << 16
        },
        max_alloc: d.max_alloc,
    };
    let file = &data[6..];
    if let Ok(p) = decode_image(file, &limits) {
        check(&p, &limits);
    }
    let (w, h) = (
        u32::from(u16::from_le_bytes([data[2], data[3]])),
        u32::from(u16::from_le_bytes([data[4], data[5]])),
    );
    // As given (usually a length mismatch, which must be an error), also with sizes up to u32::MAX
    // (bytes 0 and 1 as the high bytes) ...
    if let Ok(p) = rgba_to_photo(file, w, h, &limits) {
        check_pixels(&p, &limits);
    }
    let (wl, hl) = (w | u32::from(data[0]) << 24, h | u32::from(data[1]) << 24);
    if let Ok(p) = rgba_to_photo(file, wl, hl, &limits) {
        check_pixels(&p, &limits);
    }
    // ... and with the pixels the size needs (the bytes repeated), when that stays small.
    let need = u64::from(w) * u64::from(h) * 4;
    if need <= 1 << 22 && !file.is_empty() {
        let rgba: Vec<u8> = file.iter().copied().cycle().take(need as usize).collect();
        match rgba_to_photo(&rgba, w, h, &limits) {
            Ok(p) => check_pixels(&p, &limits),
            Err(e) => assert!(
                w == 0 || h == 0 || u64::from(w) * u64::from(h) > limits.max_pixels,
                "{e}"
            ),
        }
    }
}
