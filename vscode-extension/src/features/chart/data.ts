// The chart's data shaping: series of a run flattened to plottable columns (one per vector
// component), aligned on an x axis that is `t` or another column, and the CSV export.
// Pure: no `vscode` import; the webview gets the result ready to plot.

import type { SeriesValue, StudyOutput } from "../protocol";

/** One plottable column: a scalar series, or one component of a vector or matrix series. */
export interface Column {
  name: string;
  values: number[];
}

/** What the webview plots: x values and the series against them, all of the same length. */
export interface PlotData {
  xName: string;
  x: number[];
  series: Column[];
}

/** The name of the time axis in a study's output. */
export const TIME = "t";

function flattenInto(value: SeriesValue, out: number[]): void {
  if (Array.isArray(value)) {
    for (const item of value) flattenInto(item, out);
  } else {
    out.push(typeof value === "number" && Number.isFinite(value) ? value : Number.NaN);
  }
}

/** One step's value flattened row-major (as `lsp-check --output` names CSV columns). */
export function flatten(value: SeriesValue): number[] {
  const out: number[] = [];
  flattenInto(value, out);
  return out;
}

/**
 * The columns of one series: itself when every step is a number, else one column per
 * component, `name[0]`, `name[1]`, ... (a step with fewer components gets NaN there).
 */
export function seriesColumns(name: string, steps: readonly SeriesValue[]): Column[] {
  if (steps.every((step) => !Array.isArray(step))) {
    return [{ name, values: steps.map((step) => flatten(step)[0] ?? Number.NaN) }];
  }
  const rows = steps.map(flatten);
  const width = Math.max(0, ...rows.map((row) => row.length));
  const columns: Column[] = [];
  for (let i = 0; i < width; i++) {
    columns.push({ name: `${name}[${i}]`, values: rows.map((row) => row[i] ?? Number.NaN) });
  }
  return columns;
}

/** Every column of an output, `t` first, then the series in the output's order. */
export function outputColumns(output: StudyOutput): Column[] {
  const columns: Column[] = [];
  const time = output[TIME];
  if (time) columns.push(...seriesColumns(TIME, time));
  for (const [name, steps] of Object.entries(output)) {
    if (name !== TIME) columns.push(...seriesColumns(name, steps));
  }
  return columns;
}

/** The columns a picked name stands for: the column itself, or all components of a series. */
export function columnsOf(columns: readonly Column[], picked: string): Column[] {
  const exact = columns.filter((column) => column.name === picked);
  if (exact.length > 0) return exact;
  return columns.filter((column) => column.name.startsWith(`${picked}[`));
}

/**
 * The plot of the picked names against `xName`. The points are put in ascending x order (the
 * chart's zoom and cursor need a sorted x); points whose x is not a number are left out.
 */
export function buildPlot(columns: readonly Column[], picked: readonly string[], xName: string): PlotData {
  const xColumn = columns.find((column) => column.name === xName) ?? columns.find((c) => c.name === TIME);
  const series: Column[] = [];
  const seen = new Set<string>();
  for (const name of picked) {
    for (const column of columnsOf(columns, name)) {
      if (!seen.has(column.name)) {
        seen.add(column.name);
        series.push(column);
      }
    }
  }
  if (!xColumn) return { xName, x: [], series: series.map((s) => ({ name: s.name, values: [] })) };
  const order = xColumn.values
    .map((value, index) => ({ value, index }))
    .filter((point) => Number.isFinite(point.value))
    .sort((a, b) => a.value - b.value || a.index - b.index)
    .map((point) => point.index);
  return {
    xName: xColumn.name,
    x: order.map((i) => xColumn.values[i] as number),
    series: series.map((s) => ({ name: s.name, values: order.map((i) => s.values[i] ?? Number.NaN) })),
  };
}

function csvField(text: string): string {
  return /[",\n\r]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
}

function csvNumber(value: number | undefined): string {
  return value === undefined || !Number.isFinite(value) ? "" : String(value);
}

/** The plot as CSV: a header of names (x first), then one line per point. */
export function plotCsv(plot: PlotData): string {
  const header = [plot.xName, ...plot.series.map((s) => s.name)].map(csvField).join(",");
  const lines = [header];
  for (let i = 0; i < plot.x.length; i++) {
    lines.push([csvNumber(plot.x[i]), ...plot.series.map((s) => csvNumber(s.values[i]))].join(","));
  }
  return `${lines.join("\n")}\n`;
}

/** The names the x-axis picker offers: `t` first, then every scalar column. */
export function xAxisChoices(columns: readonly Column[]): string[] {
  const names = columns.map((column) => column.name);
  return names.includes(TIME) ? [TIME, ...names.filter((n) => n !== TIME)] : names;
}

/** The names matching a filter: every space-separated word occurs in the name (any case). */
export function filterNames(names: readonly string[], query: string): string[] {
  const words = query.toLowerCase().split(/\s+/).filter((word) => word.length > 0);
  if (words.length === 0) return [...names];
  return names.filter((name) => {
    const lower = name.toLowerCase();
    return words.every((word) => lower.includes(word));
  });
}

/**
 * The series offered when the chart opens: the study's peak muscle activity and the muscles'
 * forces first (what a run is usually looked at for), then the rest in the server's order.
 */
export function firstSeriesChoices(names: readonly string[]): string[] {
  const rank = (name: string): number => (name.endsWith(".MaxMuscleActivity") ? 0 : name.endsWith(".Fm") ? 1 : 2);
  return names
    .filter((name) => name !== TIME)
    .map((name, index) => ({ name, index }))
    .sort((a, b) => rank(a.name) - rank(b.name) || a.index - b.index)
    .map((entry) => entry.name);
}
