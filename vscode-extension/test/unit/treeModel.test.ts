import * as assert from "node:assert/strict";
import type { ModelTreeNode } from "../../src/features/protocol";
import {
  classFamily,
  findNode,
  FAMILY_ICONS,
  nodeItem,
  objectPickItems,
  operationItem,
  operationsByStudy,
  pathTo,
  seriesOfObject,
} from "../../src/features/treeModel";

function node(absoluteName: string, cls: string, kind: string, children: ModelTreeNode[] = [], target?: string): ModelTreeNode {
  const name = absoluteName.split(".").pop() as string;
  const base = { name, class: cls, absoluteName, kind, uri: "file:///m/Arm.main.any", range: null, children };
  return target ? { ...base, target } : base;
}

const elbowNode = node("Main.ArmModel.Segs.UpperArm.ElbowNode", "AnyRefNode", "object");
const upperArm = node("Main.ArmModel.Segs.UpperArm", "AnySeg", "object", [
  node("Main.ArmModel.Segs.UpperArm.Mass", "AnyVar", "member"),
  elbowNode,
]);
const jointRef = node("Main.ArmModel.Jnts.Elbow.Upper", "AnyRefNode", "reference", [], "Main.ArmModel.Segs.UpperArm.ElbowNode");
const tree = node("Main", "AnyFolder", "folder", [
  node("Main.ArmModel", "AnyFolder", "folder", [
    node("Main.ArmModel.Segs", "AnyFolder", "folder", [upperArm]),
    node("Main.ArmModel.Jnts", "AnyFolder", "folder", [node("Main.ArmModel.Jnts.Elbow", "AnyRevoluteJoint", "object", [jointRef])]),
  ]),
  node("Main.ArmStudy", "AnyBodyStudy", "object"),
]);

describe("model tree items", () => {
  it("gives each class family its icon", () => {
    const icon = (cls: string, kind = "object"): string => FAMILY_ICONS[classFamily({ class: cls, kind })];
    assert.equal(icon("AnyFolder", "folder"), "folder");
    assert.equal(icon("AnySeg"), "package");
    assert.equal(icon("AnyRevoluteJoint"), "plug");
    assert.equal(icon("AnySphericalJoint"), "plug");
    assert.equal(icon("AnyKinEqSimpleDriver"), "dashboard");
    assert.equal(icon("AnyMuscleModel"), "pulse");
    assert.equal(icon("AnyMuscleViaPoint"), "pulse");
    assert.equal(icon("AnyBodyStudy"), "beaker");
    assert.equal(icon("AnyFixedRefFrame"), "compass");
    assert.equal(icon("AnyRefNode"), "location");
    assert.equal(icon("AnyVar", "member"), "symbol-numeric");
    assert.equal(icon("AnyVec3", "member"), "symbol-array");
    assert.equal(icon("AnyString", "value"), "symbol-string");
    assert.equal(icon("AnyFunInterpol"), "symbol-function");
    assert.equal(icon("AnyReacForce", "member"), "zap");
    assert.equal(icon("AnyKinLinear"), "symbol-ruler");
    assert.equal(icon("enum:Axis", "member"), "symbol-enum");
    assert.equal(icon("MyTemplateClass"), "symbol-object");
    assert.equal(icon("AnyRefNode", "reference"), "link");
  });

  it("marks references with their target", () => {
    const item = nodeItem(jointRef, false);
    assert.equal(item.label, "Upper");
    assert.equal(item.description, "→ Main.ArmModel.Segs.UpperArm.ElbowNode");
    assert.equal(item.icon, "link");
    assert.match(item.tooltip, /&AnyRefNode/);
    assert.match(item.tooltip, /→ Main\.ArmModel\.Segs\.UpperArm\.ElbowNode/);
  });

  it("flags studies and output nodes for the context menus", () => {
    assert.equal(nodeItem(node("Main.ArmStudy", "AnyBodyStudy", "object"), true).contextValue, "node study");
    assert.equal(nodeItem(upperArm, true, true).contextValue, "node output");
    assert.equal(nodeItem(upperArm, true).description, "AnySeg");
    assert.equal(nodeItem(upperArm, true).collapsible, true);
  });

  it("lists operations under their study", () => {
    const ops = [
      { study: "Main.ArmStudy", class: "AnyBodyStudy", operation: "Main.ArmStudy.InitialConditions" },
      { study: "Main.ArmStudy", class: "AnyBodyStudy", operation: "Main.ArmStudy.InverseDynamics" },
      { study: "Main.Calib", class: "AnyBodyCalibrationStudy", operation: "Main.Calib.Kinematics" },
    ];
    const byStudy = operationsByStudy(ops);
    assert.deepEqual(byStudy.get("Main.ArmStudy")?.map((op) => op.operation), [
      "Main.ArmStudy.InitialConditions",
      "Main.ArmStudy.InverseDynamics",
    ]);
    const item = operationItem(ops[1] as (typeof ops)[number]);
    assert.equal(item.label, "InverseDynamics");
    assert.equal(item.contextValue, "operation");
    assert.equal(item.icon, "play");
  });

  it("finds nodes and the path to them", () => {
    assert.equal(findNode(tree, "Main.ArmModel.Segs.UpperArm.ElbowNode"), elbowNode);
    assert.equal(findNode(tree, "Main.ArmModel.Segs.Nothing"), undefined);
    assert.deepEqual(
      pathTo(tree, "Main.ArmModel.Segs.UpperArm").map((n) => n.name),
      ["Main", "ArmModel", "Segs", "UpperArm"],
    );
    assert.deepEqual(pathTo(tree, "Main.Nope"), []);
  });

  it("tells which series belong to an object", () => {
    assert.equal(seriesOfObject("Main.ArmModel.Segs.UpperArm.r", "Main.ArmModel.Segs.UpperArm"), true);
    assert.equal(seriesOfObject("Main.ArmModel.Segs.UpperArmX.r", "Main.ArmModel.Segs.UpperArm"), false);
    assert.equal(seriesOfObject("Main.ArmStudy.MaxMuscleActivity", "Main.ArmStudy.MaxMuscleActivity"), true);
  });
});

describe("Insert Object Name pick items", () => {
  it("labels with the short name, describes with the absolute name, details the class", () => {
    const items = objectPickItems(tree);
    const elbow = items.find((item) => item.absoluteName === "Main.ArmModel.Segs.UpperArm.ElbowNode");
    assert.deepEqual(elbow, {
      label: "ElbowNode",
      description: "Main.ArmModel.Segs.UpperArm.ElbowNode",
      detail: "AnyRefNode",
      absoluteName: "Main.ArmModel.Segs.UpperArm.ElbowNode",
    });
    const ref = items.find((item) => item.absoluteName === "Main.ArmModel.Jnts.Elbow.Upper");
    assert.equal(ref?.detail, "&AnyRefNode → Main.ArmModel.Segs.UpperArm.ElbowNode");
  });

  it("lists every object once, depth first in model order", () => {
    const names = objectPickItems(tree).map((item) => item.absoluteName);
    assert.deepEqual(names, [
      "Main",
      "Main.ArmModel",
      "Main.ArmModel.Segs",
      "Main.ArmModel.Segs.UpperArm",
      "Main.ArmModel.Segs.UpperArm.Mass",
      "Main.ArmModel.Segs.UpperArm.ElbowNode",
      "Main.ArmModel.Jnts",
      "Main.ArmModel.Jnts.Elbow",
      "Main.ArmModel.Jnts.Elbow.Upper",
      "Main.ArmStudy",
    ]);
    const twice = node("Main", "AnyFolder", "folder", [upperArm, upperArm]);
    assert.equal(objectPickItems(twice).filter((item) => item.label === "UpperArm").length, 1);
  });

  it("does not overflow on a very deep model", () => {
    let deep = node("Main", "AnyFolder", "folder");
    const root = deep;
    // Short unique names: the depth is what matters, not the length of the names.
    for (let i = 0; i < 20000; i++) {
      const child = node(`Main.F${i}`, "AnyFolder", "folder");
      deep.children.push(child);
      deep = child;
    }
    assert.equal(objectPickItems(root).length, 20001);
  });
});
