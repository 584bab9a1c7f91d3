// The model tree as the view and the pickers show it: icons per class family, references
// marked, context flags for the menus, and the flat pick list. Pure: no `vscode` import.

import type { ModelTreeNode, StudyOperation } from "./protocol";

/** The class families the tree gives their own icon. */
export type ClassFamily =
  | "folder"
  | "reference"
  | "study"
  | "segment"
  | "joint"
  | "driver"
  | "muscle"
  | "force"
  | "measure"
  | "frame"
  | "node"
  | "function"
  | "drawing"
  | "file"
  | "template"
  | "text"
  | "enum"
  | "number"
  | "array"
  | "member"
  | "object";

/** The codicon (`ThemeIcon` id) of each family. */
export const FAMILY_ICONS: Readonly<Record<ClassFamily, string>> = {
  folder: "folder",
  reference: "link",
  study: "beaker",
  segment: "package",
  joint: "plug",
  driver: "dashboard",
  muscle: "pulse",
  force: "zap",
  measure: "symbol-ruler",
  frame: "compass",
  node: "location",
  function: "symbol-function",
  drawing: "eye",
  file: "output",
  template: "symbol-snippet",
  text: "symbol-string",
  enum: "symbol-enum",
  number: "symbol-numeric",
  array: "symbol-array",
  member: "symbol-field",
  object: "symbol-object",
};

// AnyScript class names follow a naming scheme (AnyBody's class tree): the family is read from
// the name. The order matters: `AnyMuscleModel` is a muscle, `AnyKinEqSimpleDriver` a driver.
const CLASS_PATTERNS: ReadonlyArray<[RegExp, ClassFamily]> = [
  [/Study$/, "study"],
  [/^AnySeg$|Segment$/, "segment"],
  [/Joint$/, "joint"],
  [/Driver$/, "driver"],
  [/Muscle|Ligament/, "muscle"],
  [/Force|Moment|Reac/, "force"],
  [/^AnyKin/, "measure"],
  [/RefFrame$|^AnyFixedRefFrame$/, "frame"],
  [/RefNode$|Node$|ViaPoint$/, "node"],
  [/^AnyFun/, "function"],
  [/^AnyDraw|Camera/, "drawing"],
  [/File$|^AnyOperation|Operation/, "file"],
  [/^AnyString|^AnyFileVar|^AnyFolderVar/, "text"],
  [/^enum:/, "enum"],
  [/^Any(Var|Int|Float|Bool)$/, "number"],
  [/^Any(Vec|Mat|Vector|Matrix|IntArray|FloatArray|StringArray)/, "array"],
];

/** The family of a node, from its kind and class. */
export function classFamily(node: Pick<ModelTreeNode, "kind" | "class">): ClassFamily {
  if (node.kind === "reference") return "reference";
  if (node.kind === "folder" || node.class === "AnyFolder") return "folder";
  if (node.kind === "template") return "template";
  for (const [pattern, family] of CLASS_PATTERNS) {
    if (pattern.test(node.class)) return family;
  }
  return node.kind === "member" ? "member" : "object";
}

/** Whether a class is a study (its operations can run). */
export function isStudyClass(className: string): boolean {
  return /Study$/.test(className);
}

/** What the view shows for one tree element, independent of `vscode`. */
export interface TreeItemModel {
  label: string;
  description: string | undefined;
  tooltip: string;
  icon: string;
  /** Space-separated flags the `view/item/context` menus match (`node`, `study`, `operation`, `output`). */
  contextValue: string;
  collapsible: boolean;
}

/** The view's item for a model node. `hasOutput`: the last run recorded series of it. */
export function nodeItem(node: ModelTreeNode, hasChildren: boolean, hasOutput = false): TreeItemModel {
  const family = classFamily(node);
  const flags = ["node"];
  if (family === "study") flags.push("study");
  if (hasOutput) flags.push("output");
  const reference = node.kind === "reference";
  const classText = reference ? `&${node.class}` : node.class;
  const tooltipLines = [node.absoluteName, classText];
  if (node.target) tooltipLines.push(`→ ${node.target}`);
  return {
    label: node.name,
    description: reference ? `→ ${node.target ?? "?"}` : node.class,
    tooltip: tooltipLines.join("\n"),
    icon: FAMILY_ICONS[family],
    contextValue: flags.join(" "),
    collapsible: hasChildren,
  };
}

/** The short name of an operation (`InverseDynamics` of `Main.ArmStudy.InverseDynamics`). */
export function operationShortName(operation: string): string {
  const dot = operation.lastIndexOf(".");
  return dot < 0 ? operation : operation.slice(dot + 1);
}

/** The view's item for an operation listed under its study. */
export function operationItem(operation: StudyOperation): TreeItemModel {
  return {
    label: operationShortName(operation.operation),
    description: "operation",
    tooltip: `Run ${operation.operation}`,
    icon: "play",
    contextValue: "operation",
    collapsible: false,
  };
}

/** The operations of each study, by the study's absolute name, in declaration order. */
export function operationsByStudy(operations: readonly StudyOperation[]): Map<string, StudyOperation[]> {
  const byStudy = new Map<string, StudyOperation[]>();
  for (const operation of operations) {
    const list = byStudy.get(operation.study) ?? [];
    list.push(operation);
    byStudy.set(operation.study, list);
  }
  return byStudy;
}

/** Whether a series name belongs to an object (the object itself or one of its members). */
export function seriesOfObject(seriesName: string, absoluteName: string): boolean {
  return seriesName === absoluteName || seriesName.startsWith(`${absoluteName}.`);
}

/** A QuickPick entry for one object: label = short name, description = absolute name. */
export interface ObjectPickItem {
  label: string;
  description: string;
  detail: string;
  absoluteName: string;
}

/** The model's objects, depth first from `Main`, as pick entries (class, or reference target). */
export function objectPickItems(root: ModelTreeNode): ObjectPickItem[] {
  const items: ObjectPickItem[] = [];
  const seen = new Set<string>();
  // Iterative: a deep model must not overflow the stack of the extension host.
  const stack: ModelTreeNode[] = [root];
  while (stack.length > 0) {
    const node = stack.pop() as ModelTreeNode;
    if (!seen.has(node.absoluteName)) {
      seen.add(node.absoluteName);
      const detail =
        node.kind === "reference" ? `&${node.class} → ${node.target ?? "?"}` : node.class;
      items.push({ label: node.name, description: node.absoluteName, detail, absoluteName: node.absoluteName });
    }
    for (let i = node.children.length - 1; i >= 0; i--) stack.push(node.children[i] as ModelTreeNode);
  }
  return items;
}

/** Finds a node by absolute name. */
export function findNode(root: ModelTreeNode, absoluteName: string): ModelTreeNode | undefined {
  const stack: ModelTreeNode[] = [root];
  while (stack.length > 0) {
    const node = stack.pop() as ModelTreeNode;
    if (node.absoluteName === absoluteName) return node;
    // Only descend where the name can be: `Main.A.B` lies under `Main.A`.
    if (absoluteName.startsWith(`${node.absoluteName}.`)) stack.push(...node.children);
  }
  return undefined;
}

/** The chain of nodes from the root to the named one (for revealing it in the view). */
export function pathTo(root: ModelTreeNode, absoluteName: string): ModelTreeNode[] {
  const path: ModelTreeNode[] = [];
  let node: ModelTreeNode | undefined = root;
  while (node) {
    path.push(node);
    if (node.absoluteName === absoluteName) return path;
    node = node.children.find((child) => seriesOfObject(absoluteName, child.absoluteName));
  }
  return [];
}
