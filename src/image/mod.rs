//! Images: decoding with limits, and the features every term of the score reads.
//!
//! Every feature reads a [`gray::GrayF32`] (row-major `f32`, 0–255 for photos) or a
//! [`canny::EdgeMap`]; the pipeline turns photos and renders alike into edge maps
//! ([`canny::canny_auto`]) and computes HOG on those ([`hog`]).

pub mod canny;
pub mod decode;
pub mod distance;
pub mod exif;
pub mod gaussian;
pub mod gradient;
pub mod gray;
pub mod hog;
pub mod hough;
pub mod lbp;
pub mod superpixels;
pub mod views;
