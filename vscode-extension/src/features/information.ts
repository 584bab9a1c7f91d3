// The read-only documents of Mechanical System Information: their URIs and their text.
// Pure: no `vscode` import.

import type { ModelInformation } from "./protocol";

/** The URI scheme of the information documents. */
export const INFO_SCHEME = "anyscript-info";

/** The parts an information document's URI carries. */
export interface InfoRequest {
  /** The model's document, whose model holds the study. */
  uri: string;
  study: string;
}

/** The URI of the information document of a study (`anyscript-info:/Main.ArmStudy.txt?...`). */
export function infoUri(request: InfoRequest): { path: string; query: string } {
  return {
    path: `/${request.study}.txt`,
    query: new URLSearchParams({ uri: request.uri, study: request.study }).toString(),
  };
}

/** The request back from an information document's query, or undefined when it is not one. */
export function parseInfoQuery(query: string): InfoRequest | undefined {
  const params = new URLSearchParams(query);
  const uri = params.get("uri");
  const study = params.get("study");
  return uri && study ? { uri, study } : undefined;
}

/** The text of the document: the server's `text`, or a plain rendering when it has none. */
export function informationText(study: string, info: ModelInformation | null): string {
  if (info === null) {
    return `${study}: no Mechanical System Information (the study has no mechanical system, or no analysed model holds it).\n`;
  }
  if (typeof info.text === "string" && info.text.length > 0) return info.text;
  // Servers before `text` existed answer the object only.
  return `${JSON.stringify({ ...info, text: undefined }, null, 2)}\n`;
}

/** The study around a cursor: the innermost candidate whose name the object name starts with. */
export function studyAt(objectName: string | null, studies: readonly string[]): string | undefined {
  if (objectName === null) return undefined;
  let best: string | undefined;
  for (const study of studies) {
    const inside = objectName === study || objectName.startsWith(`${study}.`);
    if (inside && (best === undefined || study.length > best.length)) best = study;
  }
  return best;
}
