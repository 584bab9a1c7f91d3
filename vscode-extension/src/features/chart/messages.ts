// The messages between the chart panel and its webview. Pure types and guards.

import type { PlotData } from "./data";

/** Host → webview. */
export type ToWebview =
  | { type: "operations"; operations: string[]; operation: string | undefined }
  | { type: "names"; operation: string; names: string[]; picked: string[]; xAxis: string[]; x: string }
  | { type: "plot"; plot: PlotData }
  | { type: "error"; text: string };

/** Webview → host. */
export type FromWebview =
  | { type: "ready" }
  | { type: "operation"; operation: string }
  | { type: "select"; picked: string[]; x: string }
  | { type: "exportCsv" }
  | { type: "exportPng"; dataUrl: string };

function isStringArray(value: unknown): value is string[] {
  return Array.isArray(value) && value.every((item) => typeof item === "string");
}

/** The webview's message, or undefined when it is not one the host knows. */
export function parseFromWebview(message: unknown): FromWebview | undefined {
  if (!message || typeof message !== "object") return undefined;
  const m = message as Record<string, unknown>;
  switch (m["type"]) {
    case "ready":
    case "exportCsv":
      return { type: m["type"] };
    case "operation":
      return typeof m["operation"] === "string" ? { type: "operation", operation: m["operation"] } : undefined;
    case "select":
      return isStringArray(m["picked"]) && typeof m["x"] === "string"
        ? { type: "select", picked: m["picked"], x: m["x"] }
        : undefined;
    case "exportPng":
      return typeof m["dataUrl"] === "string" && m["dataUrl"].startsWith("data:image/png;base64,")
        ? { type: "exportPng", dataUrl: m["dataUrl"] }
        : undefined;
    default:
      return undefined;
  }
}
