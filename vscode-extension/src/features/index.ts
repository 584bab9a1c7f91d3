// The extension's commands and views beyond the core: object names, study runs, Mechanical
// System Information, main files, the model tree view and the chart.

import * as vscode from "vscode";
import { ExecuteCommandRequest, type LanguageClient } from "vscode-languageclient/node";
import { ChartPanel } from "./chart/panel";
import { showChart } from "./chart/command";
import { ModelDocumentTracker, type Features } from "./context";
import { goToMainFile, selectMainFile } from "./mainFiles";
import { COPY_OBJECT_NAME, FeatureMiddleware } from "./middleware";
import { elementName, registerModelTree } from "./modelTreeView";
import { copyObjectName, insertObjectName } from "./objectNames";
import { InformationProvider, runOperationPick, showModelInformation, studyArgument } from "./operations";
import { INFO_SCHEME } from "./information";
import { ServerCommands } from "./protocol";
import { onDidChangeModelStatus } from "../status";

/** The middleware the client must be created with (progress, code actions, lens runs). */
export const featureMiddleware = new FeatureMiddleware();

/** Registers the feature commands and views on a started client. */
export function registerFeatures(context: vscode.ExtensionContext, client: LanguageClient): void {
  featureMiddleware.attach(client);
  const tracker = new ModelDocumentTracker();
  const features: Features = {
    server: new ServerCommands((command, argument) =>
      client.sendRequest(ExecuteCommandRequest.type, { command, arguments: [argument] }),
    ),
    middleware: featureMiddleware,
    modelDocument: () => tracker.uri,
  };
  featureMiddleware.showInformation = (argument) => showModelInformation(features, studyArgument(argument));
  const analysed = new vscode.EventEmitter<void>();
  const information = new InformationProvider(features);
  const command = (id: string, run: (...args: unknown[]) => unknown): vscode.Disposable =>
    vscode.commands.registerCommand(id, run);
  context.subscriptions.push(
    featureMiddleware,
    tracker,
    analysed,
    // A model that turns `ready` was analysed again: the tree and information follow it.
    onDidChangeModelStatus((status) => {
      if (status.state === "ready") analysed.fire();
    }),
    tracker.onDidChange(() => analysed.fire()),
    ...registerModelTree(features, analysed.event),
    information,
    vscode.workspace.registerTextDocumentContentProvider(INFO_SCHEME, information),
    analysed.event(() => information.refreshOpen()),
    command("anyscript.insertObjectName", (argument) => insertObjectName(features, elementName(argument))),
    command(COPY_OBJECT_NAME, (argument) => copyObjectName(features, elementName(argument) ?? argument)),
    command("anyscript.runOperationPick", (argument) => runOperationPick(features, argument)),
    command("anyscript.showModelInformation", (argument) =>
      showModelInformation(features, elementName(argument) ?? studyArgument(argument)),
    ),
    command("anyscript.goToMainFile", () => goToMainFile(features)),
    command("anyscript.selectMainFile", () => selectMainFile(features)),
    command("anyscript.showChart", (argument) => showChart(features, context.extensionUri, argument)),
    featureMiddleware.onDidRun((run) => void ChartPanel.runFinished(run.uri, run.operation)),
  );
}
