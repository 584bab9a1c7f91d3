// Run Operation (a pick of the studies' operations; the server shows the progress) and Show
// Mechanical System Information (a read-only document with AnyBody's text).

import * as vscode from "vscode";
import { requireModelDocument, reportError, type Features } from "./context";
import { INFO_SCHEME, infoUri, informationText, parseInfoQuery, studyAt } from "./information";
import { operationPickItems, runOutcome } from "./runOutcome";
import type { StudyOperation } from "./protocol";

async function operationsOf(features: Features, uri: vscode.Uri): Promise<StudyOperation[] | undefined> {
  const operations = await features.server.operations(uri.toString());
  if (operations.length === 0) {
    void vscode.window.showInformationMessage("AnyScript: the model has no study with operations to run.");
    return undefined;
  }
  return operations;
}

/** Lets the user pick one of the model's operations (of one study, when `study` is given). */
export async function pickOperation(
  features: Features,
  uri: vscode.Uri,
  title: string,
  study?: string,
): Promise<string | undefined> {
  const all = await operationsOf(features, uri);
  if (!all) return undefined;
  const operations = study ? all.filter((op) => op.study === study) : all;
  const picked = await vscode.window.showQuickPick(operationPickItems(operations.length > 0 ? operations : all), {
    title,
    placeHolder: "Pick an operation of a study",
    matchOnDescription: true,
  });
  return picked?.operation;
}

/** Shows a run's outcome: a notification, or a modal with the errors when it failed. */
async function showOutcome(operation: string, answer: Parameters<typeof runOutcome>[1]): Promise<void> {
  const outcome = runOutcome(operation, answer);
  if (outcome.severity === "error") {
    await vscode.window.showErrorMessage(outcome.message, { modal: true, detail: outcome.detail });
  } else if (outcome.severity === "warning") {
    void vscode.window.showWarningMessage(outcome.message);
  } else {
    void vscode.window.showInformationMessage(outcome.message);
  }
}

/**
 * `anyscript.runOperationPick [operation | {operation} | tree element]`: runs an operation, or
 * one picked from the model's (from a study's, for a study's tree node).
 */
export async function runOperationPick(features: Features, argument?: unknown): Promise<void> {
  const uri = requireModelDocument(features);
  if (!uri) return;
  try {
    const study = studyNodeName(argument);
    const given = study === undefined ? operationArgument(argument) : undefined;
    const operation = given ?? (await pickOperation(features, uri, "AnyScript: Run Operation", study));
    if (!operation) return;
    const answer = await features.server.runOperation(uri.toString(), operation);
    features.middleware.ran({ uri: uri.toString(), operation }, answer);
    await showOutcome(operation, answer);
  } catch (error) {
    reportError("Run Operation", error);
  }
}

/** The study a tree node argument stands for. */
function studyNodeName(argument: unknown): string | undefined {
  const element = argument as { type?: unknown; node?: { absoluteName?: unknown } } | undefined;
  return element?.type === "node" && typeof element.node?.absoluteName === "string" ? element.node.absoluteName : undefined;
}

/** The operation a command argument names (a string, `{operation}`, or an operation's tree element). */
export function operationArgument(argument: unknown): string | undefined {
  if (typeof argument === "string") return argument;
  if (argument && typeof argument === "object" && "operation" in argument) {
    const operation = (argument as { operation: unknown }).operation;
    if (typeof operation === "string") return operation;
    if (operation && typeof operation === "object" && "operation" in operation) {
      const inner = (operation as { operation: unknown }).operation;
      return typeof inner === "string" ? inner : undefined;
    }
  }
  return undefined;
}

/** Serves the `anyscript-info:` documents from the server's `anyscript.modelInformation`. */
export class InformationProvider implements vscode.TextDocumentContentProvider, vscode.Disposable {
  private readonly changed = new vscode.EventEmitter<vscode.Uri>();
  /** Fires for the open information documents after an analysis (their counts may differ). */
  readonly onDidChange = this.changed.event;

  constructor(private readonly features: Features) {}

  /** Asks VS Code to fetch the open information documents again. */
  refreshOpen(): void {
    for (const document of vscode.workspace.textDocuments) {
      if (document.uri.scheme === INFO_SCHEME) this.changed.fire(document.uri);
    }
  }

  dispose(): void {
    this.changed.dispose();
  }

  async provideTextDocumentContent(uri: vscode.Uri): Promise<string> {
    const request = parseInfoQuery(uri.query);
    if (!request) return "Not an AnyScript information document.\n";
    try {
      const info = await this.features.server.modelInformation(request.uri, request.study);
      return informationText(request.study, info);
    } catch (error) {
      return `${request.study}: the server could not answer (${error instanceof Error ? error.message : String(error)}).\n`;
    }
  }
}

/** `anyscript.showModelInformation [study | {study}]`: the study at the cursor, or a pick. */
export async function showModelInformation(features: Features, argument?: unknown): Promise<void> {
  const uri = requireModelDocument(features);
  if (!uri) return;
  try {
    let study = studyArgument(argument);
    if (!study) {
      const operations = await operationsOf(features, uri);
      if (!operations) return;
      const studies = [...new Set(operations.map((op) => op.study))];
      const editor = vscode.window.activeTextEditor;
      const here =
        editor && editor.document.uri.toString() === uri.toString()
          ? await features.server.objectName(uri.toString(), editor.selection.active).catch(() => null)
          : null;
      study = studyAt(here, studies) ?? (studies.length === 1 ? studies[0] : undefined);
      study ??= await vscode.window.showQuickPick(studies, { title: "AnyScript: Show Mechanical System Information" });
    }
    if (!study) return;
    const { path, query } = infoUri({ uri: uri.toString(), study });
    const document = await vscode.workspace.openTextDocument(vscode.Uri.from({ scheme: INFO_SCHEME, path, query }));
    await vscode.window.showTextDocument(document, { preview: true, viewColumn: vscode.ViewColumn.Beside });
  } catch (error) {
    reportError("Show Mechanical System Information", error);
  }
}

/** The study a command argument names (a string, `{study}`, or a tree element of a study). */
export function studyArgument(argument: unknown): string | undefined {
  if (typeof argument === "string") return argument;
  if (argument && typeof argument === "object") {
    if ("study" in argument && typeof (argument as { study: unknown }).study === "string") {
      return (argument as { study: string }).study;
    }
    if ("node" in argument) {
      const node = (argument as { node: { absoluteName?: unknown } }).node;
      return typeof node?.absoluteName === "string" ? node.absoluteName : undefined;
    }
  }
  return undefined;
}
