/**
 * URIs and paths from the server, turned into the spelling VS Code uses. Pure logic on
 * `vscode-uri` (the URI implementation VS Code itself uses), so the helpers are unit tested
 * without an editor; `vscode.Uri.parse(x.toString())` gives the editor's own object.
 *
 * The language client's default converters (`Uri.toString()` out, `Uri.parse()` in) already keep
 * VS Code's spelling, so the extension installs no custom `uriConverters`: re-encoding there is
 * what made a client and a server disagree about `+` and `%2B`.
 */
import { URI } from "vscode-uri";

/** A Windows drive path: `C:\`, `c:/`, or `C:` alone. */
const DRIVE_PATH = /^[a-zA-Z]:([\\/]|$)/;
/** A UNC path: `\\server\share\...` (or with forward slashes). */
const UNC_PATH = /^[\\/]{2}[^\\/]+[\\/]/;
/** A URI scheme: two or more characters before the colon, so `C:` is not taken for one. */
const SCHEME = /^[a-zA-Z][a-zA-Z0-9+.-]+:/;

/** Whether `path` is spelled as a Windows path (drive letter or UNC), whatever the platform. */
export function isWindowsPath(path: string): boolean {
  return DRIVE_PATH.test(path) || (UNC_PATH.test(path) && path.includes("\\"));
}

/**
 * The `file:` URI of a path the server printed. Windows paths are recognised on every platform
 * (the server may run on Windows while a test runs elsewhere): backslashes become slashes, a drive
 * letter gives `file:///c%3A/...` and a UNC path `file://server/share/...`, as VS Code spells them.
 */
export function uriOfPath(path: string): URI {
  if (isWindowsPath(path) || UNC_PATH.test(path)) {
    const slashed = path.replace(/\\/g, "/");
    return URI.file(slashed);
  }
  return URI.file(path);
}

/** A URI or a path from the server, as a URI (a value with a scheme is parsed, anything else is a path). */
export function uriOfServerValue(value: string): URI {
  return SCHEME.test(value) && !DRIVE_PATH.test(value) ? URI.parse(value) : uriOfPath(value);
}

/**
 * The canonical string of a URI or path: what VS Code's `Uri.toString()` gives after parsing. Two
 * spellings of one file (`+` and `%2B`, `C:` and `c%3A`) give the same key.
 */
export function uriKey(value: string): string {
  return uriOfServerValue(value).toString();
}

/** Whether two URIs or paths name the same document. */
export function sameDocument(a: string, b: string): boolean {
  return uriKey(a) === uriKey(b);
}

/** The last path segment of a URI or path (`Arm2D.main.any`), for display. */
export function baseName(value: string): string {
  const path = uriOfServerValue(value).path;
  const slash = path.lastIndexOf("/");
  return slash >= 0 ? path.slice(slash + 1) : path;
}

/** The path to show a user: the platform's file-system path of a `file:` URI, else the URI. */
export function displayPath(value: string): string {
  const uri = uriOfServerValue(value);
  return uri.scheme === "file" ? uri.fsPath : uri.toString(true);
}
