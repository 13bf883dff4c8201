//! Detector training at model load (issue 5): per catalog model, the milliseconds of the setup
//! (mesh edges, interest points, viewpoint clusters), of factoring Σ + λI and of training every
//! template, one thread ([`finepose::bench::TrainBench`], the session's model and detectors stages).
//!
//! `cargo run --release --bin bench_train [-- PASSES]` prints a table (median of PASSES, default 5,
//! after one untimed pass). `cargo run --release --bin bench_train -- --json [PASSES]` prints one JSON
//! object instead, `{passes, models: [{name, title, triangles, points, clusters, templates,
//! setup_ms, factor_ms, templates_ms}]}`, the native half of `scripts/bench/train.mjs`, which times the
//! same work in wasm.

use std::time::Instant;

fn ms<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let out = std::hint::black_box(f());
    (out, t.elapsed().as_secs_f64() * 1e3)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn run(passes: usize) -> Result<Vec<serde_json::Value>, finepose::Error> {
    let mut models = Vec::new();
    for m in finepose::model::catalog::catalog() {
        let mut b = finepose::bench::TrainBench::new(m.mesh)?;
        // One untimed pass: the renderer's buffers are allocated on first use.
        let points = b.setup();
        b.factor()?;
        let templates = b.templates()?;
        let (mut setup, mut factor, mut train) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..passes {
            setup.push(ms(|| b.setup()).1);
            let (r, t) = ms(|| b.factor());
            r?;
            factor.push(t);
            let (r, t) = ms(|| b.templates());
            r?;
            train.push(t);
        }
        models.push(serde_json::json!({
            "name": m.name, "title": m.title, "triangles": b.triangles(), "points": points, "clusters": b.clusters(),
            "templates": templates, "setup_ms": setup, "factor_ms": factor, "templates_ms": train,
        }));
    }
    Ok(models)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.first().map(String::as_str) == Some("--json");
    let passes = args
        .get(usize::from(json))
        .and_then(|a| a.parse().ok())
        .unwrap_or(5usize)
        .max(1);
    let models = match run(passes) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("training failed: {e}");
            std::process::exit(1);
        }
    };
    if json {
        println!(
            "{}",
            serde_json::json!({ "passes": passes, "models": models })
        );
        return;
    }
    println!("detector training at model load, ms: median of {passes} passes, one thread");
    println!(
        "{:<12} {:>9} {:>6} {:>8} {:>9} {:>8} {:>8} {:>10} {:>8}",
        "model",
        "triangles",
        "points",
        "clusters",
        "templates",
        "setup",
        "factor",
        "templates",
        "total"
    );
    for m in &models {
        let list = |k: &str| {
            m[k].as_array()
                .map(|a| a.iter().filter_map(|v| v.as_f64()).collect::<Vec<_>>())
                .unwrap_or_default()
        };
        let (s, f, t) = (list("setup_ms"), list("factor_ms"), list("templates_ms"));
        let total: Vec<f64> = (0..s.len()).map(|i| s[i] + f[i] + t[i]).collect();
        println!(
            "{:<12} {:>9} {:>6} {:>8} {:>9} {:>8.1} {:>8.1} {:>10.1} {:>8.1}",
            m["name"].as_str().unwrap_or("?"),
            m["triangles"].as_u64().unwrap_or(0),
            m["points"].as_u64().unwrap_or(0),
            m["clusters"].as_u64().unwrap_or(0),
            m["templates"].as_u64().unwrap_or(0),
            median(s),
            median(f),
            median(t),
            median(total)
        );
    }
}
