// @ts-check
// What the page's modules draw and save the same way: line segments from the core (flat
// [x0, y0, x1, y1, ...] arrays: outlines, Hough lines) and files the user downloads.

/**
 * Strokes the segments `flat[from..to)` (`[x0, y0, x1, y1, ...]`, canvas pixels) on `ctx` in one
 * path with `style` ({colour, width, dash, cap}); the context's state is restored after.
 * @param {CanvasRenderingContext2D} ctx
 * @param {ArrayLike<number>} flat
 * @param {{colour: string, width: number, dash?: number[], cap?: CanvasLineCap}} style
 */
export function strokeSegments(ctx, flat, { colour, width, dash = [], cap = "butt" }, from = 0, to = flat.length) {
  ctx.save();
  ctx.strokeStyle = colour;
  ctx.lineWidth = width;
  ctx.lineCap = cap;
  ctx.setLineDash(dash);
  ctx.beginPath();
  for (let i = from; i + 3 < to; i += 4) { ctx.moveTo(flat[i], flat[i + 1]); ctx.lineTo(flat[i + 2], flat[i + 3]); }
  ctx.stroke();
  ctx.restore();
}

/**
 * Offers `blob` to the user as the file `name` (an anchor's download, its URL revoked after).
 * @param {string} name
 * @param {Blob} blob
 */
export function download(name, blob) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
