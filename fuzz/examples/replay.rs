//! The fuzz targets on stable Rust, without libFuzzer (`scripts/fuzz-smoke.sh`, a tier of
//! `scripts/test.sh`): every target's body over each file of its corpus (`corpus/<target>/`, in
//! name order), then over simple mutations of those files (bit flips, byte values, truncations,
//! deletions, insertions, copies, splices) from a seeded generator until the target's time budget
//! is spent. The inputs run are the same on every machine; how many of them depends on its speed.
//!
//!     replay [SECONDS] [--seed N] [TARGET ...]   # SECONDS per target (default 5), all targets
//!     replay --run TARGET FILE ...               # the body once on each FILE (a crash's input)
//!
//! Prints per target the corpus files and mutations run. A body that panics, or runs one input
//! for more than 10 s, fails its target: the input is written to `artifacts/<target>/` and named
//! in the output, and the exit status is 1 (2 for a usage or corpus error).

use finepose_fuzz::{Body, TARGETS};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A single input may run this long before it counts as a hang (libFuzzer's `-timeout=10`).
const TIMEOUT: Duration = Duration::from_secs(10);
/// Mutated inputs are cut to this length.
const MAX_LEN: usize = 1 << 20;

/// SplitMix64: small, seeded, the same sequence everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`; the bias is negligible for the sizes here).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Byte and integer values that often sit on a boundary.
const INTERESTING: [u64; 12] = [
    0,
    1,
    2,
    0x7F,
    0x80,
    0xFF,
    0x100,
    0x7FFF,
    0xFFFF,
    0x7FFF_FFFF,
    0xFFFF_FFFF,
    u64::MAX,
];

/// One to four random edits of `base` (`other`: a second corpus input, for splices).
fn mutate(rng: &mut Rng, base: &[u8], other: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = v.len();
        match rng.below(9) {
            // Flip one bit.
            0 if len > 0 => {
                let i = rng.below(len);
                v[i] ^= 1 << rng.below(8);
            }
            // A random byte.
            1 if len > 0 => {
                let i = rng.below(len);
                v[i] = rng.next() as u8;
            }
            // An interesting value, 1, 2, 4 or 8 bytes little- or big-endian.
            2 if len > 0 => {
                let x = INTERESTING[rng.below(INTERESTING.len())];
                let n = (1 << rng.below(4)).min(len);
                let bytes = if rng.below(2) == 0 {
                    x.to_le_bytes()
                } else {
                    x.to_be_bytes()
                };
                let at = rng.below(len - n + 1);
                v[at..at + n].copy_from_slice(&bytes[..n]);
            }
            // Truncate.
            3 => v.truncate(rng.below(len + 1)),
            // Delete a range.
            4 if len > 0 => {
                let at = rng.below(len);
                let n = 1 + rng.below((len - at).min(64));
                v.drain(at..at + n);
            }
            // Insert random bytes.
            5 => {
                let at = rng.below(len + 1);
                let bytes: Vec<u8> = (0..1 + rng.below(8)).map(|_| rng.next() as u8).collect();
                v.splice(at..at, bytes);
            }
            // Copy a range of the input elsewhere into it.
            6 if len > 0 => {
                let from = rng.below(len);
                let n = 1 + rng.below((len - from).min(64));
                let chunk = v[from..from + n].to_vec();
                let at = rng.below(len + 1);
                v.splice(at..at, chunk);
            }
            // Splice: a prefix of this one and a suffix of the other.
            7 => {
                v.truncate(rng.below(len + 1));
                v.extend_from_slice(&other[rng.below(other.len() + 1)..]);
            }
            // Repeat a byte.
            _ if len > 0 => {
                let at = rng.below(len);
                let n = 1 + rng.below(32);
                v.splice(at..at, std::iter::repeat_n(v[at], n));
            }
            _ => v.push(rng.next() as u8),
        }
    }
    v.truncate(MAX_LEN);
    v
}

/// The input being run, for the watchdog.
struct Running {
    since: Instant,
    target: &'static str,
    what: String,
    input: Arc<Vec<u8>>,
}

type Current = Arc<Mutex<Option<Running>>>;

fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xCBF2_9CE4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01B3)
    })
}

/// Writes a failing input to `artifacts/<target>/`, returns its path.
fn save(root: &Path, target: &str, kind: &str, input: &[u8]) -> PathBuf {
    let dir = root.join("artifacts").join(target);
    let path = dir.join(format!("replay-{kind}-{:016x}", fnv(input)));
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, input)) {
        eprintln!("cannot write {}: {e}", path.display());
    }
    path
}

/// Checks every second that no input runs longer than [`TIMEOUT`]; if one does, saves it and
/// ends the process (a hung body cannot be stopped otherwise).
fn watchdog(root: PathBuf, current: Current) {
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_secs(1));
            let guard = current.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(r) = guard.as_ref().filter(|r| r.since.elapsed() > TIMEOUT) {
                let path = save(&root, r.target, "timeout", &r.input);
                eprintln!(
                    "{}: TIMEOUT: {} ran more than {} s; input saved as {}",
                    r.target,
                    r.what,
                    TIMEOUT.as_secs(),
                    path.display()
                );
                std::process::exit(1);
            }
        }
    });
}

/// Runs `body` on `input`; the panic's message if it panics.
fn run_one(
    current: &Current,
    target: &'static str,
    body: Body,
    what: impl FnOnce() -> String,
    input: Arc<Vec<u8>>,
) -> Result<(), String> {
    *current.lock().unwrap_or_else(|e| e.into_inner()) = Some(Running {
        since: Instant::now(),
        target,
        what: what(),
        input: input.clone(),
    });
    let r = catch_unwind(AssertUnwindSafe(|| body(&input)));
    *current.lock().unwrap_or_else(|e| e.into_inner()) = None;
    r.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_else(|| "(a panic without a message)".to_owned())
    })
}

/// The files of `dir`, sorted by name.
fn corpus(dir: &Path) -> std::io::Result<Vec<(String, Arc<Vec<u8>>)>> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    names.retain(|p| p.is_file());
    names.sort();
    names
        .into_iter()
        .map(|p| {
            let data = std::fs::read(&p)?;
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            Ok((name, Arc::new(data)))
        })
        .collect()
}

enum Outcome {
    Passed,
    Failed,
    Error,
}

/// One target: its corpus, then mutations until `budget` (counted from the start) is spent.
fn replay(
    root: &Path,
    current: &Current,
    (target, body): (&'static str, Body),
    budget: Duration,
    seed: u64,
) -> Outcome {
    let start = Instant::now();
    let dir = root.join("corpus").join(target);
    let files = match corpus(&dir) {
        Ok(f) if !f.is_empty() => f,
        Ok(_) => {
            eprintln!("{target}: {} holds no files", dir.display());
            return Outcome::Error;
        }
        Err(e) => {
            eprintln!("{target}: cannot read {}: {e}", dir.display());
            return Outcome::Error;
        }
    };
    let fail = |what: String, kind: &str, input: &[u8], msg: String| {
        let path = save(root, target, kind, input);
        println!(
            "{target}: PANIC on {what} ({} bytes): {msg}\n  input saved as {}\n  rerun (in fuzz/): \
             cargo run --release --example replay -- --run {target} {}",
            input.len(),
            path.display(),
            path.display()
        );
        Outcome::Failed
    };
    for (name, data) in &files {
        let what = || format!("corpus file {name}");
        if let Err(msg) = run_one(current, target, body, what, data.clone()) {
            return fail(format!("corpus file {name}"), "crash", data, msg);
        }
    }
    let corpus_time = start.elapsed();
    // The same seed gives every target the same sequence of choices, over its own corpus.
    let mut rng = Rng(seed ^ fnv(target.as_bytes()));
    let mut mutations = 0u64;
    while start.elapsed() < budget {
        let (name, base) = &files[rng.below(files.len())];
        let other = &files[rng.below(files.len())].1;
        let input = Arc::new(mutate(&mut rng, base, other));
        mutations += 1;
        let n = mutations;
        let what = || format!("mutation {n} (of {name}, seed {seed})");
        if let Err(msg) = run_one(current, target, body, what, input.clone()) {
            let what = format!("mutation {n} of corpus file {name} (seed {seed})");
            return fail(what, "crash", &input, msg);
        }
    }
    println!(
        "{target}: ok: {} corpus files in {:.1} s + {mutations} mutations, {} inputs in {:.1} s",
        files.len(),
        corpus_time.as_secs_f64(),
        files.len() as u64 + mutations,
        start.elapsed().as_secs_f64()
    );
    Outcome::Passed
}

fn usage() -> ! {
    eprintln!(
        "usage: replay [SECONDS] [--seed N] [TARGET ...]\n       replay --run TARGET FILE ...\n\
         targets: {}",
        TARGETS.map(|t| t.0).join(" ")
    );
    std::process::exit(2)
}

fn find(name: &str) -> (&'static str, Body) {
    TARGETS
        .into_iter()
        .find(|t| t.0 == name)
        .unwrap_or_else(|| {
            eprintln!("no fuzz target {name}");
            usage()
        })
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let current: Current = Arc::new(Mutex::new(None));
    watchdog(root.clone(), current.clone());
    let mut args = std::env::args().skip(1).peekable();
    if args.peek().is_some_and(|a| a == "--run") {
        args.next();
        let (target, body) = find(&args.next().unwrap_or_else(|| usage()));
        let mut status = 0;
        for file in args {
            let data = std::fs::read(&file).unwrap_or_else(|e| {
                eprintln!("cannot read {file}: {e}");
                std::process::exit(2)
            });
            let what = || file.clone();
            match run_one(&current, target, body, what, Arc::new(data)) {
                Ok(()) => println!("{target}: {file}: ok"),
                Err(msg) => {
                    println!("{target}: {file}: PANIC: {msg}");
                    status = 1;
                }
            }
        }
        std::process::exit(status);
    }
    let mut seconds = 5.0;
    let mut seed = 1u64;
    let mut chosen = Vec::new();
    while let Some(a) = args.next() {
        if a == "--seed" {
            seed = args
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| usage());
        } else if let Ok(s) = a.parse::<f64>() {
            if !(s.is_finite() && s >= 0.0) {
                usage();
            }
            seconds = s;
        } else if a.starts_with('-') {
            usage();
        } else {
            chosen.push(find(&a));
        }
    }
    if chosen.is_empty() {
        chosen = TARGETS.to_vec();
    }
    let budget = Duration::from_secs_f64(seconds);
    println!(
        "replay: {} targets, {seconds} s each, seed {seed}",
        chosen.len()
    );
    let start = Instant::now();
    let (mut failed, mut errors) = (0, 0);
    for t in chosen {
        match replay(&root, &current, t, budget, seed) {
            Outcome::Passed => {}
            Outcome::Failed => failed += 1,
            Outcome::Error => errors += 1,
        }
    }
    println!(
        "replay: {failed} failed, {errors} unreadable, in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    std::process::exit(if errors > 0 {
        2
    } else if failed > 0 {
        1
    } else {
        0
    });
}
