/**
 * The state behind the status bar item: the last `anyscript/status` notification per main file,
 * and the text and tooltip that show one. Pure logic (no `vscode` import), unit tested.
 */
import { baseName, displayPath, uriKey } from "./uri";

/** The model states the server reports. */
export type ModelState = "analysing" | "ready" | "running";

/** The `anyscript/status` notification (see the extension README's protocol notes). */
export interface ModelStatus {
  mainFile: string;
  uri: string;
  state: ModelState;
  errors: number;
  warnings: number;
  operation: string | null;
  /** While `running`: whether the server started the run on its own after an edit. */
  background: boolean;
}

/** What the status bar item shows. */
export interface StatusView {
  text: string;
  tooltip: string;
}

/**
 * Checks a notification's shape: a server of another version may send something else, and a
 * malformed one must not break the status bar.
 */
export function parseStatus(value: unknown): ModelStatus | undefined {
  if (typeof value !== "object" || value === null) {
    return undefined;
  }
  const v = value as Record<string, unknown>;
  const state = v["state"];
  if (state !== "analysing" && state !== "ready" && state !== "running") {
    return undefined;
  }
  const mainFile = typeof v["mainFile"] === "string" ? v["mainFile"] : undefined;
  const uri = typeof v["uri"] === "string" ? v["uri"] : undefined;
  if (!mainFile && !uri) {
    return undefined;
  }
  const count = (x: unknown): number => (typeof x === "number" && Number.isFinite(x) && x >= 0 ? Math.floor(x) : 0);
  return {
    mainFile: mainFile ?? displayPath(uri as string),
    uri: uri ?? (mainFile as string),
    state,
    errors: count(v["errors"]),
    warnings: count(v["warnings"]),
    operation: typeof v["operation"] === "string" ? v["operation"] : null,
    background: v["background"] === true,
  };
}

function plural(n: number, word: string): string {
  return `${n} ${word}${n === 1 ? "" : "s"}`;
}

/** The short state shown after the file name. */
export function stateText(status: ModelStatus): string {
  switch (status.state) {
    case "analysing":
      return "$(sync~spin) analysing";
    case "running": {
      const what = status.operation ? lastSegments(status.operation) : "study";
      // A background run is no news for a pop-up: the status item says it quietly.
      return status.background ? `$(sync~spin) checking ${what}` : `$(play) running ${what}`;
    }
    case "ready":
      if (status.errors > 0) {
        return `$(error) ${plural(status.errors, "error")}`;
      }
      return status.warnings > 0 ? `$(warning) ${plural(status.warnings, "warning")}` : "$(check)";
  }
}

/** `Main.ArmStudy.InverseDynamics` → `ArmStudy.InverseDynamics`: the study and the operation. */
function lastSegments(operation: string): string {
  const parts = operation.split(".");
  return parts.length > 2 ? parts.slice(-2).join(".") : operation;
}

/** The text and tooltip for one model's status. */
export function statusView(status: ModelStatus): StatusView {
  const name = baseName(status.uri || status.mainFile);
  const lines = [
    `AnyScript main file: ${displayPath(status.mainFile)}`,
    `State: ${status.state}${status.state === "running" && status.background ? " in the background" : ""}${status.state === "running" && status.operation ? ` (${status.operation})` : ""}`,
    `${plural(status.errors, "error")}, ${plural(status.warnings, "warning")}`,
    "Click to select the main file",
  ];
  return { text: `AnyScript: ${name} ${stateText(status)}`, tooltip: lines.join("\n") };
}

/** The view when no model status is known for the active editor. */
export function idleView(detail: string): StatusView {
  return { text: `AnyScript: ${detail}`, tooltip: "AnyScript language server\nClick to select the main file" };
}

/**
 * The view for a document whose model has no status yet (a server without the notification, or
 * before the first analysis); macro and settings files are never analysed.
 */
export function unknownView(documentUri: string, analysed: boolean): StatusView {
  const name = baseName(documentUri);
  return analysed
    ? { text: `AnyScript: ${name}`, tooltip: `${displayPath(documentUri)}\nThe server has not reported this model's state yet\nClick to select the main file` }
    : { text: `AnyScript: ${name} (not analysed)`, tooltip: "Macro and settings files are not analysed as models\nClick to select the main file" };
}

/** The last status of each main file, keyed by its canonical URI. */
export class StatusStore {
  private readonly byMain = new Map<string, ModelStatus>();
  private latest: string | undefined;

  /** Records a notification; returns the key of its main file. */
  update(status: ModelStatus): string {
    const key = uriKey(status.uri || status.mainFile);
    this.byMain.set(key, status);
    this.latest = key;
    return key;
  }

  /** The status of a main file (URI or path), if one arrived. */
  get(mainFile: string): ModelStatus | undefined {
    return this.byMain.get(uriKey(mainFile));
  }

  /** The status most recently received, for an editor whose main file is not known yet. */
  mostRecent(): ModelStatus | undefined {
    return this.latest ? this.byMain.get(this.latest) : undefined;
  }

  /** Forgets everything (the server restarted). */
  clear(): void {
    this.byMain.clear();
    this.latest = undefined;
  }

  /**
   * The status to show for a document: the first of its main files that has a status, else the
   * document itself when it is a main file, else undefined.
   */
  forDocument(documentUri: string, mainFiles: readonly string[]): ModelStatus | undefined {
    for (const main of mainFiles) {
      const status = this.get(main);
      if (status) {
        return status;
      }
    }
    return this.get(documentUri);
  }
}

/** The `uri`s of the `mainFiles` answer of `anyscript.mainFiles`, in order (malformed parts skipped). */
export function mainFileUris(answer: unknown): string[] {
  if (typeof answer !== "object" || answer === null) {
    return [];
  }
  const list = (answer as Record<string, unknown>)["mainFiles"];
  if (!Array.isArray(list)) {
    return [];
  }
  const uris: string[] = [];
  for (const entry of list) {
    if (typeof entry === "object" && entry !== null) {
      const e = entry as Record<string, unknown>;
      const value = typeof e["uri"] === "string" ? e["uri"] : typeof e["path"] === "string" ? e["path"] : undefined;
      if (value) {
        uris.push(value);
      }
    }
  }
  return uris;
}
