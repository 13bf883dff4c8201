//! Fuzzes the ground-truth and detections JSON readers (`finepose::eval::contract`).
//!
//! Every input goes to both readers. Whatever one accepts must survive a round trip through its
//! writer (which refuses what the reader refuses): the written text reads back (no NaN, no key the reader refuses) to the same values.

use finepose::eval::contract::{
    read_detections, read_ground_truth, write_detections, write_ground_truth,
};

/// The body of `fuzz_contract`.
pub fn fuzz_contract(data: &[u8]) {
    if let Ok(gt) = read_ground_truth(data, "fuzz.json") {
        let text = write_ground_truth(&gt)
            .unwrap_or_else(|e| panic!("accepted ground truth cannot be written: {e}"));
        let back = read_ground_truth(text.as_bytes(), "written.json")
            .unwrap_or_else(|e| panic!("written ground truth does not read back: {e}\n{text}"));
        assert_eq!(back.objects.len(), gt.objects.len());
        for (a, b) in gt.objects.iter().zip(&back.objects) {
            assert_eq!(
                (&a.model, a.focal_px, a.bbox, a.visible_fraction),
                (&b.model, b.focal_px, b.bbox, b.visible_fraction)
            );
            assert_eq!(a.pose.translation, b.pose.translation);
            // The reader re-orthonormalises R, which may move the last bits.
            assert!((a.pose.rotation - b.pose.rotation).abs().max() < 1e-12);
        }
    }
    if let Ok(det) = read_detections(data, "fuzz.json") {
        let text = write_detections(&det)
            .unwrap_or_else(|e| panic!("accepted detections cannot be written: {e}"));
        let back = read_detections(text.as_bytes(), "written.json")
            .unwrap_or_else(|e| panic!("written detections do not read back: {e}\n{text}"));
        assert_eq!(back.detections.len(), det.detections.len());
        assert_eq!(back.timings_ms, det.timings_ms);
        for (a, b) in det.detections.iter().zip(&back.detections) {
            assert_eq!(
                (&a.model, a.score, a.focal_px, a.bbox),
                (&b.model, b.score, b.focal_px, b.bbox)
            );
            assert_eq!(a.pose.translation, b.pose.translation);
            assert!((a.pose.rotation - b.pose.rotation).abs().max() < 1e-12);
        }
    }
}
