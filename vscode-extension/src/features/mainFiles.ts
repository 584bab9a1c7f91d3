// Go to Main File (the main file the status shows for the active document) and Select Main
// File (a pick over the workspace's main files, kept in the workspace setting).

import * as path from "node:path";
import * as vscode from "vscode";
import { requireModelDocument, reportError, type Features } from "./context";
import { mainFilePickItems, mainFilesSetting } from "./mainFilesModel";

/** `anyscript.goToMainFile`: opens the first main file of the active document's model. */
export async function goToMainFile(features: Features): Promise<void> {
  const uri = requireModelDocument(features);
  if (!uri) return;
  try {
    const { mainFiles } = await features.server.mainFiles(uri.toString());
    const first = mainFiles[0];
    if (!first) {
      void vscode.window.showInformationMessage("AnyScript: no main file holds this file. Use \"AnyScript: Select Main File\".");
      return;
    }
    await vscode.window.showTextDocument(vscode.Uri.parse(first.uri));
  } catch (error) {
    reportError("Go to Main File", error);
  }
}

/** `anyscript.selectMainFile`: picks a main file and writes `anyscript.mainFiles` for the workspace. */
export async function selectMainFile(features: Features): Promise<void> {
  const uri = features.modelDocument() ?? vscode.workspace.workspaceFolders?.[0]?.uri;
  if (!uri) {
    requireModelDocument(features);
    return;
  }
  try {
    const { mainFiles, candidates } = await features.server.mainFiles(uri.toString());
    const folders = (vscode.workspace.workspaceFolders ?? []).map((folder) => folder.uri.fsPath);
    const items = mainFilePickItems(candidates ?? [], mainFiles, folders, path.sep);
    if (items.length === 0) {
      void vscode.window.showInformationMessage("AnyScript: no main file (*.main.any, or a file with `Main = {`) in the workspace.");
      return;
    }
    const picked = await vscode.window.showQuickPick(items, {
      title: "AnyScript: Select Main File",
      placeHolder: "The model to analyse (kept in the workspace setting anyscript.mainFiles)",
      matchOnDescription: true,
    });
    if (!picked) return;
    // Relative paths in the setting resolve against the first workspace folder.
    const setting = mainFilesSetting(picked.path, folders.slice(0, 1), path.sep);
    await vscode.workspace
      .getConfiguration("anyscript")
      .update("mainFiles", [setting], vscode.workspace.workspaceFolders ? vscode.ConfigurationTarget.Workspace : vscode.ConfigurationTarget.Global);
    vscode.window.setStatusBarMessage(`$(check) AnyScript main file: ${picked.label}`, 4000);
  } catch (error) {
    reportError("Select Main File", error);
  }
}
