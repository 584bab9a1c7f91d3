// The "AnyScript Model" view: the model tree of the active editor's model, with class icons,
// references marked, each study's operations under it, and a click revealing the declaration.

import * as vscode from "vscode";
import type { Features } from "./context";
import type { ModelTreeNode, Range, StudyOperation } from "./protocol";
import {
  findNode,
  isStudyClass,
  nodeItem,
  operationItem,
  operationsByStudy,
  pathTo,
  seriesOfObject,
  type TreeItemModel,
} from "./treeModel";

/** An element of the view: a model node, or an operation listed under its study. */
export type ModelTreeElement =
  | { type: "node"; node: ModelTreeNode; parent: ModelTreeElement | undefined }
  | { type: "operation"; operation: StudyOperation; parent: ModelTreeElement };

/** The command a click on an element runs: reveal its declaration. */
export const REVEAL_DECLARATION = "anyscript.modelTree.openDeclaration";

/** How long analyses must stop arriving before the view asks for the tree again. */
const REFRESH_DEBOUNCE_MS = 400;

function toRange(range: Range): vscode.Range {
  return new vscode.Range(range.start.line, range.start.character, range.end.line, range.end.character);
}

/** Opens an element's declaration (a click, or `anyscript.modelTree.openDeclaration`). */
export async function openDeclaration(uri: string | null | undefined, range: Range | null | undefined): Promise<void> {
  if (!uri) {
    void vscode.window.showInformationMessage("AnyScript: this object has no declaration in a file (a built-in).");
    return;
  }
  const options: vscode.TextDocumentShowOptions = { preserveFocus: false };
  if (range) options.selection = toRange(range);
  await vscode.window.showTextDocument(vscode.Uri.parse(uri), options);
}

function treeItem(model: TreeItemModel, expanded: boolean): vscode.TreeItem {
  const state = model.collapsible
    ? expanded
      ? vscode.TreeItemCollapsibleState.Expanded
      : vscode.TreeItemCollapsibleState.Collapsed
    : vscode.TreeItemCollapsibleState.None;
  const item = new vscode.TreeItem(model.label, state);
  item.description = model.description;
  item.tooltip = model.tooltip;
  item.iconPath = new vscode.ThemeIcon(model.icon);
  item.contextValue = model.contextValue;
  // Screen readers (and UI tests) get the name and the class or target, not only the tooltip.
  item.accessibilityInformation = { label: [model.label, model.description].filter(Boolean).join(", ") };
  return item;
}

/** The view's data: one model tree, fetched for the tracked document. */
export class ModelTreeProvider implements vscode.TreeDataProvider<ModelTreeElement>, vscode.Disposable {
  private root: ModelTreeElement | undefined;
  private operations = new Map<string, StudyOperation[]>();
  private outputNames: string[] = [];
  private timer: ReturnType<typeof setTimeout> | undefined;
  /** Whether the view is on screen; a hidden view only notes that it must fetch again. */
  private visible = false;
  private stale = true;
  private readonly changed = new vscode.EventEmitter<ModelTreeElement | undefined>();
  readonly onDidChangeTreeData = this.changed.event;

  constructor(private readonly features: Features) {}

  /** Fetches the tree again after a quiet period (analyses come in bursts while typing). */
  scheduleRefresh(): void {
    if (!this.visible) {
      // The tree of a large model is big: nobody looks, so nothing is fetched.
      this.stale = true;
      return;
    }
    if (this.timer) clearTimeout(this.timer);
    this.timer = setTimeout(() => void this.refresh(), REFRESH_DEBOUNCE_MS);
  }

  /** Follows the view's visibility; shown again after changes, it fetches the tree. */
  setVisible(visible: boolean): void {
    this.visible = visible;
    if (visible && this.stale) void this.refresh();
  }

  /** The names of the series the last run recorded (marks output nodes for "Show in Chart"). */
  setOutputNames(names: string[]): void {
    this.outputNames = names;
    this.changed.fire(undefined);
  }

  /** Fetches the tree of the tracked document's model now. */
  async refresh(): Promise<void> {
    const uri = this.features.modelDocument();
    if (!uri) return;
    this.stale = false;
    try {
      const [tree, operations] = await Promise.all([
        this.features.server.modelTree(uri.toString()),
        this.features.server.operations(uri.toString()).catch(() => [] as StudyOperation[]),
      ]);
      this.root = tree ? { type: "node", node: tree, parent: undefined } : undefined;
      this.operations = operationsByStudy(operations);
    } catch {
      // A server that is restarting answers nothing: keep the last tree until it is back.
      return;
    }
    this.changed.fire(undefined);
  }

  getTreeItem(element: ModelTreeElement): vscode.TreeItem {
    if (element.type === "operation") {
      const item = treeItem(operationItem(element.operation), false);
      item.command = { title: "Run", command: "anyscript.runOperationPick", arguments: [element.operation.operation] };
      return item;
    }
    const node = element.node;
    const hasOperations = isStudyClass(node.class) && (this.operations.get(node.absoluteName)?.length ?? 0) > 0;
    const hasOutput = this.outputNames.some((name) => seriesOfObject(name, node.absoluteName));
    const item = treeItem(nodeItem(node, node.children.length > 0 || hasOperations, hasOutput), element.parent === undefined);
    item.id = node.absoluteName;
    if (node.uri) {
      item.command = { title: "Reveal Declaration", command: REVEAL_DECLARATION, arguments: [node.uri, node.range] };
    }
    return item;
  }

  getChildren(element?: ModelTreeElement): ModelTreeElement[] {
    if (!element) return this.root ? [this.root] : [];
    if (element.type === "operation") return [];
    const operations: ModelTreeElement[] = (this.operations.get(element.node.absoluteName) ?? []).map((operation) => ({
      type: "operation",
      operation,
      parent: element,
    }));
    const seen = new Set<string>();
    const children: ModelTreeElement[] = [];
    for (const node of element.node.children) {
      // Tree item ids must be unique; a name seen twice (re-opened) shows once.
      if (seen.has(node.absoluteName)) continue;
      seen.add(node.absoluteName);
      children.push({ type: "node", node, parent: element });
    }
    return [...operations, ...children];
  }

  getParent(element: ModelTreeElement): ModelTreeElement | undefined {
    return element.parent;
  }

  /** The element of an absolute name (built along its path, for `reveal`). */
  elementOf(absoluteName: string): ModelTreeElement | undefined {
    if (!this.root || this.root.type !== "node" || !findNode(this.root.node, absoluteName)) return undefined;
    let element: ModelTreeElement | undefined;
    for (const node of pathTo(this.root.node, absoluteName)) {
      element = element ? { type: "node", node, parent: element } : this.root;
    }
    return element;
  }

  dispose(): void {
    if (this.timer) clearTimeout(this.timer);
    this.changed.dispose();
  }
}

/** The absolute name a command argument stands for (a tree element, or a string). */
export function elementName(argument: unknown): string | undefined {
  if (typeof argument === "string") return argument;
  const element = argument as Partial<ModelTreeElement> | undefined;
  if (element?.type === "node") return element.node?.absoluteName;
  if (element?.type === "operation") return element.operation?.operation;
  return undefined;
}

/** Registers the view, its refresh and reveal commands, and the click. */
export function registerModelTree(features: Features, onAnalysis: vscode.Event<unknown>): vscode.Disposable[] {
  const provider = new ModelTreeProvider(features);
  const view = vscode.window.createTreeView("anyscript.modelTree", { treeDataProvider: provider, showCollapseAll: true });
  const reveal = async (): Promise<void> => {
    const editor = vscode.window.activeTextEditor;
    if (!editor || editor.document.languageId !== "anyscript") return;
    const name = await features.server.objectName(editor.document.uri.toString(), editor.selection.active).catch(() => null);
    if (!name) {
      void vscode.window.showInformationMessage("AnyScript: no object at the cursor.");
      return;
    }
    if (!provider.elementOf(name)) await provider.refresh();
    const element = provider.elementOf(name);
    if (element) await view.reveal(element, { select: true, focus: true, expand: true });
  };
  provider.setVisible(view.visible);
  return [
    provider,
    view,
    view.onDidChangeVisibility((event) => provider.setVisible(event.visible)),
    onAnalysis(() => provider.scheduleRefresh()),
    vscode.workspace.onDidSaveTextDocument((document) => {
      if (document.languageId === "anyscript") provider.scheduleRefresh();
    }),
    vscode.commands.registerCommand("anyscript.modelTree.refresh", () => provider.refresh()),
    vscode.commands.registerCommand("anyscript.modelTree.reveal", reveal),
    vscode.commands.registerCommand(REVEAL_DECLARATION, (uri: string, range: Range | null) => openDeclaration(uri, range)),
    features.middleware.onDidRun(async (run) => {
      const names = await features.server.outputNames(run.uri, run.operation).catch(() => null);
      provider.setOutputNames(names ?? []);
    }),
  ];
}
