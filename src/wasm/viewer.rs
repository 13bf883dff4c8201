//! The page's slider pose: [`Viewer`] renders a model's outline at a pose.

use super::*;

/// Renders models; keeps its buffers between calls.
#[wasm_bindgen]
pub struct Viewer {
    pub(super) renderer: Renderer,
}

#[wasm_bindgen]
impl Viewer {
    /// A viewer with empty buffers.
    #[wasm_bindgen(constructor)]
    #[allow(clippy::new_without_default)]
    pub fn new() -> Viewer {
        Viewer {
            renderer: Renderer::new(),
        }
    }

    /// The visible outline of `model` at `pose` (`{R, t, f}`) in an image `width × height`, as
    /// `[x0, y0, x1, y1, ...]` in pixels.
    pub fn outline(
        &mut self,
        model: &Model,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
        width: u32,
        height: u32,
    ) -> Result<Vec<f32>, JsError> {
        let cam = camera_of(pose, width, height)?;
        Ok(outline_flat(
            &model.mesh,
            &model.edges,
            &mut self.renderer,
            &cam,
        ))
    }

    /// A hex fingerprint of the depth and face buffers of a render (to compare with native renders).
    pub fn fingerprint(
        &mut self,
        model: &Model,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
        width: u32,
        height: u32,
    ) -> Result<String, JsError> {
        let cam = camera_of(pose, width, height)?;
        let render = self.renderer.render(&model.mesh, &cam);
        Ok(format!("{:016x}", crate::render::fingerprint(render)))
    }
}
