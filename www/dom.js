// @ts-check
// The page's elements by id: `$(id)` any element (null when the page has none), `byId(id, type)` one
// that must be of a kind (an input, a canvas, ...), typed as such for the checker.

/**
 * The element with id `id`, or null.
 * @param {string} id
 */
export const $ = (id) => document.getElementById(id);

/**
 * The element with id `id`, which must be a `type` (HTMLInputElement, HTMLCanvasElement, ...); throws
 * if it is missing or of another kind (the page and its modules out of step).
 * @template {HTMLElement} T
 * @param {string} id
 * @param {{new (): T, name: string}} type
 * @returns {T}
 */
export function byId(id, type) {
  const e = document.getElementById(id);
  if (!(e instanceof type)) throw new Error(`the page's #${id} is not a ${type.name}`);
  return e;
}
