// `anyscript.showChart [tree element | {operation, names}]`: which run and series to open the
// chart on.

import * as vscode from "vscode";
import { requireModelDocument, reportError, type Features } from "../context";
import { operationArgument } from "../operations";
import { seriesOfObject } from "../treeModel";
import { firstSeriesChoices } from "./data";
import { ChartPanel } from "./panel";

/** The operations of the model that have run (their output names are known). */
async function ranOperations(features: Features, uri: string): Promise<Map<string, string[]>> {
  const ran = new Map<string, string[]>();
  for (const op of await features.server.operations(uri)) {
    const names = await features.server.outputNames(uri, op.operation).catch(() => null);
    if (names !== null) ran.set(op.operation, names);
  }
  return ran;
}

/** Opens the chart: on a tree node, its series in the last run that recorded any of them. */
export async function showChart(features: Features, extensionUri: vscode.Uri, argument: unknown): Promise<void> {
  const document = requireModelDocument(features);
  if (!document) return;
  const uri = document.toString();
  try {
    const element = argument as { type?: string; node?: { absoluteName?: string } } | undefined;
    const objectName = element?.type === "node" ? element.node?.absoluteName : undefined;
    let operation = objectName ? undefined : operationArgument(argument);
    let names: string[] | undefined = Array.isArray((argument as { names?: unknown })?.names)
      ? ((argument as { names: unknown[] }).names.filter((n) => typeof n === "string") as string[])
      : undefined;
    if (!operation) {
      const ran = await ranOperations(features, uri);
      const last = features.middleware.lastRun;
      // The last run first; it is also among the runs, so the list is made unique before a
      // single run is taken without asking.
      const order = [...new Set([...(last && ran.has(last.operation) ? [last.operation] : []), ...ran.keys()])];
      if (objectName) {
        operation = order.find((op) => (ran.get(op) ?? []).some((name) => seriesOfObject(name, objectName)));
        if (!operation) {
          void vscode.window.showInformationMessage(`AnyScript: no run recorded series of ${objectName}.`);
          return;
        }
        names = (ran.get(operation) ?? []).filter((name) => seriesOfObject(name, objectName));
      } else if (order.length <= 1) {
        operation = order[0];
      } else {
        operation = await vscode.window.showQuickPick(order, { title: "AnyScript: Show Chart of a run" });
        if (!operation) return;
      }
    }
    if (!operation) {
      void vscode.window.showInformationMessage("AnyScript: no study has run yet. Run one (its code lens or \"AnyScript: Run Operation\"), then open the chart.");
      return;
    }
    // Told nothing to plot, and nothing plotted yet: ask for a first series (the chart's list
    // adds more), so the chart never opens empty.
    if (!names && !ChartPanel.isPlotting(operation)) {
      const available = (await features.server.outputNames(uri, operation).catch(() => null)) ?? [];
      const choices = firstSeriesChoices(available);
      if (choices.length > 0) {
        const first = await vscode.window.showQuickPick(choices, {
          title: `AnyScript: Show Chart of ${operation}`,
          placeHolder: "A series to plot (tick more in the chart's list)",
        });
        if (first) names = [first];
      }
    }
    await ChartPanel.show(features, extensionUri, names ? { uri, operation, names } : { uri, operation });
  } catch (error) {
    reportError("Show Chart", error);
  }
}
