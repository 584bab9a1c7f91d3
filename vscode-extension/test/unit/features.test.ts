import * as assert from "node:assert/strict";
import { infoUri, informationText, parseInfoQuery, studyAt } from "../../src/features/information";
import { mainFilePickItems, mainFilesSetting } from "../../src/features/mainFilesModel";
import { isRunToken, PercentageTracker } from "../../src/features/progressModel";
import { ServerCommands } from "../../src/features/protocol";
import { operationPickItems, runOutcome } from "../../src/features/runOutcome";

describe("run outcome", () => {
  it("tells steps and time of a run that went well", () => {
    const outcome = runOutcome("Main.ArmStudy.InverseDynamics", {
      status: "ok",
      steps: 20,
      elapsed_ms: 26.07,
      messages: [],
      max_muscle_activity: 0.3103,
    });
    assert.deepEqual(outcome, {
      severity: "info",
      message: "Main.ArmStudy.InverseDynamics: 20 steps in 26 ms · max muscle activity 0.310",
      detail: undefined,
    });
  });

  it("puts the errors of a failed run in the detail", () => {
    const outcome = runOutcome("Main.S.Kinematics", {
      status: "failed",
      steps: 3,
      elapsed_ms: 1500,
      messages: [
        { severity: "warning", code: null, text: "w", rendered: "WARNING : w" },
        { severity: "error", code: "OBJ1", text: "Kinematic analysis failed", rendered: "ERROR(OBJ1): Kinematic analysis failed" },
      ],
      max_muscle_activity: null,
    });
    assert.equal(outcome.severity, "error");
    assert.equal(outcome.message, "Main.S.Kinematics failed after 3 steps");
    assert.equal(outcome.detail, "ERROR(OBJ1): Kinematic analysis failed");
  });

  it("reads a cancel and a missing answer", () => {
    const cancelled = runOutcome("Main.S.Kinematics", { status: "cancelled", steps: 1, elapsed_ms: 2, messages: [], max_muscle_activity: null });
    assert.equal(cancelled.message, "Main.S.Kinematics: cancelled after 1 step");
    assert.equal(runOutcome("Main.S.Kinematics", null).severity, "error");
  });

  it("lists operations with their study", () => {
    assert.deepEqual(operationPickItems([{ study: "Main.ArmStudy", class: "AnyBodyStudy", operation: "Main.ArmStudy.Kinematics" }]), [
      { label: "Kinematics", description: "Main.ArmStudy", detail: "AnyBodyStudy", operation: "Main.ArmStudy.Kinematics" },
    ]);
  });
});

describe("Mechanical System Information documents", () => {
  it("round-trips the document's request through its URI", () => {
    const request = { uri: "file:///c%3A/W/AnyBody%2Bammr/Main.any", study: "Main.ArmStudy" };
    const { path, query } = infoUri(request);
    assert.equal(path, "/Main.ArmStudy.txt");
    assert.deepEqual(parseInfoQuery(query), request);
    assert.equal(parseInfoQuery("uri=x"), undefined);
  });

  it("shows the server's text, or a plain rendering of an older answer", () => {
    assert.equal(informationText("Main.S", { study: "Main.S", text: "Mechanical System Information\n" }), "Mechanical System Information\n");
    assert.match(informationText("Main.S", { study: "Main.S", dof: 12 }), /"dof": 12/);
    assert.match(informationText("Main.S", null), /no Mechanical System Information/);
  });

  it("finds the innermost study around a name", () => {
    const studies = ["Main.Study", "Main.Study.Inner", "Main.Other"];
    assert.equal(studyAt("Main.Study.Inner.tEnd", studies), "Main.Study.Inner");
    assert.equal(studyAt("Main.Study", studies), "Main.Study");
    assert.equal(studyAt("Main.StudyX", studies), undefined);
    assert.equal(studyAt(null, studies), undefined);
  });
});

describe("main files", () => {
  it("keeps a workspace file relative with forward slashes, others absolute", () => {
    assert.equal(mainFilesSetting("/w/arm/Model/Arm.main.any", ["/w/arm"], "/"), "Model/Arm.main.any");
    assert.equal(mainFilesSetting("C:\\W\\Arm\\Model\\Arm.main.any", ["c:\\w\\arm\\"], "\\"), "Model/Arm.main.any");
    assert.equal(mainFilesSetting("/other/Arm.main.any", ["/w/arm"], "/"), "/other/Arm.main.any");
    assert.equal(mainFilesSetting("/w/armchair/A.main.any", ["/w/arm"], "/"), "/w/armchair/A.main.any");
  });

  it("lists the main file in use first and marked, then the other candidates once", () => {
    const current = [{ path: "/w/b/B.main.any", uri: "file:///w/b/B.main.any" }];
    const candidates = [{ path: "/w/a/A.main.any", uri: "file:///w/a/A.main.any" }, ...current];
    const items = mainFilePickItems(candidates, current, ["/w"], "/");
    assert.deepEqual(
      items.map((item) => [item.label, item.description, item.picked]),
      [
        ["$(check) B.main.any", "b/B.main.any", true],
        ["A.main.any", "a/A.main.any", false],
      ],
    );
  });
});

describe("run progress", () => {
  it("takes over the study runs' tokens only", () => {
    assert.equal(isRunToken("anyscript/run/3"), true);
    assert.equal(isRunToken("rust-analyzer/flycheck"), false);
    assert.equal(isRunToken(7), false);
  });

  it("turns percentages into increments", () => {
    const tracker = new PercentageTracker();
    assert.deepEqual([0, 10, 10, 55, 40, 150].map((p) => tracker.increment(p)), [0, 10, 0, 45, 0, 45]);
    assert.equal(tracker.increment(undefined), undefined);
  });
});

describe("server commands", () => {
  it("sends one argument object and types the answers", async () => {
    const sent: Array<[string, object]> = [];
    const answers: Record<string, unknown> = {
      "anyscript.objectName": 42,
      "anyscript.operations": null,
      "anyscript.outputNames": ["t", 3, "Main.S.Out"],
      "anyscript.mainFiles": { mainFiles: [{ path: "/a", uri: "file:///a" }] },
    };
    const server = new ServerCommands(async (command, argument) => {
      sent.push([command, argument]);
      return answers[command] ?? null;
    });
    assert.equal(await server.objectName("file:///a", { line: 1, character: 2 }), null);
    assert.deepEqual(await server.operations("file:///a"), []);
    assert.deepEqual(await server.outputNames("file:///a", "Main.S.Kinematics"), ["t", "Main.S.Out"]);
    assert.deepEqual(await server.mainFiles("file:///a"), { mainFiles: [{ path: "/a", uri: "file:///a" }], candidates: [] });
    await server.studyOutput("file:///a", "Main.S.Kinematics", ["x"]);
    assert.deepEqual(sent[0], ["anyscript.objectName", { uri: "file:///a", position: { line: 1, character: 2 } }]);
    assert.deepEqual(sent.at(-1), ["anyscript.studyOutput", { uri: "file:///a", operation: "Main.S.Kinematics", names: ["x"] }]);
  });
});
