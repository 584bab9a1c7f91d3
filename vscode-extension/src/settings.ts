/**
 * The `anyscript` settings of the running editor, read through `vscode` and shaped for the server
 * by the pure `config.ts`.
 */
import * as os from "node:os";
import * as vscode from "vscode";
import { didChangeConfigurationParams, serverSettings, type Json, type SettingsContext, type SettingsSection } from "./config";

/** The `anyscript` section as the user set it (user, workspace and folder values merged). */
export function section(): SettingsSection {
  return vscode.workspace.getConfiguration().get<SettingsSection>("anyscript") ?? {};
}

/** The first workspace folder's path, if a folder is open. */
export function firstWorkspaceFolder(): string | undefined {
  return vscode.workspace.workspaceFolders?.[0]?.uri.fsPath;
}

/** What path expansion and the trust rule need. */
export function settingsContext(): SettingsContext {
  return {
    workspaceFolder: firstWorkspaceFolder(),
    homeDir: os.homedir(),
    platform: process.platform,
    env: process.env,
    trusted: vscode.workspace.isTrusted,
  };
}

/** `initializationOptions` for the server. */
export function initializationOptions(): { anyscript: { [key: string]: Json } } {
  return { anyscript: serverSettings(section(), settingsContext()) };
}

/** The `workspace/didChangeConfiguration` payload for the server. */
export function configurationChange(): ReturnType<typeof didChangeConfigurationParams> {
  return didChangeConfigurationParams(section(), settingsContext());
}
