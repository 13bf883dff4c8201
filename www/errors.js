// @ts-check
// How the page's modules and the session's worker quote an exception in their sentences.

/**
 * An exception's message, or the exception itself when it has none (a thrown string), as text.
 * @param {unknown} e
 */
export function errorText(e) {
  const m = e !== null && typeof e === "object" && "message" in e ? e.message : undefined;
  return String(m ?? e);
}
