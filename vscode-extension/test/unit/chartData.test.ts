import * as assert from "node:assert/strict";
import {
  buildPlot,
  columnsOf,
  filterNames,
  firstSeriesChoices,
  flatten,
  outputColumns,
  plotCsv,
  seriesColumns,
  xAxisChoices,
} from "../../src/features/chart/data";
import { parseFromWebview } from "../../src/features/chart/messages";

const output = {
  "Main.ArmModel.Segs.ForeArm.r": [
    [0, 1, 2],
    [10, 11, 12],
    [20, 21, 22],
  ],
  "Main.ArmModel.Muscles.Biceps.Fm": [3, 2, 1],
  t: [0, 0.5, 1],
  "Main.ArmModel.Drivers.ElbowDriver.Pos": [[1.4], [1.2], [1.3]],
};

describe("chart data", () => {
  it("flattens vectors and matrices row-major", () => {
    assert.deepEqual(flatten([[1, 2], [3, 4]]), [1, 2, 3, 4]);
    assert.deepEqual(flatten(5), [5]);
    assert.deepEqual(flatten(null), [Number.NaN]);
  });

  it("plots one line per component of a vector series", () => {
    const columns = seriesColumns("r", output["Main.ArmModel.Segs.ForeArm.r"]);
    assert.deepEqual(columns.map((c) => c.name), ["r[0]", "r[1]", "r[2]"]);
    assert.deepEqual(columns[1]?.values, [1, 11, 21]);
    assert.deepEqual(seriesColumns("Fm", [3, 2]), [{ name: "Fm", values: [3, 2] }]);
    // A ragged step gets NaN where it has no component.
    assert.deepEqual(seriesColumns("v", [[1, 2], [3]])[1]?.values, [2, Number.NaN]);
  });

  it("puts t first and resolves a picked base name to its components", () => {
    const columns = outputColumns(output);
    assert.equal(columns[0]?.name, "t");
    assert.deepEqual(columnsOf(columns, "Main.ArmModel.Segs.ForeArm.r").map((c) => c.name), [
      "Main.ArmModel.Segs.ForeArm.r[0]",
      "Main.ArmModel.Segs.ForeArm.r[1]",
      "Main.ArmModel.Segs.ForeArm.r[2]",
    ]);
    assert.deepEqual(columnsOf(columns, "Main.ArmModel.Segs.ForeArm.r[1]").map((c) => c.name), ["Main.ArmModel.Segs.ForeArm.r[1]"]);
    assert.deepEqual(xAxisChoices(columns).slice(0, 2), ["t", "Main.ArmModel.Segs.ForeArm.r[0]"]);
  });

  it("plots against t by default", () => {
    const plot = buildPlot(outputColumns(output), ["Main.ArmModel.Muscles.Biceps.Fm"], "t");
    assert.deepEqual(plot, { xName: "t", x: [0, 0.5, 1], series: [{ name: "Main.ArmModel.Muscles.Biceps.Fm", values: [3, 2, 1] }] });
  });

  it("plots against another series, sorted by it", () => {
    const plot = buildPlot(
      outputColumns(output),
      ["Main.ArmModel.Muscles.Biceps.Fm", "Main.ArmModel.Muscles.Biceps.Fm"],
      "Main.ArmModel.Drivers.ElbowDriver.Pos[0]",
    );
    assert.equal(plot.xName, "Main.ArmModel.Drivers.ElbowDriver.Pos[0]");
    assert.deepEqual(plot.x, [1.2, 1.3, 1.4]);
    assert.deepEqual(plot.series, [{ name: "Main.ArmModel.Muscles.Biceps.Fm", values: [2, 1, 3] }]);
  });

  it("falls back to t for an unknown x axis", () => {
    assert.equal(buildPlot(outputColumns(output), [], "Main.Gone").xName, "t");
  });

  it("exports the plotted series as CSV with a header of names", () => {
    const plot = buildPlot(outputColumns(output), ["Main.ArmModel.Segs.ForeArm.r", "Main.ArmModel.Muscles.Biceps.Fm"], "t");
    assert.equal(
      plotCsv(plot),
      [
        "t,Main.ArmModel.Segs.ForeArm.r[0],Main.ArmModel.Segs.ForeArm.r[1],Main.ArmModel.Segs.ForeArm.r[2],Main.ArmModel.Muscles.Biceps.Fm",
        "0,0,1,2,3",
        "0.5,10,11,12,2",
        "1,20,21,22,1",
        "",
      ].join("\n"),
    );
    assert.equal(plotCsv({ xName: "t", x: [0], series: [{ name: 'a,"b"', values: [Number.NaN] }] }), 't,"a,""b"""\n0,\n');
  });

  it("filters names by every word, in any case", () => {
    const names = ["Main.ArmModel.Muscles.Biceps.Fm", "Main.ArmModel.Muscles.Deltoid.Fm", "Main.ArmStudy.MaxMuscleActivity"];
    assert.deepEqual(filterNames(names, "biceps fm"), ["Main.ArmModel.Muscles.Biceps.Fm"]);
    assert.deepEqual(filterNames(names, "  "), names);
  });
});

describe("chart first series", () => {
  it("offers the peak muscle activity and muscle forces first, never t", () => {
    assert.deepEqual(
      firstSeriesChoices(["t", "Main.M.Drivers.D.Pos", "Main.M.Muscles.B.Fm", "Main.S.MaxMuscleActivity", "Main.M.Muscles.A.Fm"]),
      ["Main.S.MaxMuscleActivity", "Main.M.Muscles.B.Fm", "Main.M.Muscles.A.Fm", "Main.M.Drivers.D.Pos"],
    );
  });
});

describe("chart messages", () => {
  it("accepts the webview's messages and rejects anything else", () => {
    assert.deepEqual(parseFromWebview({ type: "select", picked: ["a"], x: "t" }), { type: "select", picked: ["a"], x: "t" });
    assert.equal(parseFromWebview({ type: "select", picked: [1], x: "t" }), undefined);
    assert.equal(parseFromWebview({ type: "exportPng", dataUrl: "javascript:alert(1)" }), undefined);
    assert.deepEqual(parseFromWebview({ type: "exportCsv" }), { type: "exportCsv" });
    assert.equal(parseFromWebview("ready"), undefined);
    assert.equal(parseFromWebview({ type: "other" }), undefined);
  });
});
