// What the feature modules share: the server's commands and where the active model is.

import * as vscode from "vscode";
import type { ServerCommands } from "./protocol";
import type { FeatureMiddleware } from "./middleware";

/** The shared state of the features. */
export interface Features {
  server: ServerCommands;
  middleware: FeatureMiddleware;
  /** The last AnyScript document the user had active (the view and pickers act on its model). */
  modelDocument(): vscode.Uri | undefined;
}

/** Whether a document is an AnyScript source the server analyses. */
export function isAnyScript(document: vscode.TextDocument): boolean {
  return document.languageId === "anyscript" && document.uri.scheme === "file";
}

/** Tracks the last active AnyScript editor's document. */
export class ModelDocumentTracker implements vscode.Disposable {
  private current: vscode.Uri | undefined;
  private readonly subscription: vscode.Disposable;
  private readonly emitter = new vscode.EventEmitter<vscode.Uri>();
  /** Fires when the tracked document changes to another one. */
  readonly onDidChange = this.emitter.event;

  constructor() {
    this.update(vscode.window.activeTextEditor);
    this.subscription = vscode.window.onDidChangeActiveTextEditor((editor) => this.update(editor));
  }

  private update(editor: vscode.TextEditor | undefined): void {
    if (editor && isAnyScript(editor.document)) {
      const changed = this.current?.toString() !== editor.document.uri.toString();
      this.current = editor.document.uri;
      if (changed) this.emitter.fire(editor.document.uri);
    }
  }

  /** The tracked document: the last active AnyScript editor's, else any open AnyScript file. */
  get uri(): vscode.Uri | undefined {
    // Before any AnyScript editor was active (a restored window, the view opened first), an open
    // AnyScript document still names the model.
    return this.current ?? vscode.workspace.textDocuments.find(isAnyScript)?.uri;
  }

  dispose(): void {
    this.subscription.dispose();
    this.emitter.dispose();
  }
}

/** The tracked document, or a warning saying an AnyScript file must be open. */
export function requireModelDocument(features: Features): vscode.Uri | undefined {
  const uri = features.modelDocument();
  if (!uri) void vscode.window.showWarningMessage("AnyScript: open an AnyScript (.any) file of the model first.");
  return uri;
}

/** Shows a server failure (an error answer or a server that is not running) without throwing. */
export function reportError(what: string, error: unknown): void {
  const text = error instanceof Error ? error.message : String(error);
  void vscode.window.showErrorMessage(`AnyScript: ${what}: ${text}`);
}
