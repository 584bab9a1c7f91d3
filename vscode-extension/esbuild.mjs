// Bundles the extension into one CommonJS file (out/extension.js), and the chart webview's
// script into out/webview/: the .vsix then needs no node_modules. `vscode` is provided by the editor at run time, so it stays external.
import * as esbuild from "esbuild";

const watch = process.argv.includes("--watch");
const production = process.argv.includes("--production");

/** @type {import("esbuild").BuildOptions} */
const options = {
  entryPoints: ["src/extension.ts"],
  bundle: true,
  outfile: "out/extension.js",
  external: ["vscode"],
  format: "cjs",
  platform: "node",
  target: "node20",
  sourcemap: production ? false : "linked",
  minify: production,
  logLevel: "info",
};

/**
 * The chart webview's script (out/webview/chart.js) with uPlot and its CSS (out/webview/chart.css)
 * bundled in: the webview's content security policy lets it load only the extension's files.
 * @type {import("esbuild").BuildOptions}
 */
const webview = {
  entryPoints: ["media/chart.ts"],
  bundle: true,
  outdir: "out/webview",
  format: "iife",
  platform: "browser",
  target: "es2022",
  sourcemap: production ? false : "linked",
  minify: production,
  logLevel: "info",
};

if (watch) {
  for (const build of [options, webview]) {
    const context = await esbuild.context(build);
    await context.watch();
  }
} else {
  await Promise.all([esbuild.build(options), esbuild.build(webview)]);
}
