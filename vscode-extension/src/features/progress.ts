// Study runs' progress as a notification with a Cancel button. vscode-languageclient shows
// server-initiated work-done progress in the status bar only (`ProgressLocation.Window`, which
// has no Cancel), so the runs' tokens are taken over here through `handleWorkDoneProgress`.

import * as vscode from "vscode";
import {
  WorkDoneProgressCancelNotification,
  type HandleWorkDoneProgressSignature,
  type LanguageClient,
  type ProgressToken,
  type WorkDoneProgressBegin,
  type WorkDoneProgressEnd,
  type WorkDoneProgressReport,
} from "vscode-languageclient/node";
import { isRunToken, PercentageTracker } from "./progressModel";

type ProgressParams = WorkDoneProgressBegin | WorkDoneProgressReport | WorkDoneProgressEnd;

interface ShownProgress {
  report(params: WorkDoneProgressReport): void;
  end(): void;
}

/** Shows the runs' progress as notifications; the other tokens go to the client's default. */
export class RunProgress {
  private client: LanguageClient | undefined;
  private readonly shown = new Map<string, ShownProgress>();

  /** The client that cancels go to (set once it exists). */
  attach(client: LanguageClient): void {
    this.client = client;
  }

  /** The `handleWorkDoneProgress` middleware. */
  readonly handle = (token: ProgressToken, params: ProgressParams, next: HandleWorkDoneProgressSignature): void => {
    if (!isRunToken(token)) {
      next(token, params);
      return;
    }
    const key = String(token);
    if (params.kind === "begin") {
      this.begin(token, key, params);
    } else if (params.kind === "report") {
      this.shown.get(key)?.report(params);
    } else {
      this.shown.get(key)?.end();
      this.shown.delete(key);
      // The client's own part for the token cleans up on `end` (it never began, so shows nothing).
      next(token, params);
    }
  };

  private begin(token: ProgressToken, key: string, params: WorkDoneProgressBegin): void {
    let finish: () => void = () => undefined;
    const done = new Promise<void>((resolve) => (finish = resolve));
    const tracker = new PercentageTracker();
    let progress: vscode.Progress<{ message?: string; increment?: number }> | undefined;
    const pending: WorkDoneProgressReport[] = [];
    const report = (report: WorkDoneProgressReport): void => {
      if (!progress) {
        pending.push(report);
        return;
      }
      progress.report({ message: report.message, increment: tracker.increment(report.percentage) });
    };
    this.shown.set(key, { report, end: finish });
    void vscode.window.withProgress(
      { location: vscode.ProgressLocation.Notification, title: params.title, cancellable: params.cancellable ?? false },
      (shownProgress, cancellation) => {
        progress = shownProgress;
        report({ kind: "report", message: params.message, percentage: params.percentage });
        for (const queued of pending.splice(0)) report(queued);
        const subscription = cancellation.onCancellationRequested(() => {
          void this.client?.sendNotification(WorkDoneProgressCancelNotification.type, { token });
        });
        return done.finally(() => subscription.dispose());
      },
    );
  }

  /** Closes every shown progress (the server stopped). */
  clear(): void {
    for (const shown of this.shown.values()) shown.end();
    this.shown.clear();
  }
}
