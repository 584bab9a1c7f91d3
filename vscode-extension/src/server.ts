/**
 * Finding the language server binary. Pure logic: no `vscode` import, so the lookup is unit
 * tested for every platform with a fake file system.
 *
 * Order: the `anyscript.server.path` setting, then the binary bundled inside the extension
 * (`server/anyscript-lsp[.exe]`), then `anyscript-lsp` on PATH.
 */
import * as path from "node:path";

/** Where a server binary was found. */
export type ServerSource = "setting" | "bundled" | "path";

/** The file system and environment the lookup reads, injectable for tests. */
export interface LookupHost {
  /** `process.platform` of the machine the server runs on. */
  platform: NodeJS.Platform;
  /** Environment variables (PATH, PATHEXT). Names are matched case-insensitively on win32. */
  env: Record<string, string | undefined>;
  /** The user's home directory, for a leading `~`. */
  homeDir: string;
  /** Whether `file` exists and is a regular file. */
  isFile(file: string): boolean;
}

/** What the lookup is given besides the host. */
export interface LookupRequest {
  /** The `anyscript.server.path` setting (empty or undefined when unset). */
  settingPath?: string | null;
  /** The first workspace folder's path, for `${workspaceFolder}` and relative settings. */
  workspaceFolder?: string;
  /** The extension's install directory (holds `server/`). */
  extensionPath: string;
}

/** A successful lookup. */
export interface ServerFound {
  kind: "found";
  /** Absolute path of the binary. */
  path: string;
  source: ServerSource;
  /** Every place looked at, in order, for the log. */
  tried: string[];
}

/** A failed lookup: `message` names the places tried and how to fix it. */
export interface ServerMissing {
  kind: "missing";
  message: string;
  tried: string[];
  /** Set when the setting names a file that does not exist (the setting is then the fix). */
  settingProblem?: string;
}

/** The result of {@link findServer}. */
export type LookupResult = ServerFound | ServerMissing;

/** The binary's file name on `platform`. */
export function serverFileName(platform: NodeJS.Platform, base = "anyscript-lsp"): string {
  return platform === "win32" ? `${base}.exe` : base;
}

/** `path` functions of the platform, so a win32 lookup can be tested on Linux. */
export function pathApi(platform: NodeJS.Platform): path.PlatformPath {
  return platform === "win32" ? path.win32 : path.posix;
}

/** Reads an environment variable; Windows names are case-insensitive (`Path`, `PATH`). */
export function envVar(
  env: Record<string, string | undefined>,
  name: string,
  platform: NodeJS.Platform,
): string | undefined {
  if (platform !== "win32") {
    return env[name];
  }
  const wanted = name.toUpperCase();
  for (const [key, value] of Object.entries(env)) {
    if (key.toUpperCase() === wanted) {
      return value;
    }
  }
  return undefined;
}

/**
 * Expands a leading `~` and `${workspaceFolder}`, `${userHome}` and `${env:NAME}` in a setting
 * value, then makes a relative result absolute against the workspace folder (when there is one).
 */
export function expandPath(
  value: string,
  context: { workspaceFolder?: string; homeDir: string; platform: NodeJS.Platform; env?: Record<string, string | undefined> },
): string {
  const p = pathApi(context.platform);
  let text = value.trim();
  text = text.replace(/\$\{(workspaceFolder|userHome|env:([^}]+))\}/g, (whole, name: string, envName?: string) => {
    if (name === "workspaceFolder") {
      return context.workspaceFolder ?? whole;
    }
    if (name === "userHome") {
      return context.homeDir;
    }
    return (envName && context.env ? envVar(context.env, envName, context.platform) : undefined) ?? "";
  });
  if (text === "~" || text.startsWith("~/") || (context.platform === "win32" && text.startsWith("~\\"))) {
    text = context.homeDir + text.slice(1);
  }
  if (!p.isAbsolute(text) && context.workspaceFolder) {
    text = p.resolve(context.workspaceFolder, text);
  }
  return text;
}

/**
 * Searches PATH for `name` as the shell would: on win32 with each PATHEXT extension (a name that
 * already has one of them is also tried as is), elsewhere the plain name.
 */
export function searchPath(name: string, host: LookupHost): string[] {
  const p = pathApi(host.platform);
  const delimiter = host.platform === "win32" ? ";" : ":";
  const dirs = (envVar(host.env, "PATH", host.platform) ?? "")
    .split(delimiter)
    .map((dir) => dir.trim().replace(/^"(.*)"$/, "$1"))
    .filter((dir) => dir.length > 0);
  let names = [name];
  if (host.platform === "win32") {
    const exts = (envVar(host.env, "PATHEXT", host.platform) ?? ".COM;.EXE;.BAT;.CMD")
      .split(";")
      .map((ext) => ext.trim())
      .filter((ext) => ext.length > 0);
    const hasExt = exts.some((ext) => name.toLowerCase().endsWith(ext.toLowerCase()));
    names = hasExt ? [name] : exts.map((ext) => name + ext.toLowerCase());
  }
  const candidates: string[] = [];
  for (const dir of dirs) {
    for (const file of names) {
      candidates.push(p.join(dir, file));
    }
  }
  return candidates;
}

/** Looks for the server in the three places, in order. */
export function findServer(request: LookupRequest, host: LookupHost): LookupResult {
  const p = pathApi(host.platform);
  const tried: string[] = [];
  const setting = request.settingPath?.trim();
  if (setting) {
    const file = expandPath(setting, { ...request, homeDir: host.homeDir, platform: host.platform, env: host.env });
    tried.push(`setting anyscript.server.path: ${file}`);
    if (host.isFile(file)) {
      return { kind: "found", path: file, source: "setting", tried };
    }
    // A wrong setting is an error of its own: silently falling back to another server would
    // hide the user's mistake behind a server of a different version.
    const settingProblem = `The setting anyscript.server.path is "${setting}", but there is no file at ${file}.`;
    return { kind: "missing", message: `${settingProblem} Fix the setting or clear it to use the bundled server.`, tried, settingProblem };
  }
  const bundled = p.join(request.extensionPath, "server", serverFileName(host.platform));
  tried.push(`bundled: ${bundled}`);
  if (host.isFile(bundled)) {
    return { kind: "found", path: bundled, source: "bundled", tried };
  }
  // On win32 the PATHEXT search adds `.exe`, so the plain name is what is looked up.
  const onPath = searchPath("anyscript-lsp", host);
  tried.push(`PATH: ${serverFileName(host.platform)} in ${onPath.length === 0 ? "(PATH is empty)" : "each PATH directory"}`);
  for (const file of onPath) {
    if (host.isFile(file)) {
      return { kind: "found", path: file, source: "path", tried };
    }
  }
  const message =
    "The AnyScript language server (anyscript-lsp) was not found. Looked in: " +
    `1. the setting anyscript.server.path (not set); 2. the server bundled with the extension (${bundled}, ` +
    "absent: this .vsix has no server for this platform); 3. anyscript-lsp on PATH (not found). " +
    "Install the .vsix for your platform, or set anyscript.server.path to the anyscript-lsp binary.";
  return { kind: "missing", message, tried };
}
