// @ts-check
// The score-by-term tables: the score table under the picture (a row per term, a column per top
// detection, scoreTable) and the cells it shares with the teaching panel's live table (teach.js): a
// term's value as a signed number beside a diverging bar (green right of the middle for a positive
// term, red left for a negative one).

/**
 * A model's name as the page says it: its file name without the extension.
 * @param {string} name
 */
export const shortName = (name) => name.replace(/\.(glb|gltf)$/i, "");

/**
 * A term's value as the tables print it: sign, two decimals.
 * @param {number} v
 */
export const fmtTerm = (v) => (v >= 0 ? "+" : "−") + Math.abs(v).toFixed(2);

/**
 * An empty term cell (`<td class="term">` with its number and bar), filled by setTermCell.
 * @param {string} [kind] its `data-kind`
 */
export function termCell(kind) {
  const td = document.createElement("td");
  td.className = "term";
  if (kind) td.dataset.kind = kind;
  const num = document.createElement("span");
  num.className = "num";
  const track = document.createElement("span");
  track.className = "track";
  track.append(document.createElement("span"));
  const cell = document.createElement("div");
  cell.className = "cell";
  cell.append(num, track);
  td.append(cell);
  return td;
}

/**
 * Cell `td` showing term value `v` on the bar scale `scale` (a larger |v| is clipped at the
 * track's end, marked), with `title`; `pending`: not computed yet ("…", no bar).
 * @param {HTMLTableCellElement} td  a termCell()
 * @param {number} v
 * @param {number} scale
 * @param {string} title
 */
export function setTermCell(td, v, scale, title, pending = false) {
  td.dataset.term = pending ? "" : String(v);
  td.classList.toggle("pending", pending);
  td.title = title;
  const [num, track] = /** @type {HTMLElement} */ (td.firstElementChild).children;
  num.textContent = pending ? "…" : fmtTerm(v);
  const bar = /** @type {HTMLElement} */ (track.firstElementChild);
  if (pending) { bar.className = "bar"; bar.style.width = "0"; return; }
  const clipped = Math.abs(v) > scale;
  bar.className = `bar ${v >= 0 ? "pos" : "neg"}${clipped ? " clipped" : ""}`;
  bar.style.width = `${(50 * Math.min(Math.abs(v), scale)) / scale}%`;
}

/**
 * @typedef {import("finepose").ScoreTerms["detections"][number] & {model?: string}} ScoreColumn
 *   a detection's terms; `model` names its model in a run of several
 */

/**
 * Fills `table` with the score table of `s` (the session's `scoreTerms`, several models' merged by
 * model-run.js): a row per term, a diverging bar per detection, the scores last. Returns false
 * (`table` untouched) when there is no detection to show.
 * @param {HTMLTableElement} table
 * @param {{names: string[], weights: number[], detections: ScoreColumn[]}} s
 */
export function scoreTable(table, s) {
  const cols = s.detections;
  if (!cols.length) return false;
  // One scale for all bars; a single term far larger than the rest (the bias, typically) is clipped
  // at the track's end, marked, so that the others stay readable. The number is always exact.
  const rowMax = s.names.map((_, i) => Math.max(...cols.map((c) => Math.abs(c.terms[i])))).sort((a, b) => b - a);
  const largest = rowMax.length > 1 && rowMax[0] > 2 * rowMax[1] ? rowMax[1] : rowMax[0];
  const scale = Math.max(1e-9, rowMax[0] > largest ? 1.1 * largest : largest);
  const head = document.createElement("tr");
  head.innerHTML = `<th scope="col">term</th>${cols.map((c) => `<th scope="col">#${c.rank + 1}</th>`).join("")}`;
  // Several models: each column names its detection's model.
  cols.forEach((c, k) => { if (c.model) head.children[k + 1].append(` ${shortName(c.model)}`); });
  const rows = s.names.map((name, i) => {
    const tr = document.createElement("tr");
    const th = document.createElement("th");
    th.scope = "row";
    th.textContent = name;
    th.title = `weight ${s.weights[i]}`;
    tr.append(th);
    for (const c of cols) {
      const v = c.terms[i];
      const td = termCell();
      td.dataset.rank = String(c.rank);
      setTermCell(td, v, scale, `${name}: weight ${s.weights[i].toFixed(3)} × feature ${c.features[i].toFixed(3)} = ${v.toFixed(4)}`);
      tr.append(td);
    }
    return tr;
  });
  const total = document.createElement("tr");
  total.className = "total";
  total.innerHTML = `<th scope="row">score</th>${cols.map((c) => `<td data-rank="${c.rank}" data-score="${c.score}"><span>${c.score.toFixed(3)}</span></td>`).join("")}`;
  table.replaceChildren(head, ...rows, total);
  return true;
}
