// One cell of a score-by-term table (the score table under the picture, detect.js, and the
// teaching panel's live table, teach.js): the term's value as a signed number beside a diverging
// bar (green right of the middle for a positive term, red left for a negative one).

/** A term's value as the tables print it: sign, two decimals. */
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
 * @param {HTMLTableCellElement} td
 */
export function setTermCell(td, v, scale, title, pending = false) {
  td.dataset.term = pending ? "" : String(v);
  td.classList.toggle("pending", pending);
  td.title = title;
  const [num, track] = td.firstChild.children;
  num.textContent = pending ? "…" : fmtTerm(v);
  const bar = track.firstChild;
  if (pending) { bar.className = "bar"; bar.style.width = "0"; return; }
  const clipped = Math.abs(v) > scale;
  bar.className = `bar ${v >= 0 ? "pos" : "neg"}${clipped ? " clipped" : ""}`;
  bar.style.width = `${(50 * Math.min(Math.abs(v), scale)) / scale}%`;
}
