import * as assert from "node:assert/strict";
import * as fs from "node:fs";
import * as path from "node:path";

const root = path.join(__dirname, "..", "..");
const config = JSON.parse(fs.readFileSync(path.join(root, "language-configuration.json"), "utf8"));
const pkg = JSON.parse(fs.readFileSync(path.join(root, "package.json"), "utf8"));

describe("language configuration", () => {
  it("never auto-closes ' (transpose) or <", () => {
    const opens = config.autoClosingPairs.map((pair: { open: string }) => pair.open);
    assert.ok(!opens.includes("'"));
    assert.ok(!opens.includes("<"));
    const quote = config.autoClosingPairs.find((pair: { open: string }) => pair.open === '"');
    assert.deepEqual(quote.notIn, ["string", "comment"]);
  });

  it("folds #if ... #endif blocks", () => {
    const start = new RegExp(config.folding.markers.start);
    const end = new RegExp(config.folding.markers.end);
    for (const line of ["#if X", "  #ifdef A", "#ifndef B", "# if 0", "#ifpathexists \"x\""]) {
      assert.ok(start.test(line), line);
    }
    assert.ok(!start.test("#include \"x\""));
    assert.ok(end.test("  #endif"));
    assert.ok(!end.test("#else"));
  });

  it("continues /// doc comments on Enter", () => {
    const rule = config.onEnterRules.find((r: { action: { appendText?: string } }) => r.action.appendText === "/// ");
    assert.ok(new RegExp(rule.beforeText).test("  /// The arm"));
    assert.ok(new RegExp(config.wordPattern).test("ElbowNode"));
  });

  it("declares every setting of the server contract", () => {
    const properties = Object.keys(pkg.contributes.configuration.properties);
    for (const name of [
      "anyscript.mainFiles",
      "anyscript.pathMacros",
      "anyscript.defines",
      "anyscript.format.indentSize",
      "anyscript.format.insertSpaces",
      "anyscript.run.enabled",
      "anyscript.run.timeLimitSeconds",
      "anyscript.run.writeOutputFiles",
      "anyscript.server.path",
      "anyscript.server.extraArgs",
      "anyscript.trace.server",
    ]) {
      assert.ok(properties.includes(name), name);
      assert.ok(pkg.contributes.configuration.properties[name].markdownDescription, `${name} has a description`);
    }
    assert.equal(pkg.capabilities.untrustedWorkspaces.supported, "limited");
  });

  it("keeps a workspace's own values of the server and run settings out of restricted mode", () => {
    const restricted: string[] = pkg.capabilities.untrustedWorkspaces.restrictedConfigurations;
    for (const name of ["anyscript.server.path", "anyscript.server.extraArgs", "anyscript.run.enabled", "anyscript.run.writeOutputFiles"]) {
      assert.ok(restricted.includes(name), name);
    }
  });

  it("gives .any, .anymcr and .anyset languages of their own, each with a grammar", () => {
    const languages: Array<{ id: string; extensions: string[] }> = pkg.contributes.languages;
    const byExtension = new Map(languages.flatMap((l) => l.extensions.map((e) => [e, l.id] as const)));
    assert.equal(byExtension.get(".any"), "anyscript");
    assert.equal(byExtension.get(".anymcr"), "anyscript-macro");
    assert.equal(byExtension.get(".anyset"), "anyscript-settings");
    const grammars: Array<{ language: string; path: string }> = pkg.contributes.grammars;
    for (const language of languages) {
      const grammar = grammars.find((g) => g.language === language.id);
      assert.ok(grammar && fs.existsSync(path.join(root, grammar.path)), `${language.id} has a grammar file`);
    }
    assert.deepEqual(pkg.activationEvents, ["onLanguage:anyscript", "workspaceContains:**/*.main.any"]);
    assert.ok(pkg.contributes.commands.some((c: { command: string }) => c.command === "anyscript.restartServer"));
    assert.equal(pkg.contributes.configurationDefaults["[anyscript]"]["editor.semanticHighlighting.enabled"], true);
  });
});
