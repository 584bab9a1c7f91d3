import * as assert from "node:assert/strict";
import * as fs from "node:fs";
import * as os from "node:os";
import * as path from "node:path";
import { testLog, testLogFile } from "../../src/testLog";

describe("test log hook", () => {
  it("is off without the variable", () => {
    assert.equal(testLogFile({}), undefined);
    assert.equal(testLogFile({ ANYSCRIPT_EXTENSION_TEST_LOG: "" }), undefined);
  });

  it("appends one JSON line per event", () => {
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), "anyscript-testlog-"));
    const file = path.join(dir, "log.jsonl");
    testLog({ event: "activated", ms: 12 }, file);
    testLog({ event: "status", state: "ready" }, file);
    const lines = fs.readFileSync(file, "utf8").trim().split("\n").map((line) => JSON.parse(line));
    assert.deepEqual(lines, [{ event: "activated", ms: 12 }, { event: "status", state: "ready" }]);
    fs.rmSync(dir, { recursive: true, force: true });
  });

  it("never throws when the file cannot be written", () => {
    assert.doesNotThrow(() => testLog({ event: "x" }, path.join(os.tmpdir(), "no-such-dir-anyscript", "deep", "log")));
  });
});
