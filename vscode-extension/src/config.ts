/**
 * The `anyscript` settings as the server receives them. Pure logic (no `vscode` import): the
 * extension reads the section, this module expands and resolves paths, and the result goes to the
 * server as `initializationOptions` and in every `workspace/didChangeConfiguration`.
 */
import { expandPath } from "./server";

/** A JSON value, as settings hold them. */
export type Json = null | boolean | number | string | Json[] | { [key: string]: Json };

/** The `anyscript` section as VS Code gives it (every key optional: a user may set anything). */
export type SettingsSection = { [key: string]: Json | undefined };

/** What path expansion needs to know about the workspace. */
export interface SettingsContext {
  /** The first workspace folder's path (relative paths resolve against it). */
  workspaceFolder?: string;
  homeDir: string;
  platform: NodeJS.Platform;
  env?: Record<string, string | undefined>;
  /** Whether the workspace is trusted; untrusted workspaces never run studies. */
  trusted: boolean;
}

/** Settings that only the client reads; a change to them needs a server restart. */
export const RESTART_SETTINGS = ["anyscript.server.path", "anyscript.server.extraArgs"] as const;

function isObject(value: Json | undefined): value is { [key: string]: Json } {
  return typeof value === "object" && value !== null && !Array.isArray(value);
}

function expand(value: string, context: SettingsContext): string {
  return expandPath(value, context);
}

/**
 * The section to send: a deep copy of `section` where `mainFiles` entries and `pathMacros` values
 * are expanded (`~`, `${workspaceFolder}`, `${userHome}`, `${env:NAME}`) and made absolute,
 * `run.enabled` is forced to `false` in an untrusted workspace, and `workspaceTrusted` says
 * whether the workspace is trusted (the server then answers runs with "disabled in an untrusted
 * workspace").
 */
export function serverSettings(section: SettingsSection, context: SettingsContext): { [key: string]: Json } {
  const result: { [key: string]: Json } = JSON.parse(JSON.stringify(section ?? {}));
  const mainFiles = result["mainFiles"];
  if (Array.isArray(mainFiles)) {
    result["mainFiles"] = mainFiles
      .filter((file): file is string => typeof file === "string" && file.trim().length > 0)
      .map((file) => expand(file, context));
  }
  const macros = result["pathMacros"];
  if (isObject(macros)) {
    const expanded: { [key: string]: Json } = {};
    for (const [name, dir] of Object.entries(macros)) {
      expanded[name] = typeof dir === "string" ? expand(dir, context) : dir;
    }
    result["pathMacros"] = expanded;
  }
  const run: { [key: string]: Json } = isObject(result["run"]) ? result["run"] : {};
  if (!context.trusted) {
    run["enabled"] = false;
  }
  result["run"] = run;
  // Said apart from `run.enabled`, so that the server can tell the user why nothing runs.
  result["workspaceTrusted"] = context.trusted;
  return result;
}

/** The payload of `workspace/didChangeConfiguration`. */
export function didChangeConfigurationParams(section: SettingsSection, context: SettingsContext): { settings: { anyscript: { [key: string]: Json } } } {
  return { settings: { anyscript: serverSettings(section, context) } };
}

/** Extra arguments for the server from `anyscript.server.extraArgs` (non-strings dropped). */
export function extraArgs(section: SettingsSection): string[] {
  const server = section["server"];
  const args = isObject(server) ? server["extraArgs"] : undefined;
  return Array.isArray(args) ? args.filter((arg): arg is string => typeof arg === "string") : [];
}

/** `anyscript.server.path`, or undefined when unset or empty. */
export function serverPathSetting(section: SettingsSection): string | undefined {
  const server = section["server"];
  const value = isObject(server) ? server["path"] : undefined;
  return typeof value === "string" && value.trim().length > 0 ? value : undefined;
}
