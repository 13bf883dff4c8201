//! The native command-line tool: `finepose <command> ...` (see `finepose --help`). Native only: on
//! wasm32 (where `wasm-pack test` builds every target) it is an empty program; every item below is
//! gated with `#[cfg(not(target_arch = "wasm32"))]` for that reason.

#[cfg(not(target_arch = "wasm32"))]
mod detect;
#[cfg(not(target_arch = "wasm32"))]
mod eval;
#[cfg(not(target_arch = "wasm32"))]
mod fig6;
#[cfg(not(target_arch = "wasm32"))]
mod inspect;
#[cfg(not(target_arch = "wasm32"))]
mod models;
#[cfg(not(target_arch = "wasm32"))]
mod outline;
#[cfg(not(target_arch = "wasm32"))]
mod overlay;
#[cfg(not(target_arch = "wasm32"))]
mod scenes;
#[cfg(not(target_arch = "wasm32"))]
mod train;
#[cfg(not(target_arch = "wasm32"))]
mod train_svm;

#[cfg(not(target_arch = "wasm32"))]
use clap::{Parser, Subcommand};
#[cfg(not(target_arch = "wasm32"))]
use std::path::{Path, PathBuf};
#[cfg(not(target_arch = "wasm32"))]
use std::process::ExitCode;

#[cfg(not(target_arch = "wasm32"))]
#[derive(Parser)]
#[command(
    name = "finepose",
    version,
    about = "Fine pose estimation of objects with exact 3D models"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[cfg(not(target_arch = "wasm32"))]
#[derive(Subcommand)]
enum Command {
    /// Find a model in a photo (or a folder of photos): the whole pipeline, detections as JSON.
    Detect(detect::DetectArgs),
    /// Evaluate detections against ground truth: Eq. 9, pose AP, box AP, per model.
    Eval(eval::EvalArgs),
    /// Reproduce the paper's Fig. 6 (correct correspondences vs detections per point) on scenes.
    Fig6(fig6::Fig6Args),
    /// Load a glTF model and print its triangle, vertex and part counts, bounds and notes.
    Inspect {
        /// The model (.glb, or .gltf with embedded or neighbouring buffers).
        #[arg(long)]
        model: PathBuf,
    },
    /// Write every catalog model as DIR/<name>.glb, plus DIR/catalog.json.
    Models {
        /// The output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the visible outline of a model at a look-at pose, as JSON (what the page draws).
    Outline(outline::OutlineArgs),
    /// Draw ground-truth and detected outlines over an image.
    Overlay(overlay::OverlayArgs),
    /// Generate synthetic scenes with ground truth over background photographs.
    Scenes(scenes::ScenesArgs),
    /// Train what the library ships (background statistics, SVM weights).
    Train {
        #[command(subcommand)]
        what: train::TrainWhat,
    },
    /// Print the library version.
    Version,
}

/// A progress line on stderr: rewritten in place (`\r`) on a terminal, one line each otherwise, so
/// that a log file gets readable lines instead of carriage returns.
pub fn progress(line: std::fmt::Arguments) {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        eprint!("\r{line}   ");
    } else {
        eprintln!("{line}");
    }
}

/// Ends a run of [`progress`] lines (the newline a terminal's rewritten line still needs).
pub fn progress_done() {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        eprintln!();
    }
}

/// Loads a .glb or .gltf file; external buffers are read from files next to it.
#[cfg(not(target_arch = "wasm32"))]
pub fn load_mesh(path: &Path) -> Result<finepose::Mesh, String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("cannot read the model {}: {e}", path.display()))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let external = move |uri: &str| -> Option<Vec<u8>> {
        // Only plain relative file names next to the model; never absolute paths or parent folders.
        let rel = Path::new(uri);
        if rel.is_absolute()
            || rel
                .components()
                .any(|c| matches!(c, std::path::Component::ParentDir))
        {
            return None;
        }
        std::fs::read(dir.join(rel)).ok()
    };
    finepose::model::gltf::load_model(&bytes, &external)
        .map(|m| {
            for note in &m.notes {
                eprintln!("finepose: note: {}: {note}", path.display());
            }
            m.mesh
        })
        .map_err(|e| format!("cannot load the model {}: {e}", path.display()))
}

/// Reads a photo through the pipeline's decoder ([`finepose::image::decode::decode_image`]: the Exif
/// orientation applied, the pixel and memory limits checked) at its full upright size, the pixels
/// that poses and ground truth are stated in (not downscaled to the working size).
#[cfg(not(target_arch = "wasm32"))]
pub fn read_photo(path: &Path) -> Result<image::RgbImage, String> {
    use finepose::image::decode::{DecodeLimits, decode_image};
    let bytes = std::fs::read(path)
        .map_err(|e| format!("cannot read the image {}: {e}", path.display()))?;
    let limits = DecodeLimits {
        max_long_side: u32::MAX,
        ..DecodeLimits::default()
    };
    decode_image(&bytes, &limits)
        .map(|p| p.rgb)
        .map_err(|e| format!("cannot read the image {}: {e}", path.display()))
}

#[cfg(not(target_arch = "wasm32"))]
fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), String> = match cli.command {
        Command::Detect(args) => detect::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Fig6(args) => fig6::run(args),
        Command::Inspect { model } => inspect::run(&model),
        Command::Models { out } => models::run(&out),
        Command::Outline(args) => outline::run(args),
        Command::Overlay(args) => overlay::run(args),
        Command::Scenes(args) => scenes::run(args),
        Command::Train { what } => train::run(what),
        Command::Version => {
            println!("finepose {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("finepose: {message}");
            ExitCode::FAILURE
        }
    }
}

/// On wasm32 the CLI does not exist (the page and the Node entry point use the wasm facade).
#[cfg(target_arch = "wasm32")]
fn main() {}
