// How a run's answer reads to the user. Pure: no `vscode` import.

import type { RunAnswer, StudyOperation } from "./protocol";
import { operationShortName } from "./treeModel";

/** What to show after a run: an information line, or a modal error. */
export interface RunOutcome {
  severity: "info" | "warning" | "error";
  /** One line (the notification text). */
  message: string;
  /** The run's error messages, for the modal's detail on failure. */
  detail: string | undefined;
}

function milliseconds(elapsed: number): string {
  if (!Number.isFinite(elapsed)) return "? ms";
  return elapsed >= 1000 ? `${(elapsed / 1000).toFixed(1)} s` : `${Math.round(elapsed)} ms`;
}

/** The outcome of `operation` from the server's answer. */
export function runOutcome(operation: string, answer: RunAnswer | null): RunOutcome {
  if (answer === null) {
    return { severity: "error", message: `${operation}: the server gave no answer`, detail: undefined };
  }
  const errors = answer.messages.filter((m) => m.severity === "error");
  const warnings = answer.messages.filter((m) => m.severity === "warning");
  const steps = `${answer.steps} step${answer.steps === 1 ? "" : "s"}`;
  if (answer.status === "ok") {
    const parts = [`${operation}: ${steps} in ${milliseconds(answer.elapsed_ms)}`];
    if (answer.max_muscle_activity !== null && Number.isFinite(answer.max_muscle_activity)) {
      parts.push(`max muscle activity ${answer.max_muscle_activity.toFixed(3)}`);
    }
    if (warnings.length > 0) parts.push(`${warnings.length} warning${warnings.length === 1 ? "" : "s"}`);
    return { severity: warnings.length > 0 ? "warning" : "info", message: parts.join(" · "), detail: undefined };
  }
  if (answer.status === "cancelled") {
    return { severity: "info", message: `${operation}: cancelled after ${steps}`, detail: undefined };
  }
  const lines = (errors.length > 0 ? errors : answer.messages).map((m) => m.rendered ?? m.text);
  return {
    severity: "error",
    message: `${operation} failed after ${steps}`,
    detail: lines.length > 0 ? lines.join("\n") : undefined,
  };
}

/** A QuickPick entry for one operation. */
export interface OperationPickItem {
  label: string;
  description: string;
  detail: string;
  operation: string;
}

/** The operations as pick entries: label = operation name, description = study, detail = class. */
export function operationPickItems(operations: readonly StudyOperation[]): OperationPickItem[] {
  return operations.map((op) => ({
    label: operationShortName(op.operation),
    description: op.study,
    detail: op.class,
    operation: op.operation,
  }));
}
