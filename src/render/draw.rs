//! Drawing outline segments onto an RGB picture (overlays, contact sheets): anti-aliased thick lines
//! by distance to the segment, blended over the pixels.

use super::outline::Segment2;

/// Draws `segments` (image pixels) on `img` in `colour`, `width` pixels wide.
pub fn draw_segments(
    img: &mut image::RgbImage,
    segments: &[Segment2],
    colour: [u8; 3],
    width: f64,
) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let r = width * 0.5;
    for s in segments {
        let (ax, ay, bx, by) = (s.a[0], s.a[1], s.b[0], s.b[1]);
        if ![ax, ay, bx, by].iter().all(|v| v.is_finite()) {
            continue;
        }
        let x0 = ((ax.min(bx) - r - 1.0).floor() as i64).clamp(0, w);
        let x1 = ((ax.max(bx) + r + 1.0).ceil() as i64).clamp(0, w);
        let y0 = ((ay.min(by) - r - 1.0).floor() as i64).clamp(0, h);
        let y1 = ((ay.max(by) + r + 1.0).ceil() as i64).clamp(0, h);
        let (dx, dy) = (bx - ax, by - ay);
        let len2 = dx * dx + dy * dy;
        for y in y0..y1 {
            for x in x0..x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 {
                    (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (qx, qy) = (ax + t * dx - px, ay + t * dy - py);
                let d = (qx * qx + qy * qy).sqrt();
                let alpha = (r + 0.5 - d).clamp(0.0, 1.0);
                if alpha > 0.0 {
                    let p = img.get_pixel_mut(x as u32, y as u32);
                    for k in 0..3 {
                        p[k] =
                            (p[k] as f64 + (colour[k] as f64 - p[k] as f64) * alpha).round() as u8;
                    }
                }
            }
        }
    }
}

/// Draws the visible outline of `mesh` seen by `camera` on `img` (whose size should be the camera's).
pub fn draw_outline(
    img: &mut image::RgbImage,
    mesh: &crate::model::mesh::Mesh,
    edges: &crate::model::edges::MeshEdges,
    camera: &crate::geometry::camera::Camera,
    colour: [u8; 3],
    width: f64,
) {
    let r = super::render(mesh, camera);
    let segments = super::outline_segments(mesh, edges, &r, super::OUTLINE_CREASE_DEG);
    draw_segments(img, &segments, colour, width);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::OutlineKind;

    #[test]
    fn a_horizontal_line_colours_its_row_and_nothing_far_away() {
        let mut img = image::RgbImage::new(20, 10);
        let s = Segment2 {
            a: [2.0, 5.0],
            b: [18.0, 5.0],
            kind: OutlineKind::Crease,
        };
        draw_segments(&mut img, &[s], [255, 0, 0], 2.0);
        assert_eq!(img.get_pixel(10, 5)[0], 255);
        assert_eq!(img.get_pixel(10, 4)[0], 255);
        assert_eq!(img.get_pixel(10, 1)[0], 0);
        assert_eq!(img.get_pixel(0, 5)[0], 0);
    }
}
