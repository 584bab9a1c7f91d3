// The "AnyScript Chart" webview panel: pick series of a run, plot them against `t` or another
// series, zoom, toggle, export CSV and PNG. The data comes from `anyscript.studyOutput`; the
// webview (out/webview/chart.js, uPlot bundled) only draws.

import * as vscode from "vscode";
import { testLog } from "../../testLog";
import type { Features } from "../context";
import { buildPlot, outputColumns, plotCsv, TIME, xAxisChoices, type Column, type PlotData } from "./data";
import { parseFromWebview, type ToWebview } from "./messages";

/** What to show: the operation's run, and the series to plot first. */
export interface ChartRequest {
  uri: string;
  operation: string;
  names?: string[];
}

function nonce(): string {
  const letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  let text = "";
  for (let i = 0; i < 32; i++) text += letters.charAt(Math.floor(Math.random() * letters.length));
  return text;
}

/** The single chart panel (AnyBody has one chart view per run too). */
export class ChartPanel implements vscode.Disposable {
  private static current: ChartPanel | undefined;
  private readonly disposables: vscode.Disposable[] = [];
  private uri = "";
  private operation = "";
  private operations: string[] = [];
  private names: string[] = [];
  private columns: Column[] = [];
  private picked: string[] = [];
  private x = TIME;
  private plot: PlotData | undefined;
  private ready = false;
  private disposed = false;
  /** The last problem to show (kept until the webview is ready to show it). */
  private problem: string | undefined;

  private constructor(
    private readonly panel: vscode.WebviewPanel,
    private readonly features: Features,
    extensionUri: vscode.Uri,
  ) {
    panel.webview.html = this.html(panel.webview, extensionUri);
    this.disposables.push(
      panel.onDidDispose(() => this.dispose()),
      panel.webview.onDidReceiveMessage((message: unknown) => void this.onMessage(message)),
    );
  }

  /** Shows the panel (creating it) for a run. */
  static async show(features: Features, extensionUri: vscode.Uri, request: ChartRequest): Promise<void> {
    if (!ChartPanel.current) {
      const panel = vscode.window.createWebviewPanel("anyscript.chart", "AnyScript Chart", vscode.ViewColumn.Beside, {
        enableScripts: true,
        retainContextWhenHidden: true,
        localResourceRoots: [vscode.Uri.joinPath(extensionUri, "out", "webview"), vscode.Uri.joinPath(extensionUri, "media")],
      });
      ChartPanel.current = new ChartPanel(panel, features, extensionUri);
    } else {
      ChartPanel.current.panel.reveal(undefined, true);
    }
    await ChartPanel.current.load(request);
  }

  /** Whether the open panel already plots series of that operation. */
  static isPlotting(operation: string): boolean {
    const panel = ChartPanel.current;
    return panel !== undefined && panel.operation === operation && panel.picked.length > 0;
  }

  /** After a run: the open panel reloads that operation's series (keeping the picked ones). */
  static async runFinished(uri: string, operation: string): Promise<void> {
    const panel = ChartPanel.current;
    if (!panel) return;
    if (panel.operation === operation || panel.operation === "") {
      await panel.load({ uri, operation, names: panel.picked });
    } else {
      panel.operations = await panel.ranOperations(uri);
      panel.post({ type: "operations", operations: panel.operations, operation: panel.operation });
    }
  }

  /** The operations of the model that have a run to show. */
  private async ranOperations(uri: string): Promise<string[]> {
    const all = await this.features.server.operations(uri).catch(() => []);
    const ran: string[] = [];
    for (const op of all) {
      const names = await this.features.server.outputNames(uri, op.operation).catch(() => null);
      if (names !== null) ran.push(op.operation);
    }
    return ran;
  }

  private async load(request: ChartRequest): Promise<void> {
    // Shown again for the same run without names: keep what is plotted.
    const wanted = request.names ?? (request.operation === this.operation ? this.picked : []);
    this.uri = request.uri;
    this.operation = request.operation;
    this.operations = await this.ranOperations(request.uri);
    if (!this.operations.includes(request.operation)) this.operations.unshift(request.operation);
    const names = await this.features.server.outputNames(request.uri, request.operation).catch(() => null);
    this.columns = [];
    if (names === null) {
      // A server without `anyscript.outputNames`, or an operation that never ran: ask for all.
      const output = await this.features.server.studyOutput(request.uri, request.operation).catch(() => null);
      if (!output) {
        this.names = [];
        this.picked = [];
        this.problem = `${request.operation} has not run yet: run it first (its code lens or "AnyScript: Run Operation").`;
        this.sendNames();
        this.post({ type: "error", text: this.problem });
        return;
      }
      this.columns = outputColumns(output);
      this.names = Object.keys(output).filter((name) => name !== TIME);
    } else {
      this.names = names.filter((name) => name !== TIME);
    }
    this.problem = undefined;
    this.picked = wanted.filter((name) => this.names.includes(name) || this.names.some((n) => name.startsWith(`${n}[`)));
    if (!this.columns.some((c) => c.name === this.x) && this.x !== TIME) this.x = TIME;
    await this.fetch([...this.picked, this.x]);
    this.sendNames();
    this.sendPlot();
  }

  /** Fetches the series not held yet (the base names of `name[i]` components). */
  private async fetch(names: string[]): Promise<void> {
    const held = new Set(this.columns.map((c) => c.name.replace(/\[\d+\]$/, "")));
    const missing = [...new Set(names.map((n) => n.replace(/\[\d+\]$/, "")))].filter((n) => !held.has(n));
    if (missing.length === 0 && held.has(TIME)) return;
    const output = await this.features.server.studyOutput(this.uri, this.operation, missing).catch(() => null);
    if (!output) return;
    const fresh = outputColumns(output).filter((column) => !this.columns.some((c) => c.name === column.name));
    this.columns.push(...fresh);
  }

  private sendNames(): void {
    const xAxis = xAxisChoices(this.columns);
    this.post({ type: "names", operation: this.operation, names: this.names, picked: this.picked, xAxis, x: this.x });
    this.post({ type: "operations", operations: this.operations, operation: this.operation });
  }

  private sendPlot(): void {
    this.plot = buildPlot(this.columns, this.picked, this.x);
    this.post({ type: "plot", plot: this.plot });
    // Logged once the webview has it: the e2e reads this as "a series is on screen".
    if (this.ready && this.plot.series.length > 0) {
      testLog({ event: "chart", operation: this.operation, x: this.plot.xName, series: this.plot.series.map((s) => s.name) });
    }
  }

  private async onMessage(raw: unknown): Promise<void> {
    const message = parseFromWebview(raw);
    if (!message) return;
    switch (message.type) {
      case "ready":
        this.ready = true;
        this.sendNames();
        if (this.problem) this.post({ type: "error", text: this.problem });
        else this.sendPlot();
        break;
      case "operation":
        await this.load({ uri: this.uri, operation: message.operation, names: this.picked });
        break;
      case "select":
        this.picked = message.picked;
        this.x = message.x;
        await this.fetch([...this.picked, this.x]);
        this.sendNames();
        this.sendPlot();
        break;
      case "exportCsv":
        await this.save("csv", new TextEncoder().encode(plotCsv(this.plot ?? buildPlot(this.columns, this.picked, this.x))));
        break;
      case "exportPng":
        await this.save("png", Buffer.from(message.dataUrl.slice(message.dataUrl.indexOf(",") + 1), "base64"));
        break;
    }
  }

  private async save(extension: "csv" | "png", bytes: Uint8Array): Promise<void> {
    const folder = vscode.workspace.workspaceFolders?.[0]?.uri;
    const base = `${this.operation || "chart"}.${extension}`;
    const target = await vscode.window.showSaveDialog({
      defaultUri: folder ? vscode.Uri.joinPath(folder, base) : undefined,
      filters: extension === "csv" ? { "CSV": ["csv"] } : { "PNG image": ["png"] },
      title: `Export the chart as ${extension.toUpperCase()}`,
    });
    if (!target) return;
    await vscode.workspace.fs.writeFile(target, bytes);
    vscode.window.setStatusBarMessage(`$(check) Chart exported to ${target.fsPath}`, 4000);
  }

  private post(message: ToWebview): void {
    // Until its script has said "ready" the webview drops messages; "ready" sends everything.
    if (this.ready && !this.disposed) void this.panel.webview.postMessage(message);
  }

  private html(webview: vscode.Webview, extensionUri: vscode.Uri): string {
    const script = webview.asWebviewUri(vscode.Uri.joinPath(extensionUri, "out", "webview", "chart.js"));
    const style = webview.asWebviewUri(vscode.Uri.joinPath(extensionUri, "out", "webview", "chart.css"));
    const own = webview.asWebviewUri(vscode.Uri.joinPath(extensionUri, "media", "chart.css"));
    const n = nonce();
    // No network: only the extension's own files, and scripts with this page's nonce.
    const csp = [
      "default-src 'none'",
      `img-src ${webview.cspSource} data:`,
      `style-src ${webview.cspSource}`,
      `script-src 'nonce-${n}'`,
    ].join("; ");
    return `<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="UTF-8">
<meta http-equiv="Content-Security-Policy" content="${csp}">
<meta name="viewport" content="width=device-width, initial-scale=1.0">
<link rel="stylesheet" href="${style.toString()}">
<link rel="stylesheet" href="${own.toString()}">
<title>AnyScript Chart</title>
</head>
<body>
<div id="app">
  <aside id="side">
    <label>Operation <select id="operation"></select></label>
    <label>x axis <select id="xaxis"></select></label>
    <input id="filter" type="search" placeholder="Filter series">
    <ul id="names"></ul>
  </aside>
  <main id="main">
    <div id="toolbar">
      <button id="reset" type="button" title="Show all points (or double-click the chart)">Reset zoom</button>
      <button id="csv" type="button">Export CSV</button>
      <button id="png" type="button">Export PNG</button>
      <span id="message"></span>
    </div>
    <div id="chart"></div>
  </main>
</div>
<script nonce="${n}" src="${script.toString()}"></script>
</body>
</html>`;
  }

  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    if (ChartPanel.current === this) ChartPanel.current = undefined;
    this.panel.dispose();
    for (const d of this.disposables.splice(0)) d.dispose();
  }
}
