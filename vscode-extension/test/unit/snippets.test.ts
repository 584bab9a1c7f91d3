import * as assert from "node:assert/strict";
import * as fs from "node:fs";
import * as path from "node:path";
// The generator is a plain .mjs script run by `npm run build`; tsx loads it here.
import { escapeSnippetText, snippetsOfCatalog } from "../../scripts/snippets-lib.mjs";

const catalog = JSON.parse(fs.readFileSync(path.join(__dirname, "fixtures", "catalog.json"), "utf8"));

describe("snippets from the class catalog", () => {
  const snippets = snippetsOfCatalog(catalog);

  it("makes one snippet per concrete class, sorted by name", () => {
    assert.deepEqual(Object.keys(snippets), ["AnyHinge", "AnyRefNode", "AnyString", "AnyVar", "AnyVec3Var"]);
    assert.equal(snippets["AnyRefNode"].prefix, "AnyRefNode");
  });

  it("puts required members as tab stops and optional ones as comments", () => {
    assert.deepEqual(snippets["AnyRefNode"].body, [
      "AnyRefNode ${1:Name} = {",
      "  sRel = ${2:...};",
      "  //ARel = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};",
      "  //r = ;",
      "};$0",
    ]);
    assert.deepEqual(snippets["AnyVar"].body, ["AnyVar ${1:Name} = {", "  Value = ${2:0};", "};$0"]);
  });

  it("gives a value class its value as a tab stop", () => {
    assert.deepEqual(snippets["AnyVec3Var"].body, ["AnyVec3Var ${1:Name} = ${2:{0, 0, 0\\}};$0"]);
  });

  it("writes one reference line per required reference", () => {
    assert.deepEqual(snippets["AnyHinge"].body, [
      "AnyHinge ${1:Name} = {",
      "  AnyRefFrame &${2:Frame1} = ${3:...};",
      "  AnyRefFrame &${4:Frame2} = ${5:...};",
      "  //Axis = z;",
      "};$0",
    ]);
  });

  it("uses the doc and the base as the description", () => {
    assert.equal(snippets["AnyRefNode"].description, "A node fixed on its parent frame. (base: AnyRefFrame)");
    assert.equal(snippets["AnyVar"].description, "AnyVar");
  });

  it("escapes snippet syntax in defaults", () => {
    assert.equal(snippets["AnyString"].body[1], '  Text = ${2:"a\\}b\\$c\\\\d"};');
    assert.equal(escapeSnippetText("$1}"), "\\$1\\}");
    assert.equal(escapeSnippetText("$1}", false), "\\$1}");
  });

  it("rejects a catalog without classes", () => {
    assert.throws(() => snippetsOfCatalog({} as never), /classes/);
  });
});
