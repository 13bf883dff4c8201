//! The benchmarks' exports (used by scripts/bench/): thin shells over `crate::bench`; each call does
//! its work once and returns a small count, and the JS side (scripts/bench/*.mjs) times the calls
//! with performance.now(). Native bench programs run the same `crate::bench` work with the same
//! inputs. Built only with `--features bench` (scripts/bench/run.sh), so the page's module does not
//! carry them.

use super::*;

/// The catalog's model names (file stems), in catalog order.
#[wasm_bindgen(js_name = benchCatalogNames)]
pub fn bench_catalog_names() -> Vec<String> {
    crate::model::catalog::catalog()
        .into_iter()
        .map(|m| m.name.to_owned())
        .collect()
}

/// A catalog model seen from the benchmark views ([`crate::bench::RenderBench`]).
#[wasm_bindgen]
pub struct BenchRender {
    inner: crate::bench::RenderBench,
}

#[wasm_bindgen]
impl BenchRender {
    /// The catalog model `name` (e.g. `"lack"`) at the benchmark views.
    #[wasm_bindgen(constructor)]
    pub fn new(name: &str) -> Result<BenchRender, JsError> {
        let model = crate::model::catalog::by_name(name)
            .ok_or_else(|| JsError::new(&format!("There is no catalog model named {name:?}.")))?;
        crate::bench::RenderBench::new(model.mesh)
            .map(|inner| BenchRender { inner })
            .map_err(js_error)
    }
    /// The number of views.
    pub fn views(&self) -> usize {
        self.inner.views()
    }
    /// The model's triangle count.
    pub fn triangles(&self) -> usize {
        self.inner.triangles()
    }
    /// Renders view `view`; returns the covered pixel count.
    pub fn render(&mut self, view: usize) -> usize {
        self.inner.render(view)
    }
    /// The edge map of the last render; returns its edge pixel count.
    #[wasm_bindgen(js_name = edgeMap)]
    pub fn edge_map(&self) -> usize {
        self.inner.edge_map()
    }
    /// The outline segments of the last render; returns their count.
    pub fn outline(&self) -> usize {
        self.inner.outline()
    }
}

/// Detector training at load for a catalog model ([`crate::bench::TrainBench`]).
#[wasm_bindgen]
pub struct BenchTrain {
    inner: crate::bench::TrainBench,
}

#[wasm_bindgen]
impl BenchTrain {
    /// The catalog model `name` (e.g. `"lack"`), nothing trained yet.
    #[wasm_bindgen(constructor)]
    pub fn new(name: &str) -> Result<BenchTrain, JsError> {
        let model = crate::model::catalog::by_name(name)
            .ok_or_else(|| JsError::new(&format!("There is no catalog model named {name:?}.")))?;
        crate::bench::TrainBench::new(model.mesh)
            .map(|inner| BenchTrain { inner })
            .map_err(js_error)
    }
    /// The model's triangle count.
    pub fn triangles(&self) -> usize {
        self.inner.triangles()
    }
    /// Mesh edges, interest points, viewpoint clusters; returns the point count.
    pub fn setup(&mut self) -> usize {
        self.inner.setup()
    }
    /// The number of viewpoint clusters.
    pub fn clusters(&self) -> usize {
        self.inner.clusters()
    }
    /// Factors Σ + λI; returns its side.
    pub fn factor(&mut self) -> Result<usize, JsError> {
        self.inner.factor().map_err(js_error)
    }
    /// Trains every template; returns their count.
    pub fn templates(&mut self) -> Result<usize, JsError> {
        self.inner.templates().map_err(js_error)
    }
}

/// One photo prepared for the image-feature stages ([`crate::bench::FeatureBench`]).
#[wasm_bindgen]
pub struct BenchFeatures {
    inner: crate::bench::FeatureBench,
}

#[wasm_bindgen]
impl BenchFeatures {
    /// Decodes a PNG or JPEG and prepares every stage's input.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8]) -> Result<BenchFeatures, JsError> {
        let photo = decode_image(bytes, &DecodeLimits::default()).map_err(js_error)?;
        crate::bench::FeatureBench::new(photo.rgb)
            .map(|inner| BenchFeatures { inner })
            .map_err(js_error)
    }
    /// The stage names, in the order [`BenchFeatures::run`] numbers them.
    #[wasm_bindgen(js_name = stageNames)]
    pub fn stage_names() -> Vec<String> {
        crate::bench::FEATURE_STAGES
            .iter()
            .map(|s| (*s).to_owned())
            .collect()
    }
    /// `[width, height]` of the photo, then `[width, height]` of the one-level resize, then of each
    /// pyramid level after level 0: the sizes the OpenCV.js side resizes to.
    pub fn sizes(&self) -> Vec<u32> {
        let (w, h) = self.inner.size();
        let (w1, h1) = self.inner.one_level_size();
        let mut out = vec![w, h, w1, h1];
        out.extend(self.inner.pyramid_sizes().iter().flat_map(|&(w, h)| [w, h]));
        out
    }
    /// Runs stage `index` once; returns the size of its output.
    pub fn run(&self, index: usize) -> Result<usize, JsError> {
        self.inner.run(index).map_err(js_error)
    }
}
