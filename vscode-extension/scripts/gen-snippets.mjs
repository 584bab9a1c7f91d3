// Generates snippets/anyscript.json from the server's class catalog at build time, so the
// snippets follow the server's classes instead of rotting as hand-written ones do.
//
// The catalog comes from `lsp-check --class-catalog`: the binary named by $ANYSCRIPT_LSP_CHECK,
// else ../target/release/lsp-check, else ../target/debug/lsp-check, else `cargo run`.
// `--catalog FILE` (or $ANYSCRIPT_CLASS_CATALOG) reads a saved catalog instead. Without a catalog the build writes no snippets
// and warns, unless `--strict` (packaging) makes it an error.
import { spawnSync } from "node:child_process";
import * as fs from "node:fs";
import * as path from "node:path";
import { fileURLToPath } from "node:url";
import { snippetsOfCatalog } from "./snippets-lib.mjs";

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const repo = path.resolve(root, "..");
const exe = process.platform === "win32" ? ".exe" : "";
const args = process.argv.slice(2);
const strict = args.includes("--strict");
const catalogIndex = args.indexOf("--catalog");
const outFile = path.join(root, "snippets", "anyscript.json");

/** Runs one candidate; returns its stdout, or undefined when it cannot give the catalog. */
function run(command, commandArgs, cwd) {
  const result = spawnSync(command, commandArgs, { cwd, encoding: "utf8", maxBuffer: 64 * 1024 * 1024 });
  if (result.error || result.status !== 0) {
    const why = result.error ? result.error.message : (result.stderr || "").trim().split("\n").slice(-1)[0];
    console.warn(`gen-snippets: ${command} ${commandArgs.join(" ")} failed: ${why}`);
    return undefined;
  }
  return result.stdout;
}

function catalogText() {
  const saved = catalogIndex >= 0 ? args[catalogIndex + 1] : process.env.ANYSCRIPT_CLASS_CATALOG;
  if (saved) {
    console.log(`gen-snippets: catalog from ${saved}`);
    return fs.readFileSync(saved, "utf8");
  }
  const candidates = [
    process.env.ANYSCRIPT_LSP_CHECK,
    path.join(repo, "target", "release", `lsp-check${exe}`),
    path.join(repo, "target", "debug", `lsp-check${exe}`),
  ].filter((file) => file && fs.existsSync(file));
  for (const file of candidates) {
    const out = run(file, ["--class-catalog"], repo);
    if (out !== undefined) {
      console.log(`gen-snippets: catalog from ${file}`);
      return out;
    }
  }
  // Compiling is the last resort: a binary that exists but cannot answer (an older server) is
  // not a reason to build the whole workspace in the middle of an extension build.
  if (candidates.length === 0 && fs.existsSync(path.join(repo, "Cargo.toml"))) {
    const out = run("cargo", ["run", "-q", "-p", "anyscript-lsp", "--bin", "lsp-check", "--", "--class-catalog"], repo);
    if (out !== undefined) {
      console.log("gen-snippets: catalog from cargo run");
      return out;
    }
  }
  return undefined;
}

fs.mkdirSync(path.dirname(outFile), { recursive: true });
const text = catalogText();
if (text === undefined) {
  const message = "gen-snippets: no class catalog (lsp-check --class-catalog); the extension has no snippets";
  if (strict) {
    console.error(message);
    process.exit(1);
  }
  console.warn(message);
  fs.writeFileSync(outFile, "{}\n");
} else {
  const snippets = snippetsOfCatalog(JSON.parse(text));
  fs.writeFileSync(outFile, JSON.stringify(snippets, null, 2) + "\n");
  console.log(`gen-snippets: ${Object.keys(snippets).length} snippets in ${path.relative(root, outFile)}`);
}
