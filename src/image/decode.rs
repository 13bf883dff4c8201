//! Decoding photographs (PNG, JPEG) with limits, into the working-size RGB image every stage reads.
//!
//! The limits are checked on the header, before any pixel is decoded: the PNG size is read from its
//! IHDR chunk by hand (16 bytes in), the JPEG size from its frame header (through the decoder's
//! header pass), so a 30000 × 30000 header is refused in microseconds; `image::Limits` is set on the
//! decoder as well (`max_alloc`), as a second fence. Decoding is done by the `image` crate (png,
//! zune-jpeg): 1/2/4/8/16-bit grey, grey + alpha, palette, RGB and RGBA PNGs; baseline, progressive
//! and CMYK JPEGs (zune-jpeg converts CMYK to RGB). The EXIF orientation of a JPEG is applied, as
//! browsers do, so the photo is upright and `original_width × original_height` is its upright size.
//!
//! **Alpha** is composited over white (a transparent product shot is usually meant to be seen on a
//! white page), exactly in integers: `c' = (c·a + 255·(255 − a) + 127) / 255` (16-bit samples are
//! composited at 16 bits and then rounded to 8: `(v·255 + 32767) / 65535`).
//!
//! **Downscaling.** When the long side exceeds [`DecodeLimits::max_long_side`] (L), the image is
//! reduced by an exact area average written here (not `image::imageops`, whose filters use
//! floating-point kernels): with `scale = L / long_side`, working pixel `(i, j)` covers original
//! pixels `[i / scale, (i + 1) / scale) × [j / scale, (j + 1) / scale)`, the same scale on both
//! axes (the last column and row may cover less, and are averaged over what they cover). All weights
//! are integers (a source pixel is L units wide, a working pixel `long_side` units), so the result
//! is bit-identical natively and in wasm. A point at working pixel coordinate `u` is at `u / scale`
//! in the original. The source is read one row at a time; no full-size RGB copy is made.

use std::io::Cursor;

use image::{DynamicImage, ImageDecoder, RgbImage};

/// Limits on what [`decode_image`] accepts and the working size it produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// The most pixels (width × height) an image may have. Default: 40 000 000.
    pub max_pixels: u64,
    /// The longest side of the working image; larger images are downscaled. Default: 1024.
    pub max_long_side: u32,
    /// The most bytes the decoder may allocate for pixels. Default: 512 MiB.
    pub max_alloc: u64,
}

impl Default for DecodeLimits {
    fn default() -> Self {
        Self {
            max_pixels: 40_000_000,
            max_long_side: 1024,
            max_alloc: 512 << 20,
        }
    }
}

/// A photograph at working size, and how it relates to the original pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Photo {
    /// The working image (long side ≤ `max_long_side`), 8-bit sRGB as stored in the file.
    pub rgb: RgbImage,
    /// Working pixels per original pixel (≤ 1; exactly 1 when not downscaled).
    pub scale: f64,
    /// Width of the (upright) original, pixels.
    pub original_width: u32,
    /// Height of the (upright) original, pixels.
    pub original_height: u32,
    /// The focal length its Exif block states, in original pixels ([`super::exif`]); JPEG and PNG
    /// (`eXIf`) only, `None` for pixels handed over without their file.
    pub exif_focal: Option<super::exif::ExifFocal>,
}

/// Why an image could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImageLoadError {
    /// No bytes.
    #[error("the image file is empty")]
    Empty,
    /// Not PNG or JPEG.
    #[error("the file is not a PNG or JPEG image{0}")]
    UnknownFormat(String),
    /// A zero width or height.
    #[error("the image is {0} × {1} pixels: it has no pixels")]
    NoPixels(u32, u32),
    /// Over [`DecodeLimits::max_pixels`].
    #[error(
        "the image is {width} × {height} pixels ({megapixels:.0} megapixels), more than the limit of {limit_mp:.0} megapixels"
    )]
    TooManyPixels {
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
        /// width × height / 10⁶.
        megapixels: f64,
        /// The limit / 10⁶.
        limit_mp: f64,
    },
    /// Decoding would need more memory than [`DecodeLimits::max_alloc`].
    #[error("decoding the image would need {needed} bytes, more than the limit of {limit}")]
    TooMuchMemory {
        /// Bytes needed.
        needed: u64,
        /// The limit.
        limit: u64,
    },
    /// The decoder failed (truncated or corrupt data, an unsupported variant).
    #[error("the {format} image could not be decoded: {reason}")]
    Decode {
        /// "PNG" or "JPEG".
        format: &'static str,
        /// The decoder's message.
        reason: String,
    },
    /// RGBA pixels whose length does not match their size.
    #[error(
        "{len} bytes of RGBA pixels do not make a {width} × {height} image (which needs {expected})"
    )]
    BadRgba {
        /// Bytes given.
        len: usize,
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
        /// width × height × 4.
        expected: u64,
    },
    /// `max_long_side` is 0.
    #[error("the working image size must be at least 1 pixel")]
    BadLimits,
}

const PNG_SIGNATURE: &[u8; 8] = b"\x89PNG\r\n\x1a\n";

/// Decodes a PNG or JPEG into a [`Photo`] at working size, refusing oversized images from their
/// header before decoding.
pub fn decode_image(bytes: &[u8], limits: &DecodeLimits) -> Result<Photo, ImageLoadError> {
    if limits.max_long_side == 0 {
        return Err(ImageLoadError::BadLimits);
    }
    if bytes.is_empty() {
        return Err(ImageLoadError::Empty);
    }
    let mut budget = image::Limits::default();
    budget.max_alloc = Some(limits.max_alloc);
    if bytes.starts_with(PNG_SIGNATURE) {
        // IHDR must be the first chunk: length (4), "IHDR" (4), width (4), height (4).
        if let (Some(w), Some(h)) = (be_u32(bytes, 16), be_u32(bytes, 20)) {
            check_size(w, h, limits)?;
        }
        let err = |e: image::ImageError| decode_error("PNG", e);
        let decoder =
            image::codecs::png::PngDecoder::with_limits(Cursor::new(bytes), budget.clone())
                .map_err(err)?;
        decode_with(decoder, "PNG", limits, budget)
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        let err = |e: image::ImageError| decode_error("JPEG", e);
        let decoder = image::codecs::jpeg::JpegDecoder::new(Cursor::new(bytes)).map_err(err)?;
        decode_with(decoder, "JPEG", limits, budget)
    } else {
        let what = match image::guess_format(bytes) {
            Ok(f) => format!(" (it looks like {f:?}; only PNG and JPEG are supported)"),
            Err(_) => " (its first bytes are neither a PNG nor a JPEG signature)".to_owned(),
        };
        Err(ImageLoadError::UnknownFormat(what))
    }
}

/// RGBA pixels (row-major, 4 bytes per pixel, unpremultiplied, e.g. a canvas `ImageData`) as a
/// [`Photo`]: alpha over white, downscaled like [`decode_image`].
pub fn rgba_to_photo(
    rgba: &[u8],
    width: u32,
    height: u32,
    limits: &DecodeLimits,
) -> Result<Photo, ImageLoadError> {
    if limits.max_long_side == 0 {
        return Err(ImageLoadError::BadLimits);
    }
    // Saturating: u32::MAX² · 4 does not fit in u64 (it wrapped, and panicked in debug builds).
    let expected = (u64::from(width) * u64::from(height)).saturating_mul(4);
    if rgba.len() as u64 != expected {
        return Err(ImageLoadError::BadRgba {
            len: rgba.len(),
            width,
            height,
            expected,
        });
    }
    check_size(width, height, limits)?;
    let row_bytes = width as usize * 4;
    let rows = |y: u32, out: &mut [u8]| {
        let start = y as usize * row_bytes;
        let row = rgba.get(start..start + row_bytes).unwrap_or(&[]);
        for (o, p) in out.chunks_exact_mut(3).zip(row.chunks_exact(4)) {
            let a = p[3];
            for c in 0..3 {
                o[c] = over_white_8(p[c], a);
            }
        }
    };
    Ok(shrink(width, height, limits.max_long_side, rows))
}

fn be_u32(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at + 4)?;
    Some(u32::from_be_bytes([s[0], s[1], s[2], s[3]]))
}

fn check_size(width: u32, height: u32, limits: &DecodeLimits) -> Result<(), ImageLoadError> {
    if width == 0 || height == 0 {
        return Err(ImageLoadError::NoPixels(width, height));
    }
    let pixels = u64::from(width) * u64::from(height);
    if pixels > limits.max_pixels {
        return Err(ImageLoadError::TooManyPixels {
            width,
            height,
            megapixels: pixels as f64 / 1e6,
            limit_mp: limits.max_pixels as f64 / 1e6,
        });
    }
    Ok(())
}

fn decode_error(format: &'static str, e: image::ImageError) -> ImageLoadError {
    match e {
        image::ImageError::Limits(_) => ImageLoadError::Decode {
            format,
            reason: format!("it needs more memory than allowed ({e})"),
        },
        // Trimmed: zune-jpeg's messages end with a newline, which a one-line message must not.
        _ => ImageLoadError::Decode {
            format,
            reason: e.to_string().trim().to_owned(),
        },
    }
}

fn decode_with(
    mut decoder: impl ImageDecoder,
    format: &'static str,
    limits: &DecodeLimits,
    budget: image::Limits,
) -> Result<Photo, ImageLoadError> {
    let (w, h) = decoder.dimensions();
    check_size(w, h, limits)?;
    let needed = decoder.total_bytes();
    if needed > limits.max_alloc {
        return Err(ImageLoadError::TooMuchMemory {
            needed,
            limit: limits.max_alloc,
        });
    }
    let err = |e: image::ImageError| decode_error(format, e);
    let exif_focal = decoder
        .exif_metadata()
        .ok()
        .flatten()
        .and_then(|tiff| super::exif::focal_from_exif(&tiff, w, h));
    let orientation = decoder
        .orientation()
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    decoder.set_limits(budget).map_err(err)?;
    let img = DynamicImage::from_decoder(decoder).map_err(err)?;
    let mut photo = shrink(w, h, limits.max_long_side, |y, out| rgb_row(&img, y, out));
    photo.exif_focal = exif_focal;
    if orientation != image::metadata::Orientation::NoTransforms {
        let mut d = DynamicImage::ImageRgb8(photo.rgb);
        d.apply_orientation(orientation);
        photo.rgb = d.into_rgb8();
        use image::metadata::Orientation::{Rotate90, Rotate90FlipH, Rotate270, Rotate270FlipH};
        if matches!(
            orientation,
            Rotate90 | Rotate90FlipH | Rotate270 | Rotate270FlipH
        ) {
            std::mem::swap(&mut photo.original_width, &mut photo.original_height);
        }
    }
    Ok(photo)
}

/// `c` over white with alpha `a`, 8 bits, rounded.
#[inline]
fn over_white_8(c: u8, a: u8) -> u8 {
    let (c, a) = (u32::from(c), u32::from(a));
    ((c * a + 255 * (255 - a) + 127) / 255) as u8
}

/// A 16-bit sample to 8 bits, rounded.
#[inline]
fn to_8(v: u16) -> u8 {
    ((u32::from(v) * 255 + 32767) / 65535) as u8
}

/// `c` over white with alpha `a`, 16 bits, rounded, then to 8 bits.
#[inline]
fn over_white_16(c: u16, a: u16) -> u8 {
    let (c, a) = (u64::from(c), u64::from(a));
    to_8(((c * a + 65535 * (65535 - a) + 32767) / 65535) as u16)
}

/// Row `y` of `img` as RGB8 (alpha over white) into `out` (3 × width bytes).
fn rgb_row(img: &DynamicImage, y: u32, out: &mut [u8]) {
    let w = img.width() as usize;
    let y = y as usize;
    match img {
        DynamicImage::ImageLuma8(b) => {
            for (o, &l) in out
                .chunks_exact_mut(3)
                .zip(b.as_raw().get(y * w..(y + 1) * w).unwrap_or(&[]))
            {
                o.fill(l);
            }
        }
        DynamicImage::ImageLumaA8(b) => {
            for (o, p) in out.chunks_exact_mut(3).zip(
                b.as_raw()
                    .get(y * w * 2..(y + 1) * w * 2)
                    .unwrap_or(&[])
                    .chunks_exact(2),
            ) {
                o.fill(over_white_8(p[0], p[1]));
            }
        }
        DynamicImage::ImageRgb8(b) => {
            if let (Some(src), Some(dst)) = (
                b.as_raw().get(y * w * 3..(y + 1) * w * 3),
                out.get_mut(..w * 3),
            ) {
                dst.copy_from_slice(src);
            }
        }
        DynamicImage::ImageRgba8(b) => {
            for (o, p) in out.chunks_exact_mut(3).zip(
                b.as_raw()
                    .get(y * w * 4..(y + 1) * w * 4)
                    .unwrap_or(&[])
                    .chunks_exact(4),
            ) {
                for c in 0..3 {
                    o[c] = over_white_8(p[c], p[3]);
                }
            }
        }
        DynamicImage::ImageLuma16(b) => {
            for (o, &l) in out
                .chunks_exact_mut(3)
                .zip(b.as_raw().get(y * w..(y + 1) * w).unwrap_or(&[]))
            {
                o.fill(to_8(l));
            }
        }
        DynamicImage::ImageLumaA16(b) => {
            for (o, p) in out.chunks_exact_mut(3).zip(
                b.as_raw()
                    .get(y * w * 2..(y + 1) * w * 2)
                    .unwrap_or(&[])
                    .chunks_exact(2),
            ) {
                o.fill(over_white_16(p[0], p[1]));
            }
        }
        DynamicImage::ImageRgb16(b) => {
            for (o, p) in out.chunks_exact_mut(3).zip(
                b.as_raw()
                    .get(y * w * 3..(y + 1) * w * 3)
                    .unwrap_or(&[])
                    .chunks_exact(3),
            ) {
                for c in 0..3 {
                    o[c] = to_8(p[c]);
                }
            }
        }
        DynamicImage::ImageRgba16(b) => {
            for (o, p) in out.chunks_exact_mut(3).zip(
                b.as_raw()
                    .get(y * w * 4..(y + 1) * w * 4)
                    .unwrap_or(&[])
                    .chunks_exact(4),
            ) {
                for c in 0..3 {
                    o[c] = over_white_16(p[c], p[3]);
                }
            }
        }
        other => {
            // Float images never come from PNG or JPEG; convert the one row through RGBA8.
            let row = other.crop_imm(0, y as u32, other.width(), 1).into_rgba8();
            for (o, p) in out.chunks_exact_mut(3).zip(row.as_raw().chunks_exact(4)) {
                for c in 0..3 {
                    o[c] = over_white_8(p[c], p[3]);
                }
            }
        }
    }
}

/// Splits source index `i` (a pixel `l` units wide) over working pixels (`long` units wide):
/// `(first working pixel, its weight, weight of the next)`.
#[inline]
fn split(i: u64, l: u64, long: u64) -> (usize, u64, u64) {
    let (start, end) = (i * l, (i + 1) * l);
    let o = start / long;
    let boundary = (o + 1) * long;
    if end <= boundary {
        (o as usize, l, 0)
    } else {
        (o as usize, boundary - start, end - boundary)
    }
}

/// The exact area average of a `width × height` source read row by row through `row(y, out)`
/// (RGB8, 3 × width bytes), to a long side of at most `max_long` (see the module docs).
fn shrink(width: u32, height: u32, max_long: u32, mut row: impl FnMut(u32, &mut [u8])) -> Photo {
    let (w, h) = (width as usize, height as usize);
    let long = width.max(height);
    let mut line = vec![0u8; w * 3];
    if long <= max_long {
        let mut rgb = RgbImage::new(width, height);
        for (y, dst) in rgb.chunks_exact_mut(w * 3).enumerate() {
            row(y as u32, dst);
        }
        return Photo {
            rgb,
            scale: 1.0,
            original_width: width,
            original_height: height,
            exif_focal: None,
        };
    }
    let (l, long) = (u64::from(max_long), u64::from(long));
    // Working size: ceil(side · L / long), so the whole source is covered.
    let out_side = |s: u32| (u64::from(s) * l).div_ceil(long).max(1) as usize;
    let (ow, oh) = (out_side(width), out_side(height));
    // Coverage of working pixel k along a side of `s` source pixels, in units.
    let cover = |k: usize, s: u32| ((k as u64 + 1) * long).min(u64::from(s) * l) - k as u64 * long;
    let xs: Vec<(usize, u64, u64)> = (0..w as u64).map(|x| split(x, l, long)).collect();
    let mut hrow = vec![0u64; ow * 3];
    let (mut acc0, mut acc1) = (vec![0u64; ow * 3], vec![0u64; ow * 3]);
    let mut rgb = RgbImage::new(ow as u32, oh as u32);
    let finish = |oy: usize, acc: &[u64], rgb: &mut RgbImage| {
        let cy = cover(oy, height);
        if let Some(dst) = rgb.get_mut(oy * ow * 3..(oy + 1) * ow * 3) {
            for (ox, (d, a)) in dst.chunks_exact_mut(3).zip(acc.chunks_exact(3)).enumerate() {
                let c = cover(ox, width) * cy;
                for k in 0..3 {
                    d[k] = ((a[k] + c / 2) / c) as u8;
                }
            }
        }
    };
    let mut cur = 0usize;
    for y in 0..h {
        let (oy, wy0, wy1) = split(y as u64, l, long);
        while oy > cur {
            finish(cur, &acc0, &mut rgb);
            std::mem::swap(&mut acc0, &mut acc1);
            acc1.fill(0);
            cur += 1;
        }
        row(y as u32, &mut line);
        hrow.fill(0);
        for (&(ox, wx0, wx1), p) in xs.iter().zip(line.chunks_exact(3)) {
            for k in 0..3 {
                let v = u64::from(p[k]);
                hrow[ox * 3 + k] += wx0 * v;
                if wx1 > 0 {
                    hrow[ox * 3 + 3 + k] += wx1 * v;
                }
            }
        }
        for (a, &v) in acc0.iter_mut().zip(&hrow) {
            *a += wy0 * v;
        }
        if wy1 > 0 {
            for (a, &v) in acc1.iter_mut().zip(&hrow) {
                *a += wy1 * v;
            }
        }
    }
    finish(cur, &acc0, &mut rgb);
    if cur + 1 < oh {
        finish(cur + 1, &acc1, &mut rgb);
    }
    Photo {
        rgb,
        scale: l as f64 / long as f64,
        original_width: width,
        original_height: height,
        exif_focal: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    /// Reference area average computed another way: f64 overlaps of [x, x+1) with
    /// [i/scale, (i+1)/scale), clipped to the image.
    fn reference(src: &[u8], w: usize, h: usize, max_long: u32) -> (usize, usize, Vec<f64>) {
        let scale = f64::from(max_long) / w.max(h) as f64;
        let (ow, oh) = (
            (w as f64 * scale).ceil() as usize,
            (h as f64 * scale).ceil() as usize,
        );
        let overlap = |a0: f64, a1: f64, b0: f64, b1: f64| (a1.min(b1) - a0.max(b0)).max(0.0);
        let mut out = vec![0.0; ow * oh * 3];
        for oy in 0..oh {
            for ox in 0..ow {
                let (x0, x1) = (ox as f64 / scale, ((ox + 1) as f64 / scale).min(w as f64));
                let (y0, y1) = (oy as f64 / scale, ((oy + 1) as f64 / scale).min(h as f64));
                for c in 0..3 {
                    let mut s = 0.0;
                    for y in 0..h {
                        for x in 0..w {
                            s += overlap(x0, x1, x as f64, x as f64 + 1.0)
                                * overlap(y0, y1, y as f64, y as f64 + 1.0)
                                * f64::from(src[(y * w + x) * 3 + c]);
                        }
                    }
                    out[(oy * ow + ox) * 3 + c] = s / ((x1 - x0) * (y1 - y0));
                }
            }
        }
        (ow, oh, out)
    }

    /// A JPEG of `w × h` with the Exif block `exif` embedded by `image`'s encoder.
    fn jpeg_with_exif(w: u32, h: u32, exif: Vec<u8>) -> Vec<u8> {
        use image::ImageEncoder;
        let mut out = Vec::new();
        let mut encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90);
        encoder.set_exif_metadata(exif).expect("JPEG takes Exif");
        let pixels: Vec<u8> = (0..w * h * 3).map(|i| (i % 251) as u8).collect();
        encoder
            .write_image(&pixels, w, h, image::ExtendedColorType::Rgb8)
            .expect("encodes");
        out
    }

    #[test]
    fn a_jpeg_brings_its_exif_focal_length_through_rotation_and_downscaling() {
        use exif::{Tag, Value};
        let block = super::super::exif::tests::exif_block(&[
            (Tag::FocalLengthIn35mmFilm, Value::Short(vec![28])),
            (Tag::Orientation, Value::Short(vec![6])),
        ]);
        let photo = decode_image(&jpeg_with_exif(1200, 900, block), &DecodeLimits::default())
            .expect("decodes");
        // Orientation 6 turns the 1200 × 900 frame upright to 900 × 1200; the working copy is
        // 768 × 1024. The focal length is in original pixels: 28 mm · 1500 / 43.27.
        assert_eq!((photo.original_width, photo.original_height), (900, 1200));
        assert_eq!(photo.rgb.dimensions(), (768, 1024));
        let f = photo.exif_focal.expect("the focal length was read");
        assert!(
            (f.focal_px - 28.0 * 1500.0 / 36f64.hypot(24.0)).abs() < 1e-6,
            "{f:?}"
        );
        // Without Exif there is none.
        let mut plain = Vec::new();
        image::codecs::jpeg::JpegEncoder::new(&mut plain)
            .encode(
                &[128u8; 16 * 16 * 3],
                16,
                16,
                image::ExtendedColorType::Rgb8,
            )
            .expect("encodes");
        assert_eq!(
            decode_image(&plain, &DecodeLimits::default())
                .expect("decodes")
                .exif_focal,
            None
        );
    }

    #[test]
    fn integer_area_average_matches_a_floating_point_reference() {
        let mut rng = Pcg32::new(7, 1);
        for (w, h, l) in [
            (37usize, 23usize, 10u32),
            (23, 37, 7),
            (100, 3, 9),
            (64, 64, 16),
        ] {
            let src: Vec<u8> = (0..w * h * 3).map(|_| rng.below(256) as u8).collect();
            let p = shrink(w as u32, h as u32, l, |y, out| {
                out.copy_from_slice(&src[y as usize * w * 3..(y as usize + 1) * w * 3])
            });
            let (ow, oh, want) = reference(&src, w, h, l);
            assert_eq!(p.rgb.dimensions(), (ow as u32, oh as u32));
            assert_eq!(p.scale, f64::from(l) / w.max(h) as f64);
            for (got, want) in p.rgb.as_raw().iter().zip(&want) {
                assert!(
                    (f64::from(*got) - want).abs() <= 0.5 + 1e-9,
                    "{w}×{h}→{l}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn compositing_and_bit_depth_rounding_are_exact() {
        assert_eq!(over_white_8(0, 0), 255);
        assert_eq!(over_white_8(0, 255), 0);
        assert_eq!(
            over_white_8(100, 128),
            ((100 * 128 + 255 * 127 + 127) / 255) as u8
        );
        assert_eq!(to_8(65535), 255);
        assert_eq!(to_8(257 * 77), 77);
        assert_eq!(over_white_16(65535, 0), 255);
    }
}
