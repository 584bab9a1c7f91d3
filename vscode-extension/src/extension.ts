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
import { idleView } from "./statusModel";
import { testLog } from "./testLog";

let client: LanguageClient | undefined;
let serverProcess: child_process.ChildProcess | undefined;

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

/** The client's server options: a fresh lookup at every (re)start, so a fixed setting takes effect on restart. */
function serverOptions(context: vscode.ExtensionContext, channel: vscode.LogOutputChannel, status: StatusBar): ServerOptions {
  return async () => {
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
    initializationOptions: { anyscript: serverSettings(section(), settingsContext()) },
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

async function startClient(status: StatusBar): Promise<boolean> {
  if (!client) {
    return false;
  }
  status.setServerProblem(idleView("$(sync~spin) starting"));
  try {
    await client.start();
    status.attach(client);
    return true;
  } catch {
    // The lookup reported a missing server itself; a crash at start is in the output channel.
    return false;
  }
}

/** Activates the extension (any AnyScript file, or a workspace with a `*.main.any`). */
export async function activate(context: vscode.ExtensionContext): Promise<void> {
  const started = Date.now();
  const channel = vscode.window.createOutputChannel("AnyScript", { log: true });
  const status = new StatusBar();
  context.subscriptions.push(channel, status);

  client = new LanguageClient("anyscript", "AnyScript", serverOptions(context, channel, status), clientOptions(channel));
  client.onDidChangeState((event) => {
    if (event.newState === State.Stopped) {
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
      await startClient(status);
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

  const ok = await startClient(status);
  testLog({ event: "activated", ms: Date.now() - started, serverStarted: ok });
  channel.appendLine(`[client] activated in ${Date.now() - started} ms`);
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
