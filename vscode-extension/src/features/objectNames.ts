// Insert Object Name (a fuzzy pick over the model tree, as AnyBody's tree inserts names) and
// Copy Object Name (the absolute name at the cursor to the clipboard).

import * as vscode from "vscode";
import { requireModelDocument, reportError, type Features } from "./context";
import { objectPickItems, type ObjectPickItem } from "./treeModel";

/** The absolute name at the active editor's cursor, or null. */
async function nameAtCursor(features: Features, editor: vscode.TextEditor | undefined): Promise<string | null> {
  if (!editor || editor.document.languageId !== "anyscript") return null;
  try {
    return await features.server.objectName(editor.document.uri.toString(), editor.selection.active);
  } catch {
    return null;
  }
}

/** Replaces every selection of the editor with the name (inserts at every cursor). */
async function insertAtCursors(editor: vscode.TextEditor, name: string): Promise<void> {
  await editor.edit((builder) => {
    for (const selection of editor.selections) builder.replace(selection, name);
  });
}

/** Lets the user pick an object of the model; the pick is pre-filled with `initial`. */
export async function pickObject(features: Features, uri: vscode.Uri, initial: string | null): Promise<string | undefined> {
  const tree = await features.server.modelTree(uri.toString());
  if (!tree) {
    void vscode.window.showWarningMessage("AnyScript: no analysed model holds this file.");
    return undefined;
  }
  const pick = vscode.window.createQuickPick<ObjectPickItem>();
  pick.title = "AnyScript: Insert Object Name";
  pick.placeholder = "Type part of a name, an absolute name or a class";
  pick.matchOnDescription = true;
  pick.matchOnDetail = true;
  pick.items = objectPickItems(tree);
  if (initial) pick.value = initial;
  return new Promise((resolve) => {
    pick.onDidAccept(() => {
      resolve(pick.selectedItems[0]?.absoluteName);
      pick.hide();
    });
    pick.onDidHide(() => {
      resolve(undefined);
      pick.dispose();
    });
    pick.show();
  });
}

/** `anyscript.insertObjectName [absoluteName]`: inserts a picked (or the given) name at every cursor. */
export async function insertObjectName(features: Features, absoluteName?: unknown): Promise<void> {
  const editor = vscode.window.activeTextEditor;
  try {
    let name = typeof absoluteName === "string" ? absoluteName : undefined;
    if (name === undefined) {
      const uri = editor?.document.languageId === "anyscript" ? editor.document.uri : requireModelDocument(features);
      if (!uri) return;
      name = await pickObject(features, uri, await nameAtCursor(features, editor));
    }
    if (name === undefined) return;
    // The pick may have been opened from the tree view: insert into the last text editor.
    const target = vscode.window.activeTextEditor ?? editor;
    if (!target) {
      void vscode.window.showWarningMessage("AnyScript: no editor to insert the name into.");
      return;
    }
    await insertAtCursors(target, name);
  } catch (error) {
    reportError("Insert Object Name", error);
  }
}

/** `anyscript.copyObjectName [absoluteName | {uri, position}]`: copies a name to the clipboard. */
export async function copyObjectName(features: Features, argument?: unknown): Promise<void> {
  try {
    let name: string | null = null;
    if (typeof argument === "string") {
      name = argument;
    } else if (argument && typeof argument === "object" && "uri" in argument && "position" in argument) {
      const { uri, position } = argument as { uri: string; position: vscode.Position };
      name = await features.server.objectName(uri, position);
    } else {
      name = await nameAtCursor(features, vscode.window.activeTextEditor);
    }
    if (!name) {
      void vscode.window.showInformationMessage("AnyScript: no object name at the cursor.");
      return;
    }
    await vscode.env.clipboard.writeText(name);
    vscode.window.setStatusBarMessage(`$(clippy) Copied ${name}`, 4000);
  } catch (error) {
    reportError("Copy Object Name", error);
  }
}
