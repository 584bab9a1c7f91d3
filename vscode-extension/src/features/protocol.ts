// The answers of the server's `workspace/executeCommand` commands (docs/contracts.md §5.3), and
// one typed call per command. No `vscode` import: unit tests drive it with a fake sender.

/** A zero-based LSP position. */
export interface Position {
  line: number;
  character: number;
}

/** A zero-based LSP range. */
export interface Range {
  start: Position;
  end: Position;
}

/** What a model tree node is, as the server names it. */
export type NodeKind = "folder" | "object" | "value" | "reference" | "reopen" | "template" | "member";

/** One node of `anyscript.modelTree`. */
export interface ModelTreeNode {
  name: string;
  class: string;
  absoluteName: string;
  kind: NodeKind | string;
  uri: string | null;
  range: Range | null;
  /** For a reference: the absolute name of the object it stands for. */
  target?: string;
  children: ModelTreeNode[];
}

/** One entry of `anyscript.operations`. */
export interface StudyOperation {
  study: string;
  class: string;
  operation: string;
  uri?: string;
  range?: Range;
}

/** A main file as `anyscript.mainFiles` lists it. */
export interface MainFile {
  path: string;
  uri: string;
}

/** The answer of `anyscript.mainFiles`. */
export interface MainFiles {
  mainFiles: MainFile[];
  candidates?: MainFile[];
}

/** One message of a run. */
export interface RunMessage {
  severity: "error" | "warning" | "notice" | string;
  code: string | null;
  text: string;
  rendered?: string;
}

/** The answer of `anyscript.runOperation`. */
export interface RunAnswer {
  status: "ok" | "failed" | "cancelled" | string;
  steps: number;
  elapsed_ms: number;
  messages: RunMessage[];
  max_muscle_activity: number | null;
}

/** The answer of `anyscript.modelInformation` (the parts the client reads). */
export interface ModelInformation {
  study: string;
  /** The Mechanical System Information as AnyBody prints it. */
  text?: string;
  [key: string]: unknown;
}

/** One cell of a series: a number, or nested arrays for vectors and matrices. */
export type SeriesValue = number | null | SeriesValue[];

/** The answer of `anyscript.studyOutput`: `t` and one entry per series, one value per step. */
export type StudyOutput = Record<string, SeriesValue[]>;

/** Sends one server command with its one JSON argument. */
export type CommandSender = (command: string, argument: object) => Promise<unknown>;

/** The server's commands, typed. */
export class ServerCommands {
  /** @param send how a command reaches the server (the language client in the extension). */
  constructor(private readonly send: CommandSender) {}

  /** The absolute name declared or referenced at a position, or null. */
  async objectName(uri: string, position: Position): Promise<string | null> {
    const answer = await this.send("anyscript.objectName", { uri, position });
    return typeof answer === "string" ? answer : null;
  }

  /** The model tree of the model holding the document, or null. */
  async modelTree(uri: string): Promise<ModelTreeNode | null> {
    return ((await this.send("anyscript.modelTree", { uri })) as ModelTreeNode | null) ?? null;
  }

  /** Every operation of every study of the models holding the document. */
  async operations(uri: string): Promise<StudyOperation[]> {
    const answer = await this.send("anyscript.operations", { uri });
    return Array.isArray(answer) ? (answer as StudyOperation[]) : [];
  }

  /** The main files holding the document, and every candidate of the workspace. */
  async mainFiles(uri: string): Promise<MainFiles> {
    const answer = (await this.send("anyscript.mainFiles", { uri })) as MainFiles | null;
    return { mainFiles: answer?.mainFiles ?? [], candidates: answer?.candidates ?? [] };
  }

  /** The Mechanical System Information of a study, or null. */
  async modelInformation(uri: string, study: string): Promise<ModelInformation | null> {
    return ((await this.send("anyscript.modelInformation", { uri, study })) as ModelInformation | null) ?? null;
  }

  /** Runs an operation (the server shows its progress). */
  async runOperation(uri: string, operation: string): Promise<RunAnswer | null> {
    return ((await this.send("anyscript.runOperation", { uri, operation })) as RunAnswer | null) ?? null;
  }

  /** The names of the series of the last run of an operation, or null if it never ran. */
  async outputNames(uri: string, operation: string): Promise<string[] | null> {
    const answer = await this.send("anyscript.outputNames", { uri, operation });
    return Array.isArray(answer) ? answer.filter((name): name is string => typeof name === "string") : null;
  }

  /** Series of the last run of an operation (`t` always included), or null if it never ran. */
  async studyOutput(uri: string, operation: string, names?: string[]): Promise<StudyOutput | null> {
    const argument = names === undefined ? { uri, operation } : { uri, operation, names };
    return ((await this.send("anyscript.studyOutput", argument)) as StudyOutput | null) ?? null;
  }
}
