//! Reading an evaluation set from folders (native only: the library has no filesystem in wasm).
//!
//! - Ground truth: `GT/gt/*.json` when `GT/gt/` exists, else `GT/*.json`, in file-name order (the
//!   order that breaks score ties in [`super::ap`]).
//! - Detections: `DET/<image stem>.json` for each ground truth's `image` (`0001.png` →
//!   `0001.json`). A missing file means no detections; a malformed one is an error naming it.
//! - Models: `MODELS/<model>` loaded by the caller's loader; a symmetry sidecar
//!   `MODELS/<model stem>.symmetry.json` overrides detection from the mesh.

use super::contract::{Detections, EvalError, read_detections, read_ground_truth};
use super::symmetry::read_symmetry_sidecar;
use super::{EvalImage, EvalModel};
use crate::model::mesh::Mesh;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn io(path: &Path, e: std::io::Error) -> EvalError {
    EvalError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The ground-truth files of `gt_dir` (see the module docs), sorted by file name.
pub fn ground_truth_files(gt_dir: &Path) -> Result<Vec<PathBuf>, EvalError> {
    let dir = if gt_dir.join("gt").is_dir() {
        gt_dir.join("gt")
    } else {
        gt_dir.to_path_buf()
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| io(&dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(EvalError::NoGroundTruth(gt_dir.display().to_string()));
    }
    Ok(files)
}

/// Every image of the set with its detections.
pub fn read_dataset(gt_dir: &Path, det_dir: &Path) -> Result<Vec<EvalImage>, EvalError> {
    let mut images = Vec::new();
    for path in ground_truth_files(gt_dir)? {
        let bytes = std::fs::read(&path).map_err(|e| io(&path, e))?;
        let truth = read_ground_truth(&bytes, &path.display().to_string())?;
        let stem = Path::new(&truth.image)
            .file_stem()
            .map(|s| s.to_os_string())
            .or_else(|| path.file_stem().map(|s| s.to_os_string()))
            .unwrap_or_default();
        let det_path = det_dir.join(stem).with_extension("json");
        let detections = match std::fs::read(&det_path) {
            Ok(bytes) => read_detections(&bytes, &det_path.display().to_string())?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Detections::default(),
            Err(e) => return Err(io(&det_path, e)),
        };
        images.push(EvalImage { truth, detections });
    }
    Ok(images)
}

/// The models named in the ground truth of `images`, loaded from `models_dir` by `load`, with
/// their sidecar symmetry when there is one.
pub fn read_models(
    images: &[EvalImage],
    models_dir: &Path,
    load: &dyn Fn(&Path) -> Result<Mesh, String>,
) -> Result<BTreeMap<String, EvalModel>, EvalError> {
    let mut out = BTreeMap::new();
    for im in images {
        for o in &im.truth.objects {
            if out.contains_key(&o.model) {
                continue;
            }
            let path = models_dir.join(&o.model);
            let mesh = load(&path).map_err(|message| EvalError::Model {
                model: o.model.clone(),
                message,
            })?;
            let stem = Path::new(&o.model)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let sidecar = models_dir.join(format!("{stem}.symmetry.json"));
            let declared = match std::fs::read(&sidecar) {
                Ok(bytes) => Some(read_symmetry_sidecar(
                    &bytes,
                    &sidecar.display().to_string(),
                )?),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
                Err(e) => return Err(io(&sidecar, e)),
            };
            out.insert(o.model.clone(), EvalModel::from_mesh(&mesh, declared));
        }
    }
    Ok(out)
}
