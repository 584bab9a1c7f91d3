// Drives a code-server workbench (started by run.sh) through headless Chromium and checks what a
// user of the AnyScript extension sees. Each check waits for a condition with a timeout, saves a
// screenshot and is timed; the first failure ends the run with a non-zero exit.
//
// The environment (set by run.sh):
//   ANYSCRIPT_E2E_URL               the workbench, http://127.0.0.1:PORT/
//   ANYSCRIPT_E2E_WORKSPACE         the workspace folder code-server opened
//   ANYSCRIPT_E2E_SCREENSHOTS       where the PNGs go
//   ANYSCRIPT_E2E_TEST_LOG          the extension's test log (ANYSCRIPT_EXTENSION_TEST_LOG)
//   ANYSCRIPT_E2E_CHROMIUM          the chromium binary
//   ANYSCRIPT_E2E_TOOLS             the node_modules folder holding playwright-core
//   ANYSCRIPT_E2E_EXPECTED_MESSAGE  the server's message for the seeded error
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";

import {
  CHECK_TIMEOUT_MS,
  checkMessageInHover,
  lineOf,
  normalise,
  readTestLog,
  waitFor,
} from "./lib.mjs";

const env = (name) => {
  const value = process.env[name];
  if (!value) {
    console.error(`[e2e] ${name} is not set: run this through run.sh`);
    process.exit(2);
  }
  return value;
};

const url = env("ANYSCRIPT_E2E_URL");
const workspace = env("ANYSCRIPT_E2E_WORKSPACE");
const shots = env("ANYSCRIPT_E2E_SCREENSHOTS");
const testLog = env("ANYSCRIPT_E2E_TEST_LOG");
const chromiumPath = env("ANYSCRIPT_E2E_CHROMIUM");
const tools = env("ANYSCRIPT_E2E_TOOLS");
const expectedMessage = env("ANYSCRIPT_E2E_EXPECTED_MESSAGE");
// For working on the checks: run all of them instead of stopping at the first failure.
const keepGoing = process.env.ANYSCRIPT_E2E_KEEP_GOING === "1";

const { chromium } = createRequire(path.join(tools, "noop.js"))("playwright-core");

const mainFile = "ArmModel.main.any";
const seededFile = "Model/Muscles.any";
const elbowNode = "Main.ArmModel.Segs.UpperArm.ElbowNode";
/** The series the chart check plots: the elbow driver's position over the run. */
const chartSeries = "ElbowDriver.Pos";

/** The first load of the workbench compiles a lot of JavaScript: slow on a busy machine. */
const WORKBENCH_TIMEOUT_MS = 90_000;

/** One row of the summary. */
const results = [];
let page;
let context;
/** The texts of the error notifications seen so far (a server crash shows up as one). */
const errorToasts = new Set();

let shotCount = 0;

async function screenshot(name) {
  shotCount += 1;
  const file = path.join(shots, `${String(shotCount).padStart(2, "0")}-${name}.png`);
  await page.screenshot({ path: file });
  return file;
}

async function collectErrorToasts() {
  const texts = await page
    .locator(".notifications-toasts .notification-toast:has(.codicon-error) .notification-list-item-message")
    .allInnerTexts()
    .catch(() => []);
  for (const text of texts) errorToasts.add(normalise(text));
}

/** Runs one check: times it, screenshots the result, and ends the run on the first failure. */
async function check(name, body) {
  const start = Date.now();
  console.log(`[e2e] ${name} ...`);
  try {
    const detail = await body();
    await collectErrorToasts();
    const file = await screenshot(name);
    results.push({ name, ok: true, ms: Date.now() - start, detail: detail ?? "", file });
  } catch (error) {
    let file = "";
    try {
      file = await screenshot(`${name}-FAILED`);
    } catch {
      // The page itself may be gone; the message below still says what failed.
    }
    results.push({ name, ok: false, ms: Date.now() - start, detail: error.message, file });
    if (!keepGoing) await finish(1);
    await recover();
  }
}

async function finish(code) {
  console.log("\n[e2e] summary:");
  for (const r of results) {
    console.log(`  ${r.ok ? "PASS" : "FAIL"}  ${r.name.padEnd(22)} ${String(r.ms).padStart(6)} ms  ${r.detail}`);
  }
  const passed = results.filter((r) => r.ok).length;
  const failed = results.length - passed;
  console.log(`\ne2e: ${passed} passed, ${failed} failed`);
  for (const r of results.filter((r) => !r.ok)) {
    console.error(`[e2e] check "${r.name}" failed: ${r.detail}\n[e2e] screenshot: ${r.file}`);
  }
  await context?.close().catch(() => {});
  process.exit(code);
}

/** After a failed check (with ANYSCRIPT_E2E_KEEP_GOING): close pickers, undo unsaved edits. */
async function recover() {
  try {
    await page.keyboard.press("Escape");
    await page.keyboard.press("Escape");
    if (await page.locator(".part.editor .tab.active.dirty").count()) await revertFile();
  } catch {
    // The next check starts from whatever state is left.
  }
}

// --- workbench helpers --------------------------------------------------------------------------

const editor = () => page.locator(".part.editor .editor-group-container.active .monaco-editor").first();

/**
 * Waits until the quick input where `typed` was entered is gone: hidden, or replaced by the next
 * one (a command that asks something opens its own pick at once, in the same widget).
 */
async function quickInputDone(typed) {
  const widget = page.locator(".quick-input-widget");
  const input = widget.locator(".quick-input-box input");
  await waitFor("the quick input to close", async () => {
    if (!(await widget.isVisible())) return true;
    const closing = (await widget.getAttribute("class"))?.includes("closing");
    return !closing && (await input.inputValue().catch(() => typed)) !== typed;
  });
}

/** Opens the quick input with `key`, types `text`, waits for a row matching `row`, accepts it. */
async function quickInput(key, text, row, what) {
  await page.keyboard.press(key);
  const input = page.locator(".quick-input-widget .quick-input-box input");
  await input.waitFor({ state: "visible", timeout: CHECK_TIMEOUT_MS });
  await input.fill(text);
  const focused = page.locator(".quick-input-widget .quick-input-list .monaco-list-row.focused");
  await waitFor(`${what}: the quick pick's first row to match ${row}`, async () => {
    const label = await focused.first().innerText({ timeout: 500 }).catch(() => "");
    return row.test(normalise(label));
  });
  await page.keyboard.press("Enter");
  await quickInputDone(text);
}

/**
 * In an open quick pick: types `text`, then moves the focus down (as a user would, at most 20
 * rows) to the row `wanted` accepts ({label, description}), and accepts it.
 */
async function pickRow(text, wanted, what) {
  const input = page.locator(".quick-input-widget .quick-input-box input");
  await input.waitFor({ state: "visible" });
  await input.fill(text);
  const focused = page.locator(".quick-input-widget .quick-input-list .monaco-list-row.focused").first();
  const read = async () => ({
    label: normalise(await focused.locator(".label-name").first().innerText({ timeout: 500 }).catch(() => "")),
    description: normalise(
      await focused.locator(".label-description").first().innerText({ timeout: 500 }).catch(() => ""),
    ),
  });
  await waitFor(`${what}: the pick to list rows`, async () => (await read()).label);
  for (let moves = 0; !wanted(await read()); moves++) {
    if (moves === 20) throw new Error(`no row for ${what} among the first 20 picks of "${text}"`);
    await page.keyboard.press("ArrowDown");
  }
  await page.keyboard.press("Enter");
  await quickInputDone(text);
}

/** Runs a command from the palette by its full title ("AnyScript: Insert Object Name"). */
async function runCommand(title) {
  const escaped = title.replace(/[.*+?^${}()|[\]\\]/g, "\\$&");
  await quickInput("F1", `>${title}`, new RegExp(`^${escaped}`), `command "${title}"`);
}

async function openFile(relative) {
  const base = path.basename(relative);
  await quickInput("Control+P", relative, new RegExp(base.replace(/\./g, "\\.")), `open ${relative}`);
  await page
    .locator(`.part.editor .tab.active[data-resource-name="${base}"], .part.editor .tab.active:has-text("${base}")`)
    .first()
    .waitFor({ timeout: CHECK_TIMEOUT_MS });
  await editor().locator(".view-line").first().waitFor({ timeout: CHECK_TIMEOUT_MS });
}

/** Puts the cursor at the start of a 1-based line (and scrolls it into view). */
async function goToLine(line) {
  await page.keyboard.press("Control+G");
  const input = page.locator(".quick-input-widget .quick-input-box input");
  await input.waitFor({ state: "visible", timeout: CHECK_TIMEOUT_MS });
  await input.fill(`:${line}`);
  await page.keyboard.press("Enter");
  await quickInputDone(`:${line}`);
}

/** The text of the line the cursor is on, as the editor shows it. */
async function cursorLineText() {
  return normalise(
    await editor().evaluate((root) => {
      const cursor = root.querySelector(".cursors-layer .cursor");
      if (!cursor) return "";
      const y = cursor.getBoundingClientRect().top + 2;
      for (const line of root.querySelectorAll(".view-lines .view-line")) {
        const box = line.getBoundingClientRect();
        if (box.top <= y && y < box.bottom) return line.textContent ?? "";
      }
      return "";
    }),
  );
}

/** The screen box of the first visible occurrence of `text` in the active editor. */
async function textBox(text) {
  return editor().evaluate((root, wanted) => {
    for (const line of root.querySelectorAll(".view-lines .view-line")) {
      const walker = document.createTreeWalker(line, NodeFilter.SHOW_TEXT);
      const nodes = [];
      let all = "";
      while (walker.nextNode()) {
        nodes.push({ node: walker.currentNode, start: all.length });
        all += walker.currentNode.data;
      }
      const at = all.replace(/\u00a0/g, " ").indexOf(wanted);
      if (at < 0) continue;
      const range = document.createRange();
      const locate = (offset) => {
        const hit = nodes.findLast((n) => n.start <= offset) ?? nodes[0];
        return [hit.node, Math.min(offset - hit.start, hit.node.data.length)];
      };
      range.setStart(...locate(at));
      range.setEnd(...locate(at + wanted.length));
      const box = range.getBoundingClientRect();
      return { x: box.left, y: box.top, width: box.width, height: box.height };
    }
    return null;
  }, text);
}

async function revertFile() {
  await runCommand("File: Revert File");
  await page.locator(".part.editor .tab.active.dirty").waitFor({ state: "detached", timeout: CHECK_TIMEOUT_MS });
}

async function lensTexts() {
  return (await editor().locator(".codelens-decoration a, .codelens-decoration span").allInnerTexts()).map(normalise);
}

async function statusText() {
  const items = await page.locator(".part.statusbar .statusbar-item").allInnerTexts();
  return items.map(normalise).find((t) => t.startsWith("AnyScript:")) ?? null;
}

// --- the checks ---------------------------------------------------------------------------------

async function main() {
  const profile = fs.mkdtempSync(path.join(process.env.TMPDIR ?? "/tmp", "chromium-profile-"));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width: 1440, height: 900 },
    args: [
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
  page = context.pages()[0] ?? (await context.newPage());
  page.setDefaultTimeout(CHECK_TIMEOUT_MS);

  await check("workbench", async () => {
    const start = Date.now();
    await page.goto(url, { timeout: WORKBENCH_TIMEOUT_MS });
    await page.locator(".explorer-folders-view .monaco-list-row").first().waitFor({ timeout: WORKBENCH_TIMEOUT_MS });
    return `workbench with the workspace's explorer in ${Date.now() - start} ms`;
  });

  await check("seeded-error", async () => {
    await openFile(seededFile);
    const squiggle = editor().locator(".squiggly-error").first();
    // The first analysis includes the server's start: allow for a busy machine.
    await squiggle.waitFor({ timeout: 60_000 });
    const word = await textBox("UpperArmm");
    if (!word) throw new Error("the seeded 'UpperArmm' is not on screen");
    const hover = page.locator(".monaco-hover:visible, .monaco-editor-hover:visible").first();
    let moves = 0;
    const text = await waitFor("the hover over the squiggle", async () => {
      // A hover opens on mouse movement: move a pixel now and then, as a hand does (a re-render
      // of the line under a still mouse closes it and opens none).
      if (moves++ % 15 === 0) {
        await page.mouse.move(word.x + word.width / 2 + (moves % 2), word.y + word.height / 2);
      }
      const t = normalise(await hover.innerText({ timeout: 500 }).catch(() => ""));
      return t.length ? t : null;
    });
    checkMessageInHover(text, expectedMessage);
    return `squiggle; hover: "${expectedMessage}"`;
  });

  await check("activation", async () => {
    const activated = await waitFor("the extension's 'activated' test-log event", async () =>
      readTestLog(testLog).find((e) => e.event === "activated"),
    );
    if (typeof activated.ms !== "number") throw new Error(`'activated' carries no ms: ${JSON.stringify(activated)}`);
    if (activated.ms >= 300) throw new Error(`activation took ${activated.ms} ms (limit 300 ms)`);
    return `activated in ${activated.ms} ms (limit 300)`;
  });

  await check("fix-clears-squiggle", async () => {
    await page.mouse.move(5, 5);
    await page.keyboard.press("Escape");
    const squiggles = editor().locator(".squiggly-error");
    if ((await squiggles.count()) === 0) throw new Error("no error squiggle to correct");
    const word = await textBox("UpperArmm");
    if (!word) throw new Error("the seeded 'UpperArmm' is not on screen");
    // Click on the right half of the last letter (the caret goes after it) and delete it.
    const letter = word.width / "UpperArmm".length;
    await page.mouse.click(word.x + word.width - letter / 4, word.y + word.height / 2);
    await page.keyboard.press("Backspace");
    await page.keyboard.press("Control+S");
    await waitFor("the error squiggle to go after the correction", async () => (await squiggles.count()) === 0);
    const line = await cursorLineText();
    if (!line.includes("..Segs.UpperArm.DeltoidInsertion")) throw new Error(`the corrected line reads "${line}"`);
    return `corrected to "${line}"; no squiggle left`;
  });

  await check("status-bar", async () => {
    // The item shows the main file and a state icon; the test log says which state it is.
    const text = await waitFor(`a status bar item "AnyScript: ${mainFile} ..."`, async () => {
      const t = await statusText();
      return t?.startsWith(`AnyScript: ${mainFile}`) ? t : null;
    });
    const status = await waitFor(`the status of ${mainFile}: ready with no errors`, async () => {
      const events = readTestLog(testLog).filter((e) => e.event === "status" && String(e.mainFile).endsWith(mainFile));
      const last = events[events.length - 1];
      return last?.state === "ready" && last.errors === 0 ? last : null;
    });
    return `"${text}" (${status.state}, ${status.errors} errors, ${status.warnings} warnings)`;
  });

  const mainText = fs.readFileSync(path.join(workspace, mainFile), "utf8");

  await check("completion", async () => {
    await openFile(mainFile);
    await goToLine(lineOf(mainText, /Axis = z;/));
    await page.keyboard.press("End");
    await page.keyboard.press("Enter");
    await page.keyboard.type("AnyRefNode &Probe = ");
    await page.keyboard.press("Escape");
    await page.keyboard.type("..Segs.");
    const widget = page.locator(".editor-widget.suggest-widget.visible");
    const labels = await waitFor("the completion list to show UpperArm and ForeArm", async () => {
      const rows = (await widget.locator(".monaco-list-row .label-name").allInnerTexts().catch(() => [])).map(normalise);
      return rows.includes("UpperArm") && rows.includes("ForeArm") ? rows : null;
    });
    await screenshot("completion-list");
    await page.keyboard.press("Escape");
    await revertFile();
    return `items: ${labels.join(", ")}`;
  });

  await check("insert-object-name", async () => {
    await goToLine(lineOf(mainText, /Axis = z;/));
    await page.keyboard.press("End");
    await page.keyboard.press("Enter");
    await page.keyboard.type("AnyRefNode &Probe = ");
    await page.keyboard.press("Escape");
    await runCommand("AnyScript: Insert Object Name");
    // Typed as a user would: part of the name; the pick shows absolute names as descriptions.
    await pickRow("UpperArm.ElbowNode", (row) => row.description === elbowNode, `the pick ${elbowNode}`);
    const line = await waitFor("the inserted name on the cursor's line", async () => {
      const t = await cursorLineText();
      return t.includes(elbowNode) ? t : null;
    });
    if (!line.endsWith(`&Probe = ${elbowNode}`)) throw new Error(`the line reads "${line}"`);
    await screenshot("inserted-name");
    await revertFile();
    return `line: "${line}"`;
  });

  let lens;
  await check("study-lens", async () => {
    await goToLine(lineOf(mainText, /AnyBodyStudy ArmStudy/));
    // Lenses are asked for again after each analysis: wait for the one of the current text.
    let seen = null;
    try {
      lens = await waitFor("the study's lens to read 12 DOF · 12 constraints", async () => {
        seen = (await lensTexts()).find((t) => /\d+ DOF · \d+ constraints/.test(t)) ?? seen;
        return seen?.startsWith("12 DOF · 12 constraints") ? seen : null;
      });
    } catch (error) {
      throw new Error(seen ? `the lens reads "${seen}"` : error.message);
    }
    return `"${lens}"`;
  });

  await check("run-from-lens", async () => {
    const run = editor().locator(".codelens-decoration a", { hasText: "▶ InverseDynamics" }).first();
    await run.click();
    const done = await waitFor(
      "the InverseDynamics lens to show its outcome",
      async () => (await lensTexts()).find((t) => /^[✓✗■] InverseDynamics/.test(t)),
      60_000,
    );
    if (!done.startsWith("✓ InverseDynamics")) throw new Error(`the run ended with "${done}"`);
    return `"${done}"; status "${await statusText()}"`;
  });

  await check("model-tree", async () => {
    const header = page.locator(".part.sidebar .pane-header", { hasText: /AnyScript Model/i }).first();
    await header.waitFor();
    if ((await header.getAttribute("aria-expanded")) === "false") await header.click();
    // Fold the file list away so the screenshot shows the tree at full height.
    const files = page.locator(".part.sidebar .pane-header", { hasText: /^\s*workspace/i }).first();
    if ((await files.getAttribute("aria-expanded").catch(() => null)) === "true") await files.click();
    const pane = page
      .locator(".part.sidebar .pane")
      .filter({ has: page.locator(".pane-header", { hasText: /AnyScript Model/i }) })
      .first();
    const row = (name) =>
      pane
        .locator(".monaco-list-row")
        .filter({ has: page.locator(".label-name", { hasText: new RegExp(`^\\s*${name}\\s*$`) }) })
        .first();
    const shown = [];
    for (const name of ["Main", "ArmModel", "Segs"]) {
      await row(name).waitFor();
      shown.push(name);
      if ((await row(name).getAttribute("aria-expanded")) === "false") await row(name).locator(".monaco-tl-twistie").click();
    }
    for (const name of ["UpperArm", "ForeArm"]) {
      await row(name).waitFor();
      shown.push(name);
    }
    return `rows ${shown.join(" > ")}`;
  });

  await check("chart", async () => {
    const before = readTestLog(testLog).filter((e) => e.event === "chart").length;
    await runCommand("AnyScript: Show Chart");
    // With more than one run to choose from, the chart asks which; opened on a run with nothing
    // plotted yet, it asks for a first series.
    const title = page.locator(".quick-input-widget .quick-input-title");
    await page.locator(".quick-input-widget .quick-input-box input").waitFor({ state: "visible" });
    if (/of a run/.test(await title.innerText().catch(() => ""))) {
      await pickRow("InverseDynamics", (r) => r.label === "Main.ArmStudy.InverseDynamics", "the run Main.ArmStudy.InverseDynamics");
    }
    await pickRow(chartSeries, (r) => r.label.includes(chartSeries), `the series ${chartSeries}`);
    const event = await waitFor("a 'chart' test-log event with a plotted series", async () => {
      const charts = readTestLog(testLog).filter((e) => e.event === "chart");
      const last = charts.length > before ? charts[charts.length - 1] : null;
      return last && Array.isArray(last.series) && last.series.length ? last : null;
    });
    const frame = page.frameLocator("iframe.webview.ready").frameLocator("#active-frame");
    await frame.locator("canvas").first().waitFor();
    return `plotted ${event.series.join(", ")} against ${event.x ?? "t"} (${event.operation ?? "?"})`;
  });

  await check("no-error-toasts", async () => {
    await collectErrorToasts();
    if (errorToasts.size) throw new Error(`error notifications: ${[...errorToasts].join(" | ")}`);
    return "no error notification during the run";
  });

  await finish(results.every((r) => r.ok) ? 0 : 1);
}

main().catch(async (error) => {
  console.error(`[e2e] the driver failed: ${error.stack ?? error}`);
  results.push({ name: "driver", ok: false, ms: 0, detail: String(error.message ?? error), file: "" });
  await finish(1);
});
