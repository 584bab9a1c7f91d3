// The parts of the e2e driver that need no browser: waiting, text normalisation, the test log.
import fs from "node:fs";

/** How long one condition may take before its check fails. */
export const CHECK_TIMEOUT_MS = 30_000;

/** How often a condition is polled: short, so a check waits no longer than it must. */
const POLL_MS = 100;

/**
 * Polls `probe` until it returns something truthy and returns that; throws, naming `what`, when
 * `timeoutMs` passes first. The only way the driver waits: no fixed sleeps.
 */
export async function waitFor(what, probe, timeoutMs = CHECK_TIMEOUT_MS) {
  const deadline = Date.now() + timeoutMs;
  let lastError;
  for (;;) {
    try {
      const value = await probe();
      if (value) return value;
    } catch (error) {
      lastError = error;
    }
    if (Date.now() > deadline) {
      const why = lastError ? ` (last error: ${lastError.message})` : "";
      throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}${why}`);
    }
    await new Promise((resolve) => setTimeout(resolve, POLL_MS));
  }
}

/** Text as a person reads it: no-break spaces (the editor's) as spaces, runs of blanks as one. */
export function normalise(text) {
  return String(text).replace(/\u00a0/g, " ").replace(/\s+/g, " ").trim();
}

/** The 1-based number of the first line of `text` matching `pattern`. */
export function lineOf(text, pattern) {
  const index = text.split(/\r?\n/).findIndex((line) => pattern.test(line));
  if (index < 0) throw new Error(`no line matches ${pattern}`);
  return index + 1;
}

/** The events of the extension's test log (one JSON object a line); unreadable lines are skipped. */
export function readTestLog(file) {
  let text;
  try {
    text = fs.readFileSync(file, "utf8");
  } catch {
    return [];
  }
  return text
    .split("\n")
    .filter((line) => line.trim())
    .flatMap((line) => {
      try {
        return [JSON.parse(line)];
      } catch {
        return [];
      }
    });
}

/** Throws unless the hover shows the diagnostic's message (blanks compared loosely). */
export function checkMessageInHover(hover, message) {
  if (!normalise(hover).includes(normalise(message))) {
    throw new Error(`the hover reads "${normalise(hover)}", not the message "${normalise(message)}"`);
  }
}
