//! Natural-image statistics of HOG-of-edge-map cells: the mean μ and the stationary
//! autocovariance Γ(dx, dy) that LDA needs (B. Hariharan, J. Malik, D. Ramanan, "Discriminative
//! Decorrelation for Clustering and Classification", ECCV 2012, Sec. 3).
//!
//! Over every cell `x_c` (31 values) of every pyramid level of every training photograph (the edge
//! operator and HOG of [`super::photo_pyramid`]):
//! `μ = E[x_c]`, `Γ(d)[a][b] = E[x_c[a] · x_{c+d}[b]] − E[x_c[a]]·E[x_{c+d}[b]]` (means over the
//! pairs at that offset, close to μ) for cell offsets
//! `d = (dx, dy)`, `|dx|, |dy| ≤ max_offset`, averaged over every pair of cells that lie in the same
//! level at that offset. Stationarity gives `Γ(−d) = Γ(d)ᵀ`, so only the half-plane
//! `dy > 0 or (dy = 0 and dx ≥ 0)` is stored.
//!
//! **File format** (little-endian, `data/background.bin`, embedded with `include_bytes!`):
//! magic `b"FPBG"`, then u32 version (1), u32 dims (31), u32 max_offset, u32 sbin, u32
//! levels_per_octave, u32 photos, u64 cells, then μ as 31 f32, then Γ for each stored offset in
//! order (dy = 0..=D, dx = −D..=D, skipping dy = 0, dx < 0), each 31 × 31 f32 row-major
//! (`[a][b]`). [`BackgroundStats::from_bytes`] checks all of it.

use super::{SBIN, pyramid_params};
use crate::image::hog::{HOG_DIMS, HogPyramid};

/// The statistics the library ships: `finepose train background` over
/// tests/data/fetched/photos/train (22 photographs from Debian's opencv-doc).
pub static EMBEDDED: &[u8] = include_bytes!("../../data/background.bin");

const MAGIC: &[u8; 4] = b"FPBG";
const VERSION: u32 = 1;
const HEADER: usize = 4 + 6 * 4 + 8;

/// Largest cell offset stored by default: templates up to `(D + 1) × (D + 1)` cells. Default: 4.
pub const DEFAULT_MAX_OFFSET: u32 = 4;

/// Why background statistics could not be read or computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackgroundError {
    /// The file does not start with the format's magic bytes.
    #[error("this is not a finepose background-statistics file (it does not start with FPBG)")]
    BadMagic,
    /// The header disagrees with what this build expects.
    #[error("the background-statistics file has {what} {found}, but this build expects {expected}")]
    Unsupported {
        /// Which header field.
        what: &'static str,
        /// Its value in the file.
        found: u64,
        /// The value expected.
        expected: u64,
    },
    /// The file is shorter or longer than its header says.
    #[error(
        "the background-statistics file is {found} bytes long, but its header calls for {expected}"
    )]
    BadLength {
        /// Bytes present.
        found: usize,
        /// Bytes expected.
        expected: usize,
    },
    /// A value is NaN or infinite, or a variance is not positive.
    #[error("the background-statistics file holds an invalid value ({0})")]
    BadValue(&'static str),
    /// No cells were seen.
    #[error("no HOG cells to average: the photographs are too small or there are none")]
    NoCells,
    /// A template larger than the stored offsets allow.
    #[error(
        "a template of {w}×{h} cells needs offsets up to {need}, but the statistics stop at {have}"
    )]
    TemplateTooLarge {
        /// Template width in cells.
        w: u32,
        /// Template height in cells.
        h: u32,
        /// Largest offset needed.
        need: u32,
        /// Largest offset stored.
        have: u32,
    },
}

/// μ and Γ of HOG cells (module docs). Valid by construction: every value finite, variances positive.
#[derive(Debug, Clone, PartialEq)]
pub struct BackgroundStats {
    /// Largest |dx| and |dy| stored.
    pub max_offset: u32,
    /// HOG cell side the statistics were computed with, pixels.
    pub sbin: u32,
    /// Pyramid levels per octave.
    pub levels_per_octave: u32,
    /// Photographs averaged.
    pub photos: u32,
    /// Cells averaged.
    pub cells: u64,
    /// Mean cell, 31 values.
    pub mean: Vec<f32>,
    /// Γ per stored offset (module docs), 961 values each, in file order.
    gamma: Vec<f32>,
}

/// Index of a stored offset (half-plane), or `None` if outside `max_offset`.
fn offset_index(dx: i32, dy: i32, d: i32) -> Option<usize> {
    if dx.abs() > d || dy < 0 || dy > d || (dy == 0 && dx < 0) {
        return None;
    }
    let w = (2 * d + 1) as usize;
    Some(if dy == 0 {
        dx as usize
    } else {
        (d as usize + 1) + (dy as usize - 1) * w + (dx + d) as usize
    })
}

fn stored_offsets(d: u32) -> usize {
    let w = 2 * d as usize + 1;
    d as usize + 1 + d as usize * w
}

impl BackgroundStats {
    /// The statistics the library embeds ([`EMBEDDED`]).
    pub fn embedded() -> Result<Self, BackgroundError> {
        Self::from_bytes(EMBEDDED)
    }

    /// `E[x_c[a] x_{c+d}[b]] − μ[a]μ[b]` for `d = (dx, dy)`, any sign; `None` beyond `max_offset`.
    pub fn gamma(&self, dx: i32, dy: i32, a: usize, b: usize) -> Option<f32> {
        let d = self.max_offset as i32;
        if a >= HOG_DIMS || b >= HOG_DIMS {
            return None;
        }
        // Γ(−d)[a][b] = Γ(d)[b][a].
        let (i, a, b) = match offset_index(dx, dy, d) {
            Some(i) => (i, a, b),
            None => (offset_index(-dx, -dy, d)?, b, a),
        };
        self.gamma
            .get(i * HOG_DIMS * HOG_DIMS + a * HOG_DIMS + b)
            .copied()
    }

    /// The 31 × 31 block Γ(dx, dy) row-major, any sign of the offset.
    pub fn gamma_block(&self, dx: i32, dy: i32) -> Option<[[f32; HOG_DIMS]; HOG_DIMS]> {
        let mut out = [[0.0; HOG_DIMS]; HOG_DIMS];
        for (a, row) in out.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = self.gamma(dx, dy, a, b)?;
            }
        }
        Some(out)
    }

    /// Serialises to the file format (module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER + 4 * (self.mean.len() + self.gamma.len()));
        out.extend_from_slice(MAGIC);
        for v in [
            VERSION,
            HOG_DIMS as u32,
            self.max_offset,
            self.sbin,
            self.levels_per_octave,
            self.photos,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.cells.to_le_bytes());
        for v in self.mean.iter().chain(&self.gamma) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Reads and validates the file format (module docs).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BackgroundError> {
        if bytes.len() < HEADER {
            return Err(BackgroundError::BadLength {
                found: bytes.len(),
                expected: HEADER,
            });
        }
        if &bytes[0..4] != MAGIC {
            return Err(BackgroundError::BadMagic);
        }
        let u = |i: usize| {
            u32::from_le_bytes([
                bytes[4 + 4 * i],
                bytes[5 + 4 * i],
                bytes[6 + 4 * i],
                bytes[7 + 4 * i],
            ])
        };
        let (version, dims, max_offset, sbin, lpo, photos) = (u(0), u(1), u(2), u(3), u(4), u(5));
        let mut c = [0u8; 8];
        c.copy_from_slice(&bytes[28..36]);
        let cells = u64::from_le_bytes(c);
        for (what, found, expected) in [
            ("version", version, VERSION),
            ("cell dimension", dims, HOG_DIMS as u32),
            ("cell size", sbin, SBIN),
        ] {
            if found != expected {
                return Err(BackgroundError::Unsupported {
                    what,
                    found: found as u64,
                    expected: expected as u64,
                });
            }
        }
        if max_offset > 16 {
            return Err(BackgroundError::Unsupported {
                what: "largest offset",
                found: max_offset as u64,
                expected: 16,
            });
        }
        let n = HOG_DIMS + stored_offsets(max_offset) * HOG_DIMS * HOG_DIMS;
        let expected = HEADER + 4 * n;
        if bytes.len() != expected {
            return Err(BackgroundError::BadLength {
                found: bytes.len(),
                expected,
            });
        }
        let values: Vec<f32> = bytes[HEADER..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(BackgroundError::BadValue("NaN or infinity"));
        }
        let (mean, gamma) = (values[..HOG_DIMS].to_vec(), values[HOG_DIMS..].to_vec());
        if (0..HOG_DIMS).any(|a| gamma[a * HOG_DIMS + a] <= 0.0) {
            return Err(BackgroundError::BadValue("a variance that is not positive"));
        }
        if cells == 0 {
            return Err(BackgroundError::NoCells);
        }
        Ok(Self {
            max_offset,
            sbin,
            levels_per_octave: lpo,
            photos,
            cells,
            mean,
            gamma,
        })
    }

    /// Statistics over the pyramids of some photographs (each from [`super::photo_pyramid`]).
    pub fn from_pyramids(
        pyramids: &[HogPyramid],
        max_offset: u32,
    ) -> Result<Self, BackgroundError> {
        let mut acc = Accumulator::new(max_offset);
        for p in pyramids {
            acc.add(p);
        }
        acc.finish()
    }
}

/// Running sums for [`BackgroundStats`], one photograph at a time (so training holds one pyramid).
#[derive(Debug, Clone)]
pub struct Accumulator {
    max_offset: u32,
    photos: u32,
    cells: u64,
    sum: Vec<f64>,
    /// Per stored offset: Σ x_c[a]·x_{c+d}[b], Σ x_c[a], Σ x_{c+d}[b] and the pair count.
    cross: Vec<f64>,
    first: Vec<f64>,
    second: Vec<f64>,
    pairs: Vec<u64>,
}

impl Accumulator {
    /// Empty sums for offsets up to `max_offset` (clamped to 16).
    pub fn new(max_offset: u32) -> Self {
        let max_offset = max_offset.min(16);
        let k = stored_offsets(max_offset);
        Self {
            max_offset,
            photos: 0,
            cells: 0,
            sum: vec![0.0; HOG_DIMS],
            cross: vec![0.0; k * HOG_DIMS * HOG_DIMS],
            first: vec![0.0; k * HOG_DIMS],
            second: vec![0.0; k * HOG_DIMS],
            pairs: vec![0; k],
        }
    }

    /// Adds every level of one photograph's pyramid.
    pub fn add(&mut self, pyramid: &HogPyramid) {
        let d = self.max_offset as i32;
        self.photos += 1;
        for level in &pyramid.levels {
            let m = &level.map;
            let (w, h) = (m.cells_x as i32, m.cells_y as i32);
            let cell = |x: i32, y: i32| {
                &m.data[((y * w + x) as usize) * HOG_DIMS..((y * w + x) as usize + 1) * HOG_DIMS]
            };
            for y in 0..h {
                for x in 0..w {
                    let c = cell(x, y);
                    self.cells += 1;
                    for (s, &v) in self.sum.iter_mut().zip(c) {
                        *s += v as f64;
                    }
                }
            }
            for dy in 0..=d {
                for dx in -d..=d {
                    let Some(k) = offset_index(dx, dy, d) else {
                        continue;
                    };
                    let cross =
                        &mut self.cross[k * HOG_DIMS * HOG_DIMS..(k + 1) * HOG_DIMS * HOG_DIMS];
                    let mut local = [0.0f32; HOG_DIMS * HOG_DIMS];
                    let mut n = 0u64;
                    for y in 0..h - dy {
                        // f32 sums within one row of pairs, flushed to f64 per row.
                        for x in (-dx).max(0)..(w - dx).min(w) {
                            let (p, q) = (cell(x, y), cell(x + dx, y + dy));
                            for a in 0..HOG_DIMS {
                                let pa = p[a];
                                if pa == 0.0 {
                                    continue;
                                }
                                let row = &mut local[a * HOG_DIMS..(a + 1) * HOG_DIMS];
                                for (r, &qb) in row.iter_mut().zip(q) {
                                    *r += pa * qb;
                                }
                            }
                            for a in 0..HOG_DIMS {
                                self.first[k * HOG_DIMS + a] += p[a] as f64;
                                self.second[k * HOG_DIMS + a] += q[a] as f64;
                            }
                            n += 1;
                        }
                        for (c, l) in cross.iter_mut().zip(local.iter_mut()) {
                            *c += *l as f64;
                            *l = 0.0;
                        }
                    }
                    self.pairs[k] += n;
                }
            }
        }
    }

    /// The statistics: `Γ(d) = E[x_c x_{c+d}ᵀ] − E[x_c] E[x_{c+d}]ᵀ` over the pairs at offset d (the
    /// pair-wise means rather than the global μ, so that the estimate of Γ(0) is a true covariance).
    pub fn finish(self) -> Result<BackgroundStats, BackgroundError> {
        if self.cells == 0 || self.pairs.contains(&0) {
            return Err(BackgroundError::NoCells);
        }
        let mean: Vec<f32> = self
            .sum
            .iter()
            .map(|s| (s / self.cells as f64) as f32)
            .collect();
        let mut gamma = vec![0.0f32; self.cross.len()];
        for (k, &n) in self.pairs.iter().enumerate() {
            let n = n as f64;
            for a in 0..HOG_DIMS {
                for b in 0..HOG_DIMS {
                    let i = k * HOG_DIMS * HOG_DIMS + a * HOG_DIMS + b;
                    let (ea, eb) = (
                        self.first[k * HOG_DIMS + a] / n,
                        self.second[k * HOG_DIMS + b] / n,
                    );
                    gamma[i] = (self.cross[i] / n - ea * eb) as f32;
                }
            }
        }
        let p = pyramid_params();
        let stats = BackgroundStats {
            max_offset: self.max_offset,
            sbin: p.sbin,
            levels_per_octave: p.levels_per_octave,
            photos: self.photos,
            cells: self.cells,
            mean,
            gamma,
        };
        // Round-trip through the validator so a degenerate set of photos is caught here.
        BackgroundStats::from_bytes(&stats.to_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::hog::{HogLevel, HogMap};

    fn random_pyramid(seed: u64, w: u32, h: u32) -> HogPyramid {
        let mut rng = crate::rng::Pcg32::new(seed, 2);
        let data = (0..w * h * 31)
            .map(|_| rng.uniform(0.0, 0.4) as f32)
            .collect();
        HogPyramid {
            levels: vec![HogLevel {
                scale: 1.0,
                size: (w * 8, h * 8),
                map: HogMap {
                    cells_x: w,
                    cells_y: h,
                    sbin: 8,
                    data,
                },
            }],
        }
    }

    #[test]
    fn gamma_matches_a_direct_covariance_and_its_transpose_rule() {
        let p = random_pyramid(1, 12, 9);
        let s = BackgroundStats::from_pyramids(std::slice::from_ref(&p), 2).unwrap();
        let m = &p.levels[0].map;
        let at = |x: i32, y: i32, a: usize| m.data[((y * 12 + x) as usize) * 31 + a] as f64;
        // Direct: pairs (c, c + d) for d = (−1, 2), dims a = 3, b = 17.
        let (dx, dy, a, b) = (-1i32, 2i32, 3usize, 17usize);
        let mut v = Vec::new();
        for y in 0..9 - dy {
            for x in 1..12 {
                v.push((at(x, y, a), at(x + dx, y + dy, b)));
            }
        }
        let n = v.len() as f64;
        let (ma, mb) = (
            v.iter().map(|p| p.0).sum::<f64>() / n,
            v.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let cov = v.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum::<f64>() / n;
        assert!((s.gamma(dx, dy, a, b).unwrap() as f64 - cov).abs() < 1e-6);
        assert_eq!(s.gamma(dx, dy, a, b), s.gamma(-dx, -dy, b, a));
        assert!(s.gamma(3, 0, 0, 0).is_none());
        let bytes = s.to_bytes();
        assert_eq!(BackgroundStats::from_bytes(&bytes).unwrap(), s);
    }

    #[test]
    fn loader_rejects_corrupt_files() {
        let s = BackgroundStats::from_pyramids(&[random_pyramid(2, 8, 8)], 1).unwrap();
        let good = s.to_bytes();
        assert_eq!(
            BackgroundStats::from_bytes(&good[..good.len() - 1]),
            Err(BackgroundError::BadLength {
                found: good.len() - 1,
                expected: good.len()
            })
        );
        let mut bad = good.clone();
        bad[0] = b'X';
        assert_eq!(
            BackgroundStats::from_bytes(&bad),
            Err(BackgroundError::BadMagic)
        );
        let mut nan = good.clone();
        let i = good.len() - 4;
        nan[i..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(
            BackgroundStats::from_bytes(&nan),
            Err(BackgroundError::BadValue(_))
        ));
        let mut v = good;
        v[8] = 30; // dims
        assert!(matches!(
            BackgroundStats::from_bytes(&v),
            Err(BackgroundError::Unsupported { .. })
        ));
        assert!(BackgroundStats::from_bytes(&[]).is_err());
    }

    #[test]
    fn embedded_statistics_load() {
        let s = BackgroundStats::embedded().unwrap();
        assert_eq!(s.max_offset, DEFAULT_MAX_OFFSET);
        assert!(s.photos >= 20 && s.cells > 10_000);
        // Neighbouring cells of edge-map HOG are positively correlated (shared blocks, long edges).
        assert!(s.gamma(1, 0, 18, 18).unwrap() > 0.0);
    }
}
