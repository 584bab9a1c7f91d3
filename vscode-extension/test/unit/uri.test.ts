import * as assert from "node:assert/strict";
import { baseName, displayPath, isWindowsPath, sameDocument, uriKey, uriOfPath, uriOfServerValue } from "../../src/uri";

describe("URIs of server paths", () => {
  it("spells drive letters as VS Code does", () => {
    assert.equal(uriOfPath("C:\\Users\\ann\\Arm.main.any").toString(), "file:///c%3A/Users/ann/Arm.main.any");
    assert.equal(uriOfPath("c:/Users/ann/Arm.main.any").toString(), "file:///c%3A/Users/ann/Arm.main.any");
  });

  it("keeps UNC paths as an authority", () => {
    assert.equal(uriOfPath("\\\\server\\share\\Model\\Arm.main.any").toString(), "file://server/share/Model/Arm.main.any");
  });

  it("encodes +, spaces, #, % and non-ASCII letters once", () => {
    const uri = uriOfPath("/w/AnyBody+ammr/my model/#1/100%/Ærø.any");
    assert.equal(uri.toString(), "file:///w/AnyBody%2Bammr/my%20model/%231/100%25/%C3%86r%C3%B8.any");
    assert.equal(uri.path, "/w/AnyBody+ammr/my model/#1/100%/Ærø.any");
  });

  it("parses URIs without re-encoding them into another file", () => {
    const plus = "file:///w/AnyBody%2Bammr/Main.any";
    assert.equal(uriOfServerValue(plus).toString(), plus);
    assert.equal(uriOfServerValue(plus).path, "/w/AnyBody+ammr/Main.any");
    const drive = "file:///c%3A/Users/ann/a%20b.any";
    assert.equal(uriOfServerValue(drive).toString(), drive);
  });

  it("does not take a drive letter for a URI scheme", () => {
    assert.equal(uriOfServerValue("C:\\m.any").scheme, "file");
    assert.equal(uriOfServerValue("C:\\m.any").toString(), "file:///c%3A/m.any");
    assert.equal(uriOfServerValue("untitled:Untitled-1").scheme, "untitled");
  });

  it("gives one key for the spellings of one file", () => {
    assert.ok(sameDocument("file:///w/AnyBody+ammr/Main.any", "file:///w/AnyBody%2Bammr/Main.any"));
    assert.ok(sameDocument("file:///C:/Users/ann/Arm.any", "file:///c%3A/Users/ann/Arm.any"));
    assert.ok(sameDocument("C:\\Users\\ann\\Arm.any", "file:///c%3A/Users/ann/Arm.any"));
    assert.ok(sameDocument("/w/a b.any", "file:///w/a%20b.any"));
    assert.ok(!sameDocument("/w/a.any", "/w/b.any"));
    assert.equal(uriKey("/w/x#1.any"), "file:///w/x%231.any");
  });

  it("recognises Windows paths", () => {
    assert.ok(isWindowsPath("C:\\x"));
    assert.ok(isWindowsPath("d:/x"));
    assert.ok(isWindowsPath("\\\\srv\\share\\x"));
    assert.ok(!isWindowsPath("/home/x"));
    assert.ok(!isWindowsPath("file:///x"));
  });

  it("names files for display", () => {
    assert.equal(baseName("file:///c%3A/Users/ann/Arm2D.main.any"), "Arm2D.main.any");
    assert.equal(baseName("C:\\Users\\ann\\Arm 2D.main.any"), "Arm 2D.main.any");
    assert.equal(displayPath("file:///w/AnyBody%2Bammr/Main.any"), "/w/AnyBody+ammr/Main.any");
  });
});
