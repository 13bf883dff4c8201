//! `finepose train background`: natural-image statistics for the LDA detectors
//! (see `finepose::detect::background`).

use finepose::detect::background::{Accumulator, DEFAULT_MAX_OFFSET};
use std::path::PathBuf;

/// What `finepose train` can train.
#[derive(clap::Subcommand)]
pub enum TrainWhat {
    /// μ and the autocovariance Γ of HOG-of-edge-map cells over photographs (TRAINING photos only).
    Background {
        /// Folder of photographs (JPEG/PNG), e.g. tests/data/fetched/photos/train.
        #[arg(long)]
        photos: PathBuf,
        /// Output file (the library embeds data/background.bin).
        #[arg(long)]
        out: PathBuf,
        /// Largest cell offset stored (templates up to (D+1)×(D+1) cells).
        #[arg(long, default_value_t = DEFAULT_MAX_OFFSET)]
        max_offset: u32,
    },
    /// The weights of the global score (Eq. 1) from TRAINING scenes; see `train_svm.rs`.
    Svm(crate::train_svm::SvmArgs),
}

/// Runs `finepose train ...`.
pub fn run(what: TrainWhat) -> Result<(), String> {
    match what {
        TrainWhat::Svm(a) => crate::train_svm::run_svm(a),
        TrainWhat::Background {
            photos,
            out,
            max_offset,
        } => {
            let t0 = std::time::Instant::now();
            let images = crate::scenes::read_photos(&photos)?;
            let mut acc = Accumulator::new(max_offset);
            for (i, rgb) in images.iter().enumerate() {
                let gray = finepose::image::gray::rgb_to_gray(rgb).map_err(|e| e.to_string())?;
                let p = finepose::detect::photo_pyramid(&gray).map_err(|e| e.to_string())?;
                acc.add(&p);
                crate::progress(format_args!(
                    "background: {}/{} photos",
                    i + 1,
                    images.len()
                ));
            }
            crate::progress_done();
            let stats = acc.finish().map_err(|e| e.to_string())?;
            let bytes = stats.to_bytes();
            std::fs::write(&out, &bytes)
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            eprintln!(
                "background: {} photos, {} cells, {} bytes written to {} in {:.1} s",
                stats.photos,
                stats.cells,
                bytes.len(),
                out.display(),
                t0.elapsed().as_secs_f64()
            );
            Ok(())
        }
    }
}
