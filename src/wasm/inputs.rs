//! The inputs as handles: a loaded model ([`Model`]) and a decoded photo ([`Photo`]).

use super::*;

/// A loaded, validated model and its edge analysis.
#[wasm_bindgen]
pub struct Model {
    pub(super) name: String,
    pub(super) mesh: Mesh,
    pub(super) edges: MeshEdges,
    pub(super) notes: Vec<String>,
}

#[derive(Serialize)]
struct ModelInfo<'a> {
    name: &'a str,
    triangles: usize,
    vertices: usize,
    parts: usize,
    size: [f64; 3],
    min: [f64; 3],
    max: [f64; 3],
    notes: &'a [String],
}

#[wasm_bindgen]
impl Model {
    /// Loads a .glb or a .gltf with embedded (data: URI) buffers. External buffers cannot be read in
    /// a browser and give an error saying so. An error names the file: `the model “NAME”: problem`.
    #[wasm_bindgen(js_name = fromBytes)]
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Model, JsError> {
        let loaded = load_model(bytes, &|_| None).map_err(|e| named_error("model", name, e))?;
        let edges = MeshEdges::new(&loaded.mesh);
        Ok(Model {
            name: name.to_owned(),
            mesh: loaded.mesh,
            edges,
            notes: loaded.notes,
        })
    }

    /// `{name, triangles, vertices, parts, size, min, max, notes}`; sizes in model units (metres).
    #[wasm_bindgen(unchecked_return_type = "ModelInfo")]
    pub fn info(&self) -> Result<JsValue, JsError> {
        let b = self.mesh.bounds();
        let s = b.size();
        to_js(&ModelInfo {
            name: &self.name,
            triangles: self.mesh.triangles().len(),
            vertices: self.mesh.positions().len(),
            parts: self.mesh.part_names().len(),
            size: [s.x, s.y, s.z],
            min: [b.min.x, b.min.y, b.min.z],
            max: [b.max.x, b.max.y, b.max.z],
            notes: &self.notes,
        })
    }
}

/// A decoded photo at its working size (long side ≤ 1024 px by default).
#[wasm_bindgen]
pub struct Photo {
    pub(super) photo: CorePhoto,
}

#[wasm_bindgen]
impl Photo {
    /// Decodes PNG or JPEG bytes, refusing oversized headers before decoding. With `name` (the
    /// file's name) an error names it: `the photo “NAME”: problem`.
    pub fn decode(bytes: &[u8], name: Option<String>) -> Result<Photo, JsError> {
        decode_image(bytes, &DecodeLimits::default())
            .map(|photo| Photo { photo })
            .map_err(|e| named_error("photo", name.as_deref().unwrap_or(""), e))
    }

    /// Wraps RGBA pixels (from a canvas).
    #[wasm_bindgen(js_name = fromRgba)]
    pub fn from_rgba(rgba: &[u8], width: u32, height: u32) -> Result<Photo, JsError> {
        rgba_to_photo(rgba, width, height, &DecodeLimits::default())
            .map(|photo| Photo { photo })
            .map_err(js_error)
    }

    /// Working width in pixels.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.photo.rgb.width()
    }
    /// Working height in pixels.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.photo.rgb.height()
    }
    /// Working pixels per original pixel (1 unless the photo was downscaled).
    #[wasm_bindgen(getter)]
    pub fn scale(&self) -> f64 {
        self.photo.scale
    }
    /// The original width.
    #[wasm_bindgen(getter, js_name = originalWidth)]
    pub fn original_width(&self) -> u32 {
        self.photo.original_width
    }
    /// The original height.
    #[wasm_bindgen(getter, js_name = originalHeight)]
    pub fn original_height(&self) -> u32 {
        self.photo.original_height
    }
    /// The focal length the photo's Exif states, in original pixels (undefined when none).
    #[wasm_bindgen(getter, js_name = exifFocal)]
    pub fn exif_focal(&self) -> Option<f64> {
        self.photo.exif_focal.map(|e| e.focal_px)
    }
    /// Where the Exif focal length came from, in words (undefined when none).
    #[wasm_bindgen(getter, js_name = exifFocalNote)]
    pub fn exif_focal_note(&self) -> Option<String> {
        self.photo.exif_focal.map(|e| e.describe())
    }
    /// The working pixels as RGBA (a copy, made once per photo for the canvas).
    pub fn rgba(&self) -> Vec<u8> {
        self.photo
            .rgb
            .pixels()
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect()
    }
}

/// An error about the file `name` (a model or a photo): `the WHAT “NAME”: problem`; the problem
/// alone when there is no name.
fn named_error(what: &str, name: &str, e: impl std::fmt::Display) -> JsError {
    if name.is_empty() {
        js_error(e)
    } else {
        JsError::new(&format!("the {what} “{name}”: {e}"))
    }
}
