/**
 * The language client's life: finding the server, starting, restarting and stopping it, and
 * reporting each step in the output channel and the status bar.
 */
import * as child_process from "node:child_process";
import * as fs from "node:fs";
import * as os from "node:os";
import * as vscode from "vscode";
import { DidChangeConfigurationNotification, LanguageClient, State, type LanguageClientOptions, type ServerOptions } from "vscode-languageclient/node";
import { extraArgs, serverPathSetting } from "./config";
import { featureMiddleware } from "./features";
import { findServer, type LookupResult } from "./server";
import { configurationChange, firstWorkspaceFolder, initializationOptions, section } from "./settings";
import type { StatusBar } from "./status";

/** Runs `findServer` on the real file system and environment. */
function lookup(extensionPath: string): LookupResult {
  return findServer(
    { settingPath: serverPathSetting(section()), workspaceFolder: firstWorkspaceFolder(), extensionPath },
    {
      platform: process.platform,
      env: process.env,
      homeDir: os.homedir(),
      isFile: (file) => {
        try {
          return fs.statSync(file).isFile();
        } catch {
          return false;
        }
      },
    },
  );
}

/** Owns the one `LanguageClient` of the extension and the server process behind it. */
export class ServerClient {
  /** The client; the same object for the extension's life (features keep a reference to it). */
  readonly client: LanguageClient;
  private serverProcess: child_process.ChildProcess | undefined;
  /** The lookup made just before `start()`, so the server options do not look again. */
  private nextServer: LookupResult | undefined;
  private readonly startedAt = performance.now();

  constructor(
    private readonly context: vscode.ExtensionContext,
    private readonly channel: vscode.LogOutputChannel,
    private readonly status: StatusBar,
  ) {
    this.client = new LanguageClient("anyscript", "AnyScript", this.serverOptions(), this.clientOptions());
    status.listen(this.client);
    this.client.onDidChangeState((event) => {
      // Stopped after running: a crash the client gave up on, or a stop. (A start that fails is
      // shown by start().)
      if (event.newState === State.Stopped && event.oldState === State.Running) {
        status.setServerProblem(
          { text: "AnyScript: $(debug-disconnect) server stopped", tooltip: "The AnyScript language server stopped.\nClick to restart it" },
          "anyscript.restartServer",
        );
      }
    });
  }

  /** A log line with the time since activation. */
  log(message: string): void {
    this.channel.appendLine(`[client] ${message} (+${Math.round(performance.now() - this.startedAt)} ms)`);
  }

  /**
   * Looks for the server and starts the client; true when the server answered `initialize`. A
   * missing server is reported without calling `start()`: a client whose start failed can never
   * start again, and the user's fix (the setting, an install) should only need a restart.
   */
  async start(): Promise<boolean> {
    if (this.client.state === State.StartFailed) {
      const reload = "Reload Window";
      const choice = await vscode.window.showErrorMessage(
        "The AnyScript server failed to start earlier (see the AnyScript output). Reload the window to start it again.",
        reload,
      );
      if (choice === reload) {
        await vscode.commands.executeCommand("workbench.action.reloadWindow");
      }
      return false;
    }
    this.status.serverStarting();
    const found = this.lookupAndReport();
    if (found.kind === "missing") {
      return false;
    }
    this.nextServer = found;
    try {
      await this.client.start();
      this.log("server initialized");
      this.status.serverStarted();
      return true;
    } catch (error) {
      const message = error instanceof Error ? error.message : String(error);
      this.log(`the server did not start: ${message}`);
      this.status.setServerProblem(
        { text: "AnyScript: $(error) server failed", tooltip: `The AnyScript server did not start: ${message}\nClick to show the log` },
        "anyscript.showOutput",
      );
      return false;
    }
  }

  /** Stops the server and starts it again, looking for it anew (the setting may have changed). */
  async restart(): Promise<boolean> {
    this.log("restarting the server");
    await this.stop();
    return this.start();
  }

  /** Stops the client and makes sure the server process is gone. */
  async stop(): Promise<void> {
    if (this.client.state === State.Running || this.client.state === State.Starting) {
      try {
        await this.client.stop(2000);
      } catch {
        // A server that does not answer shutdown is killed below.
      }
    }
    const child = this.serverProcess;
    if (child && child.exitCode === null && child.signalCode === null) {
      child.kill();
    }
    this.serverProcess = undefined;
  }

  /** Sends the current settings to a running server. */
  sendSettings(): void {
    if (this.client.isRunning()) {
      void this.client.sendNotification(DidChangeConfigurationNotification.type, configurationChange());
    }
  }

  /** Logs a lookup and, when nothing was found, shows it in the status bar and tells the user. */
  private lookupAndReport(): LookupResult {
    this.log("looking for the server");
    const result = lookup(this.context.extensionPath);
    for (const place of result.tried) {
      this.channel.appendLine(`[client] server lookup: ${place}`);
    }
    if (result.kind === "missing") {
      this.channel.appendLine(`[client] ${result.message}`);
      this.status.setServerProblem(
        { text: "AnyScript: $(error) server not found", tooltip: result.message + "\nClick to open the setting" },
        "anyscript.openServerPathSetting",
      );
      void this.reportMissing(result);
    }
    return result;
  }

  /** Tells the user the server is missing, with the ways out. */
  private async reportMissing(result: Extract<LookupResult, { kind: "missing" }>): Promise<void> {
    const openSettings = "Open Settings";
    const docs = "Open Documentation";
    const showLog = "Show Log";
    const choice = await vscode.window.showErrorMessage(result.message, openSettings, docs, showLog);
    if (choice === openSettings) {
      await vscode.commands.executeCommand("workbench.action.openSettings", "anyscript.server.path");
    } else if (choice === docs) {
      // The README ships inside the extension ("Finding the server"), so this works offline.
      await vscode.commands.executeCommand("markdown.showPreview", vscode.Uri.joinPath(this.context.extensionUri, "README.md"));
    } else if (choice === showLog) {
      this.channel.show(true);
    }
  }

  /**
   * The server options: the server found by the last lookup, or a fresh lookup when the client
   * restarts by itself after a crash. Resolves once the process has spawned, so that a binary
   * that cannot run (not executable, another platform's) fails the start instead of hanging it.
   */
  private serverOptions(): ServerOptions {
    return async () => {
      const result = this.nextServer ?? this.lookupAndReport();
      this.nextServer = undefined;
      if (result.kind === "missing") {
        throw new Error(result.message);
      }
      const args = extraArgs(section());
      this.log(`starting ${result.path}${args.length ? " " + args.join(" ") : ""} (${result.source})`);
      const child = child_process.spawn(result.path, args, {
        cwd: firstWorkspaceFolder(),
        env: process.env,
        stdio: "pipe",
        windowsHide: true,
      });
      child.on("exit", (code, signal) => this.channel.appendLine(`[client] the server exited (${signal ?? `code ${code}`})`));
      // A listener stays for the process's life: an 'error' event without one would throw in
      // the extension host.
      child.on("error", (error) => this.channel.appendLine(`[client] server process error: ${error.message}`));
      await new Promise<void>((resolve, reject) => {
        child.once("spawn", () => resolve());
        child.once("error", reject);
      });
      this.serverProcess = child;
      this.log(`server process started (pid ${child.pid ?? "?"})`);
      return child;
    };
  }

  private clientOptions(): LanguageClientOptions {
    return {
      // Only real files: the server analyses models from disk paths and their includes. Macro
      // and settings files have languages of their own and are not sent.
      documentSelector: [{ scheme: "file", language: "anyscript" }],
      outputChannel: this.channel,
      // Run progress as a notification with Cancel, the code action's clipboard, lens runs.
      middleware: featureMiddleware.middleware,
      // A function, so that a restart sends the settings of that moment.
      initializationOptions,
      synchronize: {
        // Data files and includes that change on disk (a checkout, a generated file) re-analyse.
        fileEvents: vscode.workspace.createFileSystemWatcher("**/*"),
      },
    };
  }
}
