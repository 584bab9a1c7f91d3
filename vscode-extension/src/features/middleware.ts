// The client middleware the features need: run progress as notifications, the server's
// "Copy absolute name" code action routed to the clipboard, and runs started from the code
// lenses reported to the views that show their results.

import * as vscode from "vscode";
import type { LanguageClient, Middleware } from "vscode-languageclient/node";
import { RunProgress } from "./progress";

/** The server command behind the "Copy absolute name" code action. */
const OBJECT_NAME = "anyscript.objectName";
/** The client command that copies the name instead of only answering it. */
export const COPY_OBJECT_NAME = "anyscript.copyObjectName";
/** The server command that runs an operation. */
export const RUN_OPERATION = "anyscript.runOperation";
/** The server command behind the study lens's Mechanical System Information summary. */
const MODEL_INFORMATION = "anyscript.modelInformation";

/** A finished run, wherever it was started. */
export interface RunEvent {
  uri: string;
  operation: string;
  answer: unknown;
}

/** The middleware and the events it raises; attach the client once it exists. */
export class FeatureMiddleware implements vscode.Disposable {
  private readonly progress = new RunProgress();
  private readonly runsEmitter = new vscode.EventEmitter<RunEvent>();
  /** Fires after every run of an operation (lens, palette or tree). */
  readonly onDidRun = this.runsEmitter.event;
  /** The last finished run (the chart opens on it). */
  lastRun: RunEvent | undefined;
  /** Opens the information document when the study lens is clicked (set by the features). */
  showInformation: ((argument: unknown) => Promise<void>) | undefined;

  /** The middleware to put in the client's options. */
  readonly middleware: Middleware = {
    handleWorkDoneProgress: this.progress.handle,
    provideCodeActions: async (document, range, context, token, next) => {
      const actions = await next(document, range, context, token);
      return actions?.map(routeObjectNameToClipboard);
    },
    executeCommand: async (command, args, next) => {
      const answer: unknown = await next(command, args);
      if (command === RUN_OPERATION) this.ran(args[0], answer);
      // The lens alone would answer the object to nobody: show it as AnyBody's text.
      if (command === MODEL_INFORMATION && answer !== null && this.showInformation) {
        void this.showInformation(args[0]);
      }
      return answer;
    },
  };

  /** Sets the client the progress cancels go to. */
  attach(client: LanguageClient): void {
    this.progress.attach(client);
  }

  /** Reports a run the features started themselves (they bypass the command middleware). */
  ran(argument: unknown, answer: unknown): void {
    const { uri, operation } = (argument ?? {}) as { uri?: unknown; operation?: unknown };
    if (typeof uri === "string" && typeof operation === "string") {
      this.lastRun = { uri, operation, answer };
      this.runsEmitter.fire(this.lastRun);
    }
  }

  dispose(): void {
    this.progress.clear();
    this.runsEmitter.dispose();
  }
}

function routeObjectNameToClipboard(action: vscode.Command | vscode.CodeAction): vscode.Command | vscode.CodeAction {
  if (action instanceof vscode.CodeAction) {
    if (action.command?.command === OBJECT_NAME) {
      action.command = { ...action.command, command: COPY_OBJECT_NAME };
    }
    return action;
  }
  return action.command === OBJECT_NAME ? { ...action, command: COPY_OBJECT_NAME } : action;
}
