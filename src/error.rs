//! The crate error: one variant per stage's typed error.

use crate::geometry::camera::CameraError;
use crate::image::decode::ImageLoadError;
use crate::image::gray::FeatureError;
use crate::model::gltf::GltfError;
use crate::model::mesh::MeshError;

/// Any error the library returns. Each message is a sentence a person understands.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A camera or pose was invalid.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// A mesh was invalid.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A glTF model could not be loaded.
    #[error(transparent)]
    Gltf(#[from] GltfError),
    /// An image could not be decoded.
    #[error(transparent)]
    Image(#[from] ImageLoadError),
    /// An image feature could not be computed.
    #[error(transparent)]
    Feature(#[from] FeatureError),
    /// A pose could not be solved.
    #[error(transparent)]
    Pose(#[from] crate::geometry::pnp::PoseError),
    /// A pose search could not start.
    #[error(transparent)]
    Search(#[from] crate::search::SearchError),
    /// Background statistics could not be read.
    #[error(transparent)]
    Background(#[from] crate::detect::background::BackgroundError),
    /// LDA templates could not be trained.
    #[error(transparent)]
    Lda(#[from] crate::detect::lda::LdaError),
    /// Scoring a candidate failed.
    #[error(transparent)]
    Score(#[from] crate::score::ScoreError),
    /// A labelling step failed.
    #[error(transparent)]
    Label(#[from] crate::label::LabelError),
}
