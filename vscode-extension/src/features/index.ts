/**
 * The extension's commands and views beyond the core (model tree, runs, chart, object names).
 * This placeholder registers nothing; the features land here.
 */
import type * as vscode from "vscode";
import type { LanguageClient } from "vscode-languageclient/node";

/** Registers the feature commands and views on a started client. */
export function registerFeatures(_context: vscode.ExtensionContext, _client: LanguageClient): void {
  // Nothing yet.
}
