// The main-file pick and the setting it writes. Pure: no `vscode` import.

import type { MainFile } from "./protocol";

/** A pick entry for one main file. */
export interface MainFilePickItem {
  label: string;
  description: string;
  path: string;
  /** Marks the main file now in use. */
  picked: boolean;
}

function baseName(file: string): string {
  return file.split(/[\\/]/).pop() ?? file;
}

function isInside(file: string, folder: string, separator: string): boolean {
  const normal = (p: string): string => (separator === "\\" ? p.toLowerCase().replace(/\//g, "\\") : p);
  const root = normal(folder).replace(/[\\/]+$/, "");
  return normal(file).startsWith(root + separator);
}

/** The path as the setting keeps it: relative to the workspace folder holding it, else absolute. */
export function mainFilesSetting(file: string, folders: readonly string[], separator: string): string {
  for (const folder of folders) {
    if (isInside(file, folder, separator)) {
      // Forward slashes: the setting is shared between Windows and Linux checkouts.
      return file.slice(folder.replace(/[\\/]+$/, "").length + 1).replace(/\\/g, "/");
    }
  }
  return file;
}

/** The candidates as pick entries, the one in use first and marked. */
export function mainFilePickItems(
  candidates: readonly MainFile[],
  current: readonly MainFile[],
  folders: readonly string[],
  separator: string,
): MainFilePickItem[] {
  const inUse = new Set(current.map((file) => file.path));
  const all = [...current, ...candidates.filter((file) => !inUse.has(file.path))];
  const seen = new Set<string>();
  const items: MainFilePickItem[] = [];
  for (const file of all) {
    if (seen.has(file.path)) continue;
    seen.add(file.path);
    const inUseNow = inUse.has(file.path);
    const where = mainFilesSetting(file.path, folders, separator);
    items.push({
      label: `${inUseNow ? "$(check) " : ""}${baseName(file.path)}`,
      description: where,
      path: file.path,
      picked: inUseNow,
    });
  }
  return items;
}
