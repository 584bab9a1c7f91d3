import * as assert from "node:assert/strict";
import { didChangeConfigurationParams, extraArgs, serverPathSetting, serverSettings, type SettingsContext } from "../../src/config";

const linux: SettingsContext = { workspaceFolder: "/ws/model", homeDir: "/home/ann", platform: "linux", trusted: true };
const windows: SettingsContext = { workspaceFolder: "C:\\Users\\ann\\Model", homeDir: "C:\\Users\\ann", platform: "win32", trusted: true };

describe("settings plumbing", () => {
  it("expands and resolves mainFiles against the workspace folder", () => {
    const out = serverSettings({ mainFiles: ["${workspaceFolder}/Arm.main.any", "sub/Leg.main.any", "/abs/X.main.any", "", 3] }, linux);
    assert.deepEqual(out["mainFiles"], ["/ws/model/Arm.main.any", "/ws/model/sub/Leg.main.any", "/abs/X.main.any"]);
  });

  it("expands the directories of pathMacros and keeps other values as they are", () => {
    const out = serverSettings({ pathMacros: { ANYBODY_PATH_INSTALLDIR: "~/AnyBody", ANYBODY_PATH_AMMR: "ammr", BAD: 1 } }, linux);
    assert.deepEqual(out["pathMacros"], { ANYBODY_PATH_INSTALLDIR: "/home/ann/AnyBody", ANYBODY_PATH_AMMR: "/ws/model/ammr", BAD: 1 });
  });

  it("resolves Windows paths with the Windows rules", () => {
    const out = serverSettings({ mainFiles: ["Arm.main.any", "D:\\Other\\Leg.main.any"], pathMacros: { ANYBODY_PATH_BODY: "${workspaceFolder}\\Body" } }, windows);
    assert.deepEqual(out["mainFiles"], ["C:\\Users\\ann\\Model\\Arm.main.any", "D:\\Other\\Leg.main.any"]);
    assert.deepEqual(out["pathMacros"], { ANYBODY_PATH_BODY: "C:\\Users\\ann\\Model\\Body" });
  });

  it("passes defines, format and run settings through", () => {
    const section = {
      defines: { BM_LEG_MODEL: "_LEG_MODEL_TLEM2_", FLAG: null, N: 3 },
      format: { indentSize: 4, insertSpaces: null },
      run: { enabled: true, timeLimitSeconds: 0, writeOutputFiles: false },
    };
    const out = serverSettings(section, linux);
    assert.deepEqual(out["defines"], section.defines);
    assert.deepEqual(out["format"], section.format);
    assert.deepEqual(out["run"], section.run);
  });

  it("turns runs off in an untrusted workspace, whatever the setting says", () => {
    const out = serverSettings({ run: { enabled: true, timeLimitSeconds: 10 } }, { ...linux, trusted: false });
    assert.deepEqual(out["run"], { enabled: false, timeLimitSeconds: 10 });
    assert.deepEqual(serverSettings({}, { ...linux, trusted: false })["run"], { enabled: false });
  });

  it("tells the server whether the workspace is trusted, whatever the section says", () => {
    assert.equal(serverSettings({}, { ...linux, trusted: false })["workspaceTrusted"], false);
    assert.equal(serverSettings({ workspaceTrusted: true }, { ...linux, trusted: false })["workspaceTrusted"], false);
    assert.equal(serverSettings({ workspaceTrusted: false }, linux)["workspaceTrusted"], true);
  });

  it("does not change the section it was given", () => {
    const section = { mainFiles: ["a.main.any"], run: { enabled: true } };
    serverSettings(section, { ...linux, trusted: false });
    assert.deepEqual(section, { mainFiles: ["a.main.any"], run: { enabled: true } });
  });

  it("wraps the section for didChangeConfiguration", () => {
    const params = didChangeConfigurationParams({ defines: { A: "1" } }, linux);
    assert.deepEqual(params, { settings: { anyscript: { defines: { A: "1" }, run: {}, workspaceTrusted: true } } });
  });

  it("reads the client-only server settings", () => {
    assert.deepEqual(extraArgs({ server: { extraArgs: ["--log", 3, "debug"] } }), ["--log", "debug"]);
    assert.deepEqual(extraArgs({}), []);
    assert.equal(serverPathSetting({ server: { path: " " } }), undefined);
    assert.equal(serverPathSetting({ server: { path: "/x" } }), "/x");
  });
});
