/**
 * The test hook of the end-to-end tests: when `ANYSCRIPT_EXTENSION_TEST_LOG` names a file, each
 * event is appended to it as one JSON line. Without the variable nothing is written.
 */
import * as fs from "node:fs";

/** One event of the test log; `event` names it, the other fields depend on it. */
export interface TestLogEvent {
  event: string;
  [field: string]: unknown;
}

/** The log file named by the environment, or undefined when the hook is off. */
export function testLogFile(env: Record<string, string | undefined> = process.env): string | undefined {
  const file = env["ANYSCRIPT_EXTENSION_TEST_LOG"];
  return file && file.length > 0 ? file : undefined;
}

/** Appends `event` to the test log (if enabled). Never throws: a test hook must not break the extension. */
export function testLog(event: TestLogEvent, file: string | undefined = testLogFile()): void {
  if (!file) {
    return;
  }
  try {
    fs.appendFileSync(file, JSON.stringify(event) + "\n", "utf8");
  } catch {
    // The log is for tests only; a read-only or missing directory is not the user's problem.
  }
}
