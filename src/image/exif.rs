//! The camera's focal length from a photo's Exif block, in pixels.
//!
//! Most photographs from phones and cameras carry it, and a known focal length is worth much more to
//! the search than any estimate: with f unknown the focal length and the object's depth trade off
//! (a far object looks almost the same through a longer lens from further away), so on the
//! validation scenes the pose AP with f unknown is about half the AP with f given.
//!
//! Two Exif routes, the first that is present and sane wins:
//! 1. **`FocalLengthIn35mmFilm`** (tag 0xA405, millimetres): the focal length a 36 × 24 mm frame
//!    would need for the same field of view, defined through the diagonal (the crop factor), so
//!    `f_px = f₃₅ · √(W² + H²) / √(36² + 24²)` for a W × H photo. Phones write this one.
//! 2. **`FocalLength`** (0x920A, mm) with **`FocalPlaneXResolution`** (0xA20E, pixels per unit of
//!    `FocalPlaneResolutionUnit`, 0xA210: 2 = inch, 3 = cm, 4 = mm): pixels per millimetre on the
//!    sensor, for an image `PixelXDimension` (0xA002) wide; a photo stored at another width (resized
//!    after capture) is scaled by the ratio. Cameras write this one.
//!
//! A focal length outside 0.2–20 times the photo's long side (a 160°–3° field of view) is taken as a
//! broken tag and ignored. Parsing is `kamadak-exif` (pure Rust, no I/O, bounded by the block it is
//! given); a malformed block yields `None`, never an error the user must handle: Exif only helps.

use exif::{In, Tag, Value};

/// Which Exif tags gave the focal length.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ExifFocalSource {
    /// `FocalLengthIn35mmFilm`, millimetres.
    Equivalent35mm {
        /// The tag's value, mm.
        mm: f64,
    },
    /// `FocalLength` on the sensor and `FocalPlaneXResolution`.
    FocalPlane {
        /// The focal length, mm.
        mm: f64,
        /// Sensor pixels per millimetre (of the photo as stored).
        px_per_mm: f64,
    },
}

/// A focal length read from Exif.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ExifFocal {
    /// The focal length in pixels of the photo as decoded (upright, original size).
    pub focal_px: f64,
    /// Where it came from.
    pub source: ExifFocalSource,
}

impl ExifFocal {
    /// A short sentence for logs and the page, e.g. "26 mm (35 mm equivalent) in Exif".
    pub fn describe(&self) -> String {
        match self.source {
            ExifFocalSource::Equivalent35mm { mm } => format!(
                "{mm:.0} mm (35 mm equivalent) in Exif → {:.0} px",
                self.focal_px
            ),
            ExifFocalSource::FocalPlane { mm, px_per_mm } => format!(
                "{mm:.1} mm at {px_per_mm:.0} px/mm on the sensor in Exif → {:.0} px",
                self.focal_px
            ),
        }
    }
}

/// The focal length stated by a raw Exif block (a TIFF structure, as `image`'s decoders return it)
/// for a photo stored `stored_width × stored_height` pixels (before any orientation is applied;
/// the focal length in pixels does not change with a rotation). `None` when absent or insane.
pub fn focal_from_exif(tiff: &[u8], stored_width: u32, stored_height: u32) -> Option<ExifFocal> {
    let exif = exif::Reader::new().read_raw(tiff.to_vec()).ok()?;
    let (w, h) = (f64::from(stored_width), f64::from(stored_height));
    let long = w.max(h);
    let sane = |f: f64| f.is_finite() && f >= 0.2 * long && f <= 20.0 * long;
    let number = |tag: Tag| -> Option<f64> {
        let field = exif.get_field(tag, In::PRIMARY)?;
        match &field.value {
            Value::Rational(v) => v.first().filter(|r| r.denom != 0).map(|r| r.to_f64()),
            Value::SRational(v) => v.first().filter(|r| r.denom != 0).map(|r| r.to_f64()),
            v => v.get_uint(0).map(f64::from),
        }
    };
    if let Some(mm) = number(Tag::FocalLengthIn35mmFilm).filter(|&mm| mm > 0.0) {
        // √ is correctly rounded everywhere (hypot is the platform's: native and wasm could differ).
        let f = mm * (w * w + h * h).sqrt() / (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
        if sane(f) {
            return Some(ExifFocal {
                focal_px: f,
                source: ExifFocalSource::Equivalent35mm { mm },
            });
        }
    }
    let mm = number(Tag::FocalLength).filter(|&mm| mm > 0.0)?;
    let resolution = number(Tag::FocalPlaneXResolution).filter(|&r| r > 0.0)?;
    let unit_mm = match number(Tag::FocalPlaneResolutionUnit)
        .map(|u| u as u32)
        .unwrap_or(2)
    {
        2 => 25.4,
        3 => 10.0,
        4 => 1.0,
        _ => return None,
    };
    let mut px_per_mm = resolution / unit_mm;
    if let Some(sensor_width) = number(Tag::PixelXDimension).filter(|&x| x > 0.0) {
        px_per_mm *= w / sensor_width;
    }
    let f = mm * px_per_mm;
    sane(f).then_some(ExifFocal {
        focal_px: f,
        source: ExifFocalSource::FocalPlane { mm, px_per_mm },
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use exif::experimental::Writer;
    use exif::{Field, Rational};

    /// A raw Exif block (little-endian TIFF) holding the given fields.
    pub(crate) fn exif_block(fields: &[(Tag, Value)]) -> Vec<u8> {
        let fields: Vec<Field> = fields
            .iter()
            .map(|(tag, value)| Field {
                tag: *tag,
                ifd_num: In::PRIMARY,
                value: value.clone(),
            })
            .collect();
        let mut writer = Writer::new();
        for f in &fields {
            writer.push_field(f);
        }
        let mut out = std::io::Cursor::new(Vec::new());
        writer
            .write(&mut out, true)
            .expect("the Exif writer accepts these fields");
        out.into_inner()
    }

    #[test]
    fn equivalent_35mm_goes_through_the_diagonal() {
        let block = exif_block(&[(Tag::FocalLengthIn35mmFilm, Value::Short(vec![26]))]);
        let f = focal_from_exif(&block, 4032, 3024).expect("a focal length");
        // 26 mm on a 43.27 mm diagonal; the photo's diagonal is 5040 px.
        assert!(
            (f.focal_px - 26.0 * 5040.0 / 43.266_615).abs() < 0.05,
            "{f:?}"
        );
        assert_eq!(f.source, ExifFocalSource::Equivalent35mm { mm: 26.0 });
        // A 3:2 photo: the diagonal ratio equals the width ratio, f = 50 mm ↔ W · 50 / 36.
        let block = exif_block(&[(Tag::FocalLengthIn35mmFilm, Value::Short(vec![50]))]);
        let f = focal_from_exif(&block, 6000, 4000).expect("a focal length");
        assert!((f.focal_px - 6000.0 * 50.0 / 36.0).abs() < 1e-6, "{f:?}");
    }

    #[test]
    fn focal_plane_resolution_scales_with_a_resized_photo() {
        let r = |n: u32, d: u32| Value::Rational(vec![Rational { num: n, denom: d }]);
        // 4.3 mm lens, 6000 px over a 6.0 mm wide sensor (1000 px/mm, unit mm), photo stored at
        // half the sensor width: 4.3 · 1000 · 0.5 = 2150 px.
        let block = exif_block(&[
            (Tag::FocalLength, r(43, 10)),
            (Tag::FocalPlaneXResolution, r(1000, 1)),
            (Tag::FocalPlaneResolutionUnit, Value::Short(vec![4])),
            (Tag::PixelXDimension, Value::Long(vec![6000])),
        ]);
        let f = focal_from_exif(&block, 3000, 2000).expect("a focal length");
        assert!((f.focal_px - 2150.0).abs() < 1e-6, "{f:?}");
        // Inches (the default unit): 25400 px per inch is 1000 px/mm.
        let block = exif_block(&[
            (Tag::FocalLength, r(43, 10)),
            (Tag::FocalPlaneXResolution, r(25400, 1)),
        ]);
        let f = focal_from_exif(&block, 6000, 4000).expect("a focal length");
        assert!((f.focal_px - 4300.0).abs() < 1e-6, "{f:?}");
    }

    #[test]
    fn absent_broken_or_insane_tags_give_none() {
        assert_eq!(focal_from_exif(&[], 640, 480), None);
        assert_eq!(
            focal_from_exif(b"II*\0\xff\xff\xff\xff garbage", 640, 480),
            None
        );
        let block = exif_block(&[(Tag::Orientation, Value::Short(vec![6]))]);
        assert_eq!(focal_from_exif(&block, 640, 480), None, "no focal tag");
        // A 35 mm equivalent of 2000 mm on a 640 px photo is a 1° field of view: a broken tag.
        let block = exif_block(&[(Tag::FocalLengthIn35mmFilm, Value::Short(vec![2000]))]);
        assert_eq!(focal_from_exif(&block, 640, 480), None);
        // A zero denominator.
        let block = exif_block(&[
            (
                Tag::FocalLength,
                Value::Rational(vec![Rational { num: 4, denom: 0 }]),
            ),
            (
                Tag::FocalPlaneXResolution,
                Value::Rational(vec![Rational {
                    num: 1000,
                    denom: 1,
                }]),
            ),
        ]);
        assert_eq!(focal_from_exif(&block, 640, 480), None);
        // Truncations of a good block never panic.
        let good = exif_block(&[(Tag::FocalLengthIn35mmFilm, Value::Short(vec![26]))]);
        for n in 0..good.len() {
            let _ = focal_from_exif(&good[..n], 640, 480);
        }
    }
}
