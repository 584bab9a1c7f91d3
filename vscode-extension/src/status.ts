/**
 * The status bar item: `AnyScript: <main file> <state>` for the model of the active editor,
 * from the server's `anyscript/status` notifications. A click runs `anyscript.selectMainFile`.
 */
import * as vscode from "vscode";
import { ExecuteCommandRequest, type LanguageClient } from "vscode-languageclient/node";
import { idleView, mainFileUris, parseStatus, StatusStore, statusView, unknownView, type ModelStatus, type StatusView } from "./statusModel";
import { testLog } from "./testLog";
import { uriKey } from "./uri";

/** The notification the server sends when a model's state changes. */
export const STATUS_NOTIFICATION = "anyscript/status";

const statusEmitter = new vscode.EventEmitter<ModelStatus>();

/**
 * Fires for every `anyscript/status` notification. The language client keeps one handler per
 * notification method, so other modules subscribe here instead of calling
 * `client.onNotification(STATUS_NOTIFICATION, ...)`, which would take the status bar's place.
 */
export const onDidChangeModelStatus: vscode.Event<ModelStatus> = statusEmitter.event;

/** The languages whose editors show the item (AnyScript and its macro and settings files). */
const SHOWN_FOR = new Set(["anyscript", "anyscript-macro", "anyscript-settings"]);

/** Shows the analysed main file and its state; owns the store of statuses. */
export class StatusBar implements vscode.Disposable {
  private readonly item: vscode.StatusBarItem;
  private readonly store = new StatusStore();
  /** Main files per document (canonical URI), as `anyscript.mainFiles` answered. */
  private readonly mainFilesOf = new Map<string, string[]>();
  private readonly pending = new Set<string>();
  private client: LanguageClient | undefined;
  private serverProblem: StatusView | undefined = idleView("$(sync~spin) starting");
  private readonly disposables: vscode.Disposable[] = [];

  constructor() {
    this.item = vscode.window.createStatusBarItem("anyscript.status", vscode.StatusBarAlignment.Left, 10);
    this.item.name = "AnyScript";
    this.item.command = "anyscript.selectMainFile";
    this.disposables.push(
      this.item,
      vscode.window.onDidChangeActiveTextEditor(() => this.refresh()),
    );
    this.refresh();
  }

  /**
   * Listens to a client's status notifications; called once, before the first start (the client
   * installs the handler again on every restart).
   */
  listen(client: LanguageClient): void {
    this.client = client;
    this.disposables.push(client.onNotification(STATUS_NOTIFICATION, (params: unknown) => this.onStatus(params)));
  }

  /**
   * A server is starting: what the previous one said no longer holds. Called before `start()`,
   * since the new server may report before `start()` resolves.
   */
  serverStarting(): void {
    this.store.clear();
    this.mainFilesOf.clear();
    this.setServerProblem(idleView("$(sync~spin) starting"));
  }

  /** The server answered `initialize`: the models' own states show from now on. */
  serverStarted(): void {
    this.setServerProblem(undefined);
  }

  /** Shows a server problem (not found, crashed, starting) instead of a model's state. */
  setServerProblem(view: StatusView | undefined, command?: string): void {
    this.serverProblem = view;
    this.item.command = command ?? "anyscript.selectMainFile";
    this.refresh();
  }

  private onStatus(params: unknown): void {
    const status = parseStatus(params);
    if (!status) {
      return;
    }
    this.store.update(status);
    testLog({ event: "status", ...status });
    statusEmitter.fire(status);
    this.refresh();
  }

  /** The status for the active editor's document, fetching its main files when unknown. */
  private statusFor(document: vscode.TextDocument): ModelStatus | undefined {
    const key = uriKey(document.uri.toString());
    const mains = this.mainFilesOf.get(key);
    if (mains === undefined || mains.length === 0) {
      this.fetchMainFiles(document.uri, key);
    }
    return this.store.forDocument(key, mains ?? []) ?? (mains === undefined ? this.store.mostRecent() : undefined);
  }

  private fetchMainFiles(uri: vscode.Uri, key: string): void {
    const client = this.client;
    if (!client || !client.isRunning() || this.pending.has(key)) {
      return;
    }
    this.pending.add(key);
    client
      .sendRequest(ExecuteCommandRequest.type, { command: "anyscript.mainFiles", arguments: [{ uri: uri.toString() }] })
      .then(
        (answer: unknown) => {
          this.mainFilesOf.set(key, mainFileUris(answer));
        },
        () => {
          // An older server without the command: the document itself, or the latest model, is shown.
          this.mainFilesOf.set(key, []);
        },
      )
      .finally(() => {
        this.pending.delete(key);
        this.refresh();
      });
  }

  /** Redraws the item for the active editor. */
  refresh(): void {
    const editor = vscode.window.activeTextEditor;
    if (!editor || !SHOWN_FOR.has(editor.document.languageId)) {
      this.item.hide();
      return;
    }
    let view = this.serverProblem;
    if (!view) {
      const status = editor.document.languageId === "anyscript" ? this.statusFor(editor.document) : undefined;
      view = status ? statusView(status) : unknownView(editor.document.uri.toString(), editor.document.languageId === "anyscript");
    }
    this.item.text = view.text;
    this.item.tooltip = view.tooltip;
    this.item.show();
  }

  dispose(): void {
    for (const d of this.disposables.splice(0)) {
      d.dispose();
    }
  }
}
