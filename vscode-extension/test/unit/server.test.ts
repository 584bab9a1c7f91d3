import * as assert from "node:assert/strict";
import { envVar, expandPath, findServer, searchPath, type LookupHost } from "../../src/server";

/** A host whose file system holds exactly `files`. */
function host(platform: NodeJS.Platform, files: string[], env: Record<string, string> = {}): LookupHost {
  const set = new Set(files);
  const homeDir = platform === "win32" ? "C:\\Users\\ann" : "/home/ann";
  return { platform, env, homeDir, isFile: (file) => set.has(file) };
}

describe("server lookup on linux", () => {
  const ext = "/opt/ext";

  it("takes the setting first", () => {
    const result = findServer(
      { settingPath: "/usr/local/bin/anyscript-lsp", extensionPath: ext },
      host("linux", ["/usr/local/bin/anyscript-lsp", "/opt/ext/server/anyscript-lsp"]),
    );
    assert.equal(result.kind, "found");
    assert.equal(result.kind === "found" && result.path, "/usr/local/bin/anyscript-lsp");
    assert.equal(result.kind === "found" && result.source, "setting");
  });

  it("expands ~ and ${workspaceFolder} and resolves a relative setting against the workspace", () => {
    const h = host("linux", ["/home/ann/bin/anyscript-lsp", "/ws/target/release/anyscript-lsp"]);
    const tilde = findServer({ settingPath: "~/bin/anyscript-lsp", extensionPath: ext }, h);
    assert.equal(tilde.kind === "found" && tilde.path, "/home/ann/bin/anyscript-lsp");
    const folder = findServer({ settingPath: "${workspaceFolder}/target/release/anyscript-lsp", workspaceFolder: "/ws", extensionPath: ext }, h);
    assert.equal(folder.kind === "found" && folder.path, "/ws/target/release/anyscript-lsp");
    const relative = findServer({ settingPath: "target/release/anyscript-lsp", workspaceFolder: "/ws", extensionPath: ext }, h);
    assert.equal(relative.kind === "found" && relative.path, "/ws/target/release/anyscript-lsp");
  });

  it("reports a setting that names no file instead of falling back", () => {
    const result = findServer({ settingPath: "/nope/anyscript-lsp", extensionPath: ext }, host("linux", ["/opt/ext/server/anyscript-lsp"]));
    assert.equal(result.kind, "missing");
    assert.ok(result.kind === "missing" && result.settingProblem?.includes("/nope/anyscript-lsp"));
  });

  it("takes the bundled server when the setting is empty", () => {
    const result = findServer({ settingPath: "  ", extensionPath: ext }, host("linux", ["/opt/ext/server/anyscript-lsp"], { PATH: "/usr/bin" }));
    assert.equal(result.kind === "found" && result.source, "bundled");
    assert.equal(result.kind === "found" && result.path, "/opt/ext/server/anyscript-lsp");
  });

  it("searches PATH in order when nothing is bundled", () => {
    const result = findServer(
      { extensionPath: ext },
      host("linux", ["/b/anyscript-lsp", "/c/anyscript-lsp"], { PATH: "/a:/b::/c" }),
    );
    assert.equal(result.kind === "found" && result.source, "path");
    assert.equal(result.kind === "found" && result.path, "/b/anyscript-lsp");
  });

  it("names the three places when nothing is found", () => {
    const result = findServer({ extensionPath: ext }, host("linux", [], { PATH: "/usr/bin" }));
    assert.equal(result.kind, "missing");
    if (result.kind === "missing") {
      assert.match(result.message, /anyscript\.server\.path/);
      assert.match(result.message, /\/opt\/ext\/server\/anyscript-lsp/);
      assert.match(result.message, /PATH/);
      assert.equal(result.tried.length, 2);
    }
  });
});

describe("server lookup on win32", () => {
  const ext = "C:\\Users\\ann\\.vscode\\extensions\\anyscript-tools.anyscript-0.1.0-win32-x64";

  it("takes the bundled .exe", () => {
    const bundled = ext + "\\server\\anyscript-lsp.exe";
    const result = findServer({ extensionPath: ext }, host("win32", [bundled]));
    assert.equal(result.kind === "found" && result.path, bundled);
  });

  it("does not take a Linux binary without .exe", () => {
    const result = findServer({ extensionPath: ext }, host("win32", [ext + "\\server\\anyscript-lsp"]));
    assert.equal(result.kind, "missing");
  });

  it("searches PATH with PATHEXT and a case-insensitive Path variable", () => {
    const h = host("win32", ["D:\\Tools\\anyscript-lsp.exe"], { Path: "C:\\Windows;\"D:\\Tools\"", PATHEXT: ".COM;.EXE;.BAT" });
    const result = findServer({ extensionPath: ext }, h);
    assert.equal(result.kind === "found" && result.path, "D:\\Tools\\anyscript-lsp.exe");
    assert.equal(result.kind === "found" && result.source, "path");
  });

  it("uses a default PATHEXT when the variable is absent", () => {
    const candidates = searchPath("anyscript-lsp", host("win32", [], { PATH: "C:\\bin" }));
    assert.ok(candidates.includes("C:\\bin\\anyscript-lsp.exe"));
  });

  it("resolves settings with drive letters, ~ and relative paths", () => {
    const h = host("win32", ["C:\\Users\\ann\\bin\\anyscript-lsp.exe", "D:\\work\\model\\tools\\anyscript-lsp.exe"]);
    const tilde = findServer({ settingPath: "~\\bin\\anyscript-lsp.exe", extensionPath: ext }, h);
    assert.equal(tilde.kind === "found" && tilde.path, "C:\\Users\\ann\\bin\\anyscript-lsp.exe");
    const relative = findServer({ settingPath: "tools/anyscript-lsp.exe", workspaceFolder: "D:\\work\\model", extensionPath: ext }, h);
    assert.equal(relative.kind === "found" && relative.path, "D:\\work\\model\\tools\\anyscript-lsp.exe");
  });

  it("reads environment variables case-insensitively only on win32", () => {
    assert.equal(envVar({ Path: "x" }, "PATH", "win32"), "x");
    assert.equal(envVar({ Path: "x" }, "PATH", "linux"), undefined);
  });
});

describe("expandPath", () => {
  it("expands ${userHome} and ${env:NAME}", () => {
    const ctx = { homeDir: "/home/ann", platform: "linux" as const, env: { AMMR: "/data/ammr" } };
    assert.equal(expandPath("${userHome}/x", ctx), "/home/ann/x");
    assert.equal(expandPath("${env:AMMR}/Body", ctx), "/data/ammr/Body");
  });

  it("leaves ${workspaceFolder} when there is no folder, and a relative path relative", () => {
    const ctx = { homeDir: "/home/ann", platform: "linux" as const };
    assert.equal(expandPath("rel/x", ctx), "rel/x");
  });
});
