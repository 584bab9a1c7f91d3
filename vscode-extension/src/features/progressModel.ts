// Which `$/progress` tokens are study runs, and the increments VS Code's progress API wants
// from the absolute percentages LSP reports. Pure: no `vscode` import.

/** The prefix of the progress tokens of the server's study runs (`anyscript/run/<n>`). */
export const RUN_TOKEN_PREFIX = "anyscript/run/";

/** Whether a progress token is a study run's. */
export function isRunToken(token: string | number): boolean {
  return typeof token === "string" && token.startsWith(RUN_TOKEN_PREFIX);
}

/** Turns absolute percentages into the increments `Progress.report` adds up. */
export class PercentageTracker {
  private reported = 0;

  /** The increment that brings the shown total to `percentage` (never negative, never past 100). */
  increment(percentage: number | undefined): number | undefined {
    if (percentage === undefined || !Number.isFinite(percentage)) return undefined;
    const target = Math.max(0, Math.min(100, percentage));
    const delta = Math.max(0, target - this.reported);
    this.reported += delta;
    return delta;
  }
}
