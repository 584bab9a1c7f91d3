/**
 * Entry point: finds the server, starts the language client, shows the status bar item and
 * forwards the `anyscript` settings. The commands and views beyond the core are registered by
 * `registerFeatures`.
 */
import * as child_process from "node:child_process";
import * as fs from "node:fs";
import * as os from "node:os";
import * as vscode from "vscode";
import {
  DidChangeConfigurationNotification,
  LanguageClient,
  State,
  type LanguageClientOptions,
  type ServerOptions,
} from "vscode-languageclient/node";
import { didChangeConfigurationParams, extraArgs, RESTART_SETTINGS, serverPathSetting, serverSettings, type SettingsContext, type SettingsSection } from "./config";
import { featureMiddleware, registerFeatures } from "./features";
import { findServer, type LookupResult } from "./server";
import { StatusBar } from "./status";
import { testLog } from "./testLog";

let client: LanguageClient | undefined;
/** When `activate` began, for the phase timings in the log. */
let activationStart = performance.now();

/** Milliseconds since activation began, for the log. */
function elapsed(): string {
  return `(+${Math.round(performance.now() - activationStart)} ms)`;
}
let serverProcess: child_process.ChildProcess | undefined;
/** The lookup made just before `start()`, so the server options do not look again. */
let nextServer: LookupResult | undefined;

function section(): SettingsSection {
  return vscode.workspace.getConfiguration().get<SettingsSection>("anyscript") ?? {};
}

function settingsContext(): SettingsContext {
  return {
    workspaceFolder: vscode.workspace.workspaceFolders?.[0]?.uri.fsPath,
    homeDir: os.homedir(),
    platform: process.platform,
    env: process.env,
    trusted: vscode.workspace.isTrusted,
  };
}

function lookup(extensionPath: string): LookupResult {
  return findServer(
    { settingPath: serverPathSetting(section()), workspaceFolder: vscode.workspace.workspaceFolders?.[0]?.uri.fsPath, extensionPath },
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

/** Tells the user the server is missing, with the two ways out. */
async function reportMissing(
  result: Extract<LookupResult, { kind: "missing" }>,
  channel: vscode.LogOutputChannel,
  extensionUri: vscode.Uri,
): Promise<void> {
  const openSettings = "Open Settings";
  const docs = "Open Documentation";
  const choice = await vscode.window.showErrorMessage(result.message, openSettings, docs, "Show Log");
  if (choice === openSettings) {
    await vscode.commands.executeCommand("workbench.action.openSettings", "anyscript.server.path");
  } else if (choice === docs) {
    // The README ships inside the extension ("Finding the server"), so this works offline.
    await vscode.commands.executeCommand("markdown.showPreview", vscode.Uri.joinPath(extensionUri, "README.md"));
  } else if (choice === "Show Log") {
    channel.show(true);
  }
}

/** Logs a lookup and, when nothing was found, shows it in the status bar and tells the user. */
function lookupAndReport(context: vscode.ExtensionContext, channel: vscode.LogOutputChannel, status: StatusBar): LookupResult {
  channel.appendLine(`[client] looking for the server ${elapsed()}`);
  const result = lookup(context.extensionPath);
  for (const place of result.tried) {
    channel.appendLine(`[client] server lookup: ${place}`);
  }
  if (result.kind === "missing") {
    channel.appendLine(`[client] ${result.message}`);
    status.setServerProblem(
      { text: "AnyScript: $(error) server not found", tooltip: result.message + "\nClick to open the setting" },
      "anyscript.openServerPathSetting",
    );
    void reportMissing(result, channel, context.extensionUri);
  }
  return result;
}

/**
 * The client's server options: the server found by the last lookup, or a fresh lookup when the
 * client restarts by itself after a crash.
 */
function serverOptions(context: vscode.ExtensionContext, channel: vscode.LogOutputChannel, status: StatusBar): ServerOptions {
  return async () => {
    const result = nextServer ?? lookupAndReport(context, channel, status);
    nextServer = undefined;
    if (result.kind === "missing") {
      throw new Error(result.message);
    }
    const args = extraArgs(section());
    channel.appendLine(`[client] starting ${result.path}${args.length ? " " + args.join(" ") : ""} (${result.source})`);
    const child = child_process.spawn(result.path, args, {
      cwd: vscode.workspace.workspaceFolders?.[0]?.uri.fsPath,
      env: process.env,
      stdio: "pipe",
      windowsHide: true,
    });
    child.on("error", (error) => channel.appendLine(`[client] the server could not be started: ${error.message}`));
    child.on("exit", (code, signal) => channel.appendLine(`[client] the server exited (${signal ?? `code ${code}`})`));
    serverProcess = child;
    channel.appendLine(`[client] server process started (pid ${child.pid ?? "?"}) ${elapsed()}`);
    return child;
  };
}

function clientOptions(channel: vscode.LogOutputChannel): LanguageClientOptions {
  return {
    // Only real files: the server analyses models from disk paths and their includes.
    documentSelector: [{ scheme: "file", language: "anyscript" }],
    outputChannel: channel,
    // Run progress as a notification with Cancel, the code action's clipboard, lens runs.
    middleware: featureMiddleware.middleware,
    // A function, so that a restart sends the settings of that moment.
    initializationOptions: () => ({ anyscript: serverSettings(section(), settingsContext()) }),
    synchronize: {
      // Data files and includes that change on disk (a checkout, a generated file) re-analyse.
      fileEvents: vscode.workspace.createFileSystemWatcher("**/*"),
    },
  };
}

/** Stops the client and makes sure the server process is gone. */
async function stopClient(): Promise<void> {
  if (client && client.state !== State.Stopped) {
    try {
      await client.stop(2000);
    } catch {
      // A server that does not answer shutdown is killed below.
    }
  }
  if (serverProcess && serverProcess.exitCode === null && serverProcess.signalCode === null) {
    serverProcess.kill();
  }
  serverProcess = undefined;
}

/**
 * Looks for the server and starts the client. A missing server is reported without calling
 * `start()`: a client whose start failed can never start again, and the user's fix (the setting,
 * an install) should only need a restart.
 */
async function startClient(context: vscode.ExtensionContext, status: StatusBar, channel: vscode.LogOutputChannel): Promise<boolean> {
  if (!client) {
    return false;
  }
  if (client.state === State.StartFailed) {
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
  status.serverStarting();
  const found = lookupAndReport(context, channel, status);
  if (found.kind === "missing") {
    return false;
  }
  nextServer = found;
  try {
    await client.start();
    channel.appendLine(`[client] server initialized ${elapsed()}`);
    status.serverStarted();
    return true;
  } catch (error) {
    const message = error instanceof Error ? error.message : String(error);
    channel.appendLine(`[client] the server did not start: ${message}`);
    status.setServerProblem(
      { text: "AnyScript: $(error) server failed", tooltip: `The AnyScript server did not start: ${message}\nClick to show the log` },
      "anyscript.showOutput",
    );
    return false;
  }
}

/** Activates the extension (any AnyScript file, or a workspace with a `*.main.any`). */
export async function activate(context: vscode.ExtensionContext): Promise<void> {
  activationStart = performance.now();
  const channel = vscode.window.createOutputChannel("AnyScript", { log: true });
  const status = new StatusBar();
  context.subscriptions.push(channel, status);

  channel.appendLine(`[client] creating the client ${elapsed()}`);
  client = new LanguageClient("anyscript", "AnyScript", serverOptions(context, channel, status), clientOptions(channel));
  status.listen(client);
  client.onDidChangeState((event) => {
    // Stopped after running: a crash the client gave up on, or a stop. (A start that fails is
    // shown by startClient.)
    if (event.newState === State.Stopped && event.oldState === State.Running) {
      status.setServerProblem(
        { text: "AnyScript: $(debug-disconnect) server stopped", tooltip: "The AnyScript language server stopped.\nClick to restart it" },
        "anyscript.restartServer",
      );
    }
  });

  context.subscriptions.push(
    vscode.commands.registerCommand("anyscript.restartServer", async () => {
      channel.appendLine("[client] restarting the server");
      await stopClient();
      await startClient(context, status, channel);
    }),
    vscode.commands.registerCommand("anyscript.showOutput", () => channel.show(true)),
    vscode.commands.registerCommand("anyscript.openServerPathSetting", () =>
      vscode.commands.executeCommand("workbench.action.openSettings", "anyscript.server.path"),
    ),
    vscode.workspace.onDidChangeConfiguration((event) => {
      if (!event.affectsConfiguration("anyscript")) {
        return;
      }
      if (RESTART_SETTINGS.some((name) => event.affectsConfiguration(name))) {
        void vscode.window
          .showInformationMessage("The AnyScript server setting changed. Restart the server to use it?", "Restart")
          .then((choice) => (choice ? vscode.commands.executeCommand("anyscript.restartServer") : undefined));
      }
      sendSettings();
    }),
    vscode.workspace.onDidGrantWorkspaceTrust(() => sendSettings()),
  );

  const ok = await startClient(context, status, channel);
  const ms = Math.round(performance.now() - activationStart);
  testLog({ event: "activated", ms, serverStarted: ok });
  channel.appendLine(`[client] activated in ${ms} ms (server ${ok ? "started" : "not started"})`);
  registerFeatures(context, client);
}

/** Sends the current settings to a running server. */
function sendSettings(): void {
  if (client?.isRunning()) {
    void client.sendNotification(DidChangeConfigurationNotification.type, didChangeConfigurationParams(section(), settingsContext()));
  }
}

/** Stops the server with the extension. */
export async function deactivate(): Promise<void> {
  await stopClient();
  client = undefined;
}
