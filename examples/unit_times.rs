//! The longest indivisible units of a session, natively: `unit_times MODEL IMAGE [FOCAL]`.
use finepose::image::decode::{DecodeLimits, decode_image};
use finepose::session::{Session, SessionOptions, Units};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mesh = finepose::model::gltf::load_model(&std::fs::read(&a[1]).unwrap(), &|_| None)
        .unwrap()
        .mesh;
    let photo = decode_image(&std::fs::read(&a[2]).unwrap(), &DecodeLimits::default()).unwrap();
    let focal = a.get(3).and_then(|s| s.parse().ok());
    let mut s = Session::new(
        mesh,
        photo,
        SessionOptions {
            focal_px: focal,
            ..SessionOptions::default()
        },
    )
    .unwrap();
    let mut worst: Vec<(f64, String)> = Vec::new();
    loop {
        let before = format!("{:?}", s.progress());
        let t = std::time::Instant::now();
        let p = s.step(&mut Units(1)).unwrap();
        worst.push((t.elapsed().as_secs_f64() * 1e3, before));
        if p.finished {
            break;
        }
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (ms, what) in worst.iter().take(8) {
        println!("{ms:7.1} ms  {what}");
    }
}
