/**
 * Entry point: the output channel, the status bar, the language client (`client.ts`), the
 * settings forwarding and the core commands; then the features (`features/`).
 */
import * as vscode from "vscode";
import { ServerClient } from "./client";
import { RESTART_SETTINGS } from "./config";
import { registerFeatures } from "./features";
import { StatusBar } from "./status";
import { testLog } from "./testLog";

let server: ServerClient | undefined;

/** Activates the extension (any AnyScript file, or a workspace with a `*.main.any`). */
export async function activate(context: vscode.ExtensionContext): Promise<void> {
  const started = performance.now();
  const channel = vscode.window.createOutputChannel("AnyScript", { log: true });
  const status = new StatusBar();
  context.subscriptions.push(channel, status);
  const client = new ServerClient(context, channel, status);
  server = client;

  context.subscriptions.push(
    vscode.commands.registerCommand("anyscript.restartServer", () => client.restart()),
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
          .showInformationMessage("An AnyScript server setting changed. Restart the server to use it?", "Restart")
          .then((choice) => (choice ? client.restart() : undefined));
      }
      client.sendSettings();
    }),
    // Trust granted: runs may now be enabled.
    vscode.workspace.onDidGrantWorkspaceTrust(() => client.sendSettings()),
  );

  const ok = await client.start();
  const ms = Math.round(performance.now() - started);
  testLog({ event: "activated", ms, serverStarted: ok });
  channel.appendLine(`[client] activated in ${ms} ms (server ${ok ? "started" : "not started"})`);
  registerFeatures(context, client.client);
}

/** Stops the server with the extension. */
export async function deactivate(): Promise<void> {
  await server?.stop();
  server = undefined;
}
