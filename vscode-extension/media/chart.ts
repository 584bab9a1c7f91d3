// The chart webview's script: draws what the host sends with uPlot (bundled, no network) and
// sends back the user's picks and exports. Data shaping lives on the host side (data.ts).

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { filterNames, type PlotData } from "../src/features/chart/data";
import type { FromWebview, ToWebview } from "../src/features/chart/messages";

interface VsCodeApi {
  postMessage(message: FromWebview): void;
}
declare function acquireVsCodeApi(): VsCodeApi;

const vscode = acquireVsCodeApi();

function element<T extends HTMLElement>(id: string): T {
  const found = document.getElementById(id);
  if (!found) throw new Error(`the chart page has no #${id}`);
  return found as T;
}

const operationSelect = element<HTMLSelectElement>("operation");
const xSelect = element<HTMLSelectElement>("xaxis");
const filterInput = element<HTMLInputElement>("filter");
const namesList = element<HTMLUListElement>("names");
const chartBox = element<HTMLDivElement>("chart");
const messageLine = element<HTMLSpanElement>("message");

let names: string[] = [];
let picked = new Set<string>();
let plot: PlotData | undefined;
let chart: uPlot | undefined;

/** A colour from VS Code's theme (canvas strokes need real colour strings, not var()). */
function themeColour(variable: string, fallback: string): string {
  const value = getComputedStyle(document.body).getPropertyValue(variable).trim();
  return value.length > 0 ? value : fallback;
}

function seriesColours(): string[] {
  return [
    themeColour("--vscode-charts-blue", "#3794ff"),
    themeColour("--vscode-charts-red", "#f14c4c"),
    themeColour("--vscode-charts-green", "#89d185"),
    themeColour("--vscode-charts-yellow", "#cca700"),
    themeColour("--vscode-charts-orange", "#d18616"),
    themeColour("--vscode-charts-purple", "#b180d7"),
    themeColour("--vscode-charts-foreground", "#cccccc"),
  ];
}

function sendSelection(): void {
  vscode.postMessage({ type: "select", picked: [...picked], x: xSelect.value || "t" });
}

function renderNames(): void {
  namesList.replaceChildren();
  for (const name of filterNames(names, filterInput.value)) {
    const item = document.createElement("li");
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.checked = picked.has(name);
    box.addEventListener("change", () => {
      if (box.checked) picked.add(name);
      else picked.delete(name);
      sendSelection();
    });
    label.append(box, document.createTextNode(name));
    label.title = name;
    item.append(label);
    namesList.append(item);
  }
}

function fillSelect(select: HTMLSelectElement, options: string[], value: string | undefined): void {
  select.replaceChildren(
    ...options.map((option) => {
      const entry = document.createElement("option");
      entry.value = option;
      entry.textContent = option;
      return entry;
    }),
  );
  if (value !== undefined) select.value = value;
}

function chartSize(): { width: number; height: number } {
  const box = chartBox.getBoundingClientRect();
  return { width: Math.max(200, Math.floor(box.width)), height: Math.max(150, Math.floor(window.innerHeight - box.top - 70)) };
}

function draw(data: PlotData): void {
  plot = data;
  chart?.destroy();
  chart = undefined;
  chartBox.replaceChildren();
  if (data.series.length === 0) {
    messageLine.textContent = names.length > 0 ? "Pick series to plot." : "";
    return;
  }
  messageLine.textContent = "Drag to zoom, double-click or Reset zoom to show all; click a legend entry to hide it.";
  const colours = seriesColours();
  const foreground = themeColour("--vscode-foreground", "#cccccc");
  const grid = themeColour("--vscode-editorWidget-border", "rgba(128,128,128,0.35)");
  const axis = { stroke: foreground, grid: { stroke: grid, width: 1 }, ticks: { stroke: grid, width: 1 } };
  const options: uPlot.Options = {
    ...chartSize(),
    scales: { x: { time: false } },
    cursor: { drag: { x: true, y: false } },
    axes: [{ ...axis, label: data.xName }, axis],
    series: [
      { label: data.xName },
      ...data.series.map((s, i) => ({ label: s.name, stroke: colours[i % colours.length], width: 1.5 })),
    ],
  };
  const values: uPlot.AlignedData = [data.x, ...data.series.map((s) => s.values.map((v) => (Number.isFinite(v) ? v : null)))];
  chart = new uPlot(options, values, chartBox);
}

/** The canvas with the theme's background and a legend, as PNG. */
function pngDataUrl(): string | undefined {
  if (!chart || !plot) return undefined;
  const source = chart.ctx.canvas;
  const lineHeight = 18 * devicePixelRatio;
  const canvas = document.createElement("canvas");
  canvas.width = source.width;
  canvas.height = source.height + lineHeight * (plot.series.length + 1);
  const context = canvas.getContext("2d");
  if (!context) return undefined;
  context.fillStyle = themeColour("--vscode-editor-background", "#1e1e1e");
  context.fillRect(0, 0, canvas.width, canvas.height);
  context.drawImage(source, 0, 0);
  context.font = `${12 * devicePixelRatio}px sans-serif`;
  const colours = seriesColours();
  plot.series.forEach((series, i) => {
    context.fillStyle = colours[i % colours.length] ?? "#888";
    context.fillText(`— ${series.name}`, 10, source.height + lineHeight * (i + 1));
  });
  return canvas.toDataURL("image/png");
}

window.addEventListener("message", (event: MessageEvent<ToWebview>) => {
  const message = event.data;
  switch (message.type) {
    case "operations":
      fillSelect(operationSelect, message.operations, message.operation);
      break;
    case "names":
      names = message.names;
      picked = new Set(message.picked);
      fillSelect(xSelect, message.xAxis, message.x);
      renderNames();
      break;
    case "plot":
      draw(message.plot);
      break;
    case "error":
      chart?.destroy();
      chart = undefined;
      chartBox.replaceChildren();
      messageLine.textContent = message.text;
      break;
  }
});

operationSelect.addEventListener("change", () => vscode.postMessage({ type: "operation", operation: operationSelect.value }));
xSelect.addEventListener("change", sendSelection);
filterInput.addEventListener("input", renderNames);
element<HTMLButtonElement>("reset").addEventListener("click", () => {
  if (chart && plot && plot.x.length > 0) chart.setScale("x", { min: plot.x[0] as number, max: plot.x[plot.x.length - 1] as number });
});
element<HTMLButtonElement>("csv").addEventListener("click", () => vscode.postMessage({ type: "exportCsv" }));
element<HTMLButtonElement>("png").addEventListener("click", () => {
  const dataUrl = pngDataUrl();
  if (dataUrl) vscode.postMessage({ type: "exportPng", dataUrl });
});
new ResizeObserver(() => chart?.setSize(chartSize())).observe(chartBox);

vscode.postMessage({ type: "ready" });
