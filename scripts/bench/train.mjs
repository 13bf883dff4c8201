// Detector training at model load (issue 5): per catalog model, the setup (mesh edges, interest
// points, viewpoint clusters), the factor of Σ + λI and the templates of every cluster, native
// (`bench_train --json`) and wasm in Node (target/pkg-bench, the crate with the bench exports), in
// turn in one run, one thread; the work is src/bench.rs `TrainBench`, the session's model and
// detectors stages. Prints a Markdown table on stdout.
//
//   node scripts/bench/train.mjs [--passes P] [--rounds R]
//
// Each round runs the native program, then the same work in wasm; samples of all rounds are pooled.
// Figures are "median (minimum)" ms per model over passes × rounds, after one untimed pass on each side.
import { loadWasm, native, timeMs, median, min, medMin, ratio, table, intOption } from "./common.mjs";

const passes = intOption("passes", "BENCH_PASSES", 5);
const rounds = intOption("rounds", "BENCH_ROUNDS", 3);
const wasm = await loadWasm();
const names = wasm.benchCatalogNames();
const side = () => ({ setup: [], factor: [], templates: [], total: [] });
const acc = new Map(names.map((n) => [n, { n: side(), w: side(), counts: null, countsW: null, tri: 0 }]));

for (let round = 0; round < rounds; round++) {
  const nat = native("bench_train", ["--json", passes]);
  for (const m of nat.models) {
    const a = acc.get(m.name);
    if (!a) throw new Error(`native bench has a model the wasm catalog lacks: ${m.name}`);
    a.n.setup.push(...m.setup_ms);
    a.n.factor.push(...m.factor_ms);
    a.n.templates.push(...m.templates_ms);
    a.n.total.push(...m.setup_ms.map((s, i) => s + m.factor_ms[i] + m.templates_ms[i]));
    a.counts = [m.points, m.clusters, m.templates];
    a.tri = m.triangles;
  }
  for (const name of names) {
    const a = acc.get(name);
    const b = new wasm.BenchTrain(name);
    // One untimed pass, as natively (buffers allocated, V8 tiers the hot code up to TurboFan).
    const points = b.setup();
    b.factor();
    a.countsW = [points, b.clusters(), b.templates()];
    for (let p = 0; p < passes; p++) {
      const s = timeMs(() => b.setup()), f = timeMs(() => b.factor()), t = timeMs(() => b.templates());
      a.w.setup.push(s);
      a.w.factor.push(f);
      a.w.templates.push(t);
      a.w.total.push(s + f + t);
    }
    b.free();
  }
}

const rows = names.map((name) => {
  const a = acc.get(name);
  return [
    name, a.tri, a.counts[0], a.counts[1], a.counts[2],
    medMin(a.n.setup), medMin(a.w.setup),
    medMin(a.n.factor), medMin(a.w.factor),
    medMin(a.n.templates), medMin(a.w.templates),
    medMin(a.n.total), medMin(a.w.total),
    `${ratio(median(a.w.total), median(a.n.total))} (${ratio(min(a.w.total), min(a.n.total))})`,
    a.counts.join() === a.countsW.join() ? "yes" : `no (${a.countsW.join(", ")})`,
  ];
});
const gm = (xs) => Math.exp(xs.reduce((s, x) => s + Math.log(x), 0) / xs.length);
const tn = names.map((n) => median(acc.get(n).n.total)), tw = names.map((n) => median(acc.get(n).w.total));
console.log(`### Detector training at model load: catalog models (issue 5)

Per model, as the session's model and detectors stages do it (src/bench.rs \`TrainBench\`): **setup** = mesh edges,
3D interest points, viewpoint clusters; **factor** = Σ + λI (279 × 279) assembled from the embedded background
statistics and factored by Cholesky once; **templates** = every cluster rendered, its edge map cut into a patch per
visible point, HOG, β solved (and near-duplicate templates dropped); **total** = the three. One untimed pass, then
${passes} passes × ${rounds} rounds (native, then wasm, in turn); ms, **median (minimum)**; ratio = wasm / native of the medians
(of the minima). "same": native and wasm found the same points, clusters and templates.

${table(
  ["model", "triangles", "points", "clusters", "templates", "setup native", "setup wasm", "factor native", "factor wasm",
    "templates native", "templates wasm", "total native", "total wasm", "wasm/native", "same"],
  rows,
)}

Geometric mean of the per-model totals: native ${gm(tn).toFixed(1)} ms, wasm ${gm(tw).toFixed(1)} ms, ratio ${(gm(tw) / gm(tn)).toFixed(2)}×.
`);
