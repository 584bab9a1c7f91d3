// Packages a platform .vsix: copies the given server binaries into server/, builds the bundle
// and the snippets, and runs `vsce package --target`.
//
//   node scripts/package.mjs --target linux-x64|win32-x64 --server-dir DIR
//
// DIR holds anyscript-lsp and lsp-check (with .exe for win32). Writes
// dist/anyscript-<target>-<version>.vsix.
import { spawnSync } from "node:child_process";
import * as fs from "node:fs";
import * as path from "node:path";
import { fileURLToPath } from "node:url";

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const TARGETS = { "linux-x64": "", "win32-x64": ".exe" };

function option(name) {
  const index = process.argv.indexOf(name);
  return index >= 0 ? process.argv[index + 1] : undefined;
}

function fail(message) {
  console.error(`package: ${message}`);
  process.exit(1);
}

function step(command, args, env = {}) {
  console.log(`package: ${command} ${args.join(" ")}`);
  const result = spawnSync(command, args, { cwd: root, stdio: "inherit", env: { ...process.env, ...env }, shell: process.platform === "win32" });
  if (result.status !== 0) {
    fail(`${command} ${args.join(" ")} failed (${result.error?.message ?? `exit ${result.status}`})`);
  }
}

const target = option("--target");
const serverDir = option("--server-dir");
if (!target || !(target in TARGETS)) {
  fail(`--target must be one of ${Object.keys(TARGETS).join(", ")}`);
}
if (!serverDir) {
  fail("--server-dir DIR is required (the directory holding anyscript-lsp and lsp-check)");
}
const exe = TARGETS[target];
const bundled = path.join(root, "server");
fs.rmSync(bundled, { recursive: true, force: true });
fs.mkdirSync(bundled, { recursive: true });
for (const base of ["anyscript-lsp", "lsp-check"]) {
  const from = path.join(path.resolve(serverDir), base + exe);
  if (!fs.existsSync(from)) {
    fail(`${from} does not exist`);
  }
  const to = path.join(bundled, base + exe);
  fs.copyFileSync(from, to);
  fs.chmodSync(to, 0o755);
}

const pkg = JSON.parse(fs.readFileSync(path.join(root, "package.json"), "utf8"));
const out = path.join(root, "dist", `anyscript-${target}-${pkg.version}.vsix`);
fs.mkdirSync(path.dirname(out), { recursive: true });
// vsce runs the `vscode:prepublish` script: the snippets (strict: a package without them is a
// broken package) and the minified bundle. The Linux lsp-check of the build machine gives the
// snippets for both targets: the class catalog does not depend on the platform.
const vsce = path.join(root, "node_modules", "@vscode", "vsce", "vsce");
// --no-dependencies: esbuild bundled everything, the .vsix needs no node_modules.
step(process.execPath, [vsce, "package", "--target", target, "--no-dependencies", "--allow-missing-repository", "--out", out]);
const size = fs.statSync(out).size;
console.log(`package: ${path.relative(root, out)} (${(size / 1024 / 1024).toFixed(1)} MiB)`);
