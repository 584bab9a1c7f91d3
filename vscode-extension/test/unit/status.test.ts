import * as assert from "node:assert/strict";
import { idleView, mainFileUris, parseStatus, StatusStore, stateText, statusView, unknownView, type ModelStatus } from "../../src/statusModel";

const base: ModelStatus = {
  mainFile: "/w/Arm2D.main.any",
  uri: "file:///w/Arm2D.main.any",
  state: "ready",
  errors: 0,
  warnings: 0,
  operation: null,
  background: false,
};

describe("status notifications", () => {
  it("parses a well-formed notification", () => {
    assert.deepEqual(parseStatus({ ...base, state: "running", operation: "Main.ArmStudy.InverseDynamics" }), {
      ...base,
      state: "running",
      operation: "Main.ArmStudy.InverseDynamics",
    });
  });

  it("rejects malformed ones and repairs bad counts", () => {
    assert.equal(parseStatus(null), undefined);
    assert.equal(parseStatus({ ...base, state: "weird" }), undefined);
    assert.equal(parseStatus({ state: "ready" }), undefined);
    assert.equal(parseStatus({ ...base, errors: -2, warnings: "3" })?.errors, 0);
    assert.equal(parseStatus({ uri: "file:///w/a%20b.main.any", state: "ready" })?.mainFile, "/w/a b.main.any");
  });

  it("renders each state", () => {
    assert.equal(stateText({ ...base, state: "analysing" }), "$(sync~spin) analysing");
    assert.equal(stateText(base), "$(check)");
    assert.equal(stateText({ ...base, errors: 1 }), "$(error) 1 error");
    assert.equal(stateText({ ...base, errors: 3, warnings: 2 }), "$(error) 3 errors");
    assert.equal(stateText({ ...base, warnings: 2 }), "$(warning) 2 warnings");
    assert.equal(stateText({ ...base, state: "running", operation: "Main.ArmStudy.InverseDynamics" }), "$(play) running ArmStudy.InverseDynamics");
    assert.equal(stateText({ ...base, state: "running", operation: "Main.ArmStudy.Kinematics", background: true }), "$(sync~spin) checking ArmStudy.Kinematics");
    assert.equal(parseStatus({ ...base, state: "running", background: true })?.background, true);
    assert.equal(parseStatus({ ...base, background: "yes" })?.background, false);
  });

  it("puts the file name in the text and the path and counts in the tooltip", () => {
    const view = statusView({ ...base, errors: 2, warnings: 1 });
    assert.equal(view.text, "AnyScript: Arm2D.main.any $(error) 2 errors");
    assert.match(view.tooltip, /\/w\/Arm2D\.main\.any/);
    assert.match(view.tooltip, /2 errors, 1 warning/);
    assert.ok(idleView("starting").text.startsWith("AnyScript:"));
    assert.equal(unknownView("file:///w/Arm2D.main.any", true).text, "AnyScript: Arm2D.main.any");
    assert.equal(unknownView("file:///w/run.anymcr", false).text, "AnyScript: run.anymcr (not analysed)");
  });

  it("keeps the last status per main file, whatever the URI spelling", () => {
    const store = new StatusStore();
    store.update({ ...base, uri: "file:///w/AnyBody+ammr/Main.any", mainFile: "/w/AnyBody+ammr/Main.any", state: "analysing" });
    store.update({ ...base, uri: "file:///w/AnyBody%2Bammr/Main.any", mainFile: "/w/AnyBody+ammr/Main.any", errors: 4 });
    assert.equal(store.get("file:///w/AnyBody%2Bammr/Main.any")?.errors, 4);
    assert.equal(store.get("/w/AnyBody+ammr/Main.any")?.state, "ready");
    assert.equal(store.forDocument("file:///w/AnyBody%2Bammr/Body/Arm.any", ["/w/AnyBody+ammr/Main.any"])?.errors, 4);
    assert.equal(store.forDocument("file:///w/Other.any", []), undefined);
    store.clear();
    assert.equal(store.mostRecent(), undefined);
  });

  it("reads the answer of anyscript.mainFiles", () => {
    assert.deepEqual(mainFileUris({ mainFiles: [{ path: "/w/a.main.any", uri: "file:///w/a.main.any" }, { path: "/w/b.main.any" }, 3] }), [
      "file:///w/a.main.any",
      "/w/b.main.any",
    ]);
    assert.deepEqual(mainFileUris(null), []);
    assert.deepEqual(mainFileUris({ mainFiles: "x" }), []);
  });
});
