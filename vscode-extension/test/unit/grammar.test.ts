import * as assert from "node:assert/strict";
import * as fs from "node:fs";
import * as path from "node:path";
import * as oniguruma from "vscode-oniguruma";
import * as vsctm from "vscode-textmate";

const root = path.join(__dirname, "..", "..");
const grammarFiles: Record<string, string> = {
  "source.anyscript": "syntaxes/anyscript.tmLanguage.json",
  "source.anyscript.macro": "syntaxes/anymcr.tmLanguage.json",
  "source.anyscript.settings": "syntaxes/anyset.tmLanguage.json",
};

/** Every `match`, `begin`, `end` and `while` regex of a grammar, with where it is. */
function regexes(node: unknown, at: string, out: Array<[string, string]>): Array<[string, string]> {
  if (Array.isArray(node)) {
    node.forEach((child, i) => regexes(child, `${at}[${i}]`, out));
  } else if (typeof node === "object" && node !== null) {
    for (const [key, value] of Object.entries(node)) {
      if (["match", "begin", "end", "while"].includes(key) && typeof value === "string") {
        out.push([`${at}.${key}`, value]);
      } else {
        regexes(value, `${at}.${key}`, out);
      }
    }
  }
  return out;
}

let registry: vsctm.Registry;

before(async () => {
  const wasm = fs.readFileSync(require.resolve("vscode-oniguruma/release/onig.wasm"));
  await oniguruma.loadWASM(wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.byteLength));
  registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (patterns: string[]) => new oniguruma.OnigScanner(patterns),
      createOnigString: (text: string) => new oniguruma.OnigString(text),
    }),
    loadGrammar: async (scopeName: string) => {
      const file = grammarFiles[scopeName];
      return file ? vsctm.parseRawGrammar(fs.readFileSync(path.join(root, file), "utf8"), file) : null;
    },
  });
});

/** The scopes of each token of `text`, as `[token text, innermost scopes joined]`. */
async function tokenize(text: string, scope = "source.anyscript"): Promise<Array<[string, string]>> {
  const grammar = await registry.loadGrammar(scope);
  assert.ok(grammar, `grammar ${scope} loads`);
  let stack = vsctm.INITIAL;
  const out: Array<[string, string]> = [];
  for (const line of text.split("\n")) {
    const result = grammar.tokenizeLine(line, stack);
    for (const token of result.tokens) {
      out.push([line.slice(token.startIndex, token.endIndex), token.scopes.join(" ")]);
    }
    stack = result.ruleStack;
  }
  return out;
}

/** The scopes of the first token whose text is `piece`. */
function scopeOf(tokens: Array<[string, string]>, piece: string): string {
  const found = tokens.find(([text]) => text === piece);
  assert.ok(found, `a token "${piece}" in ${JSON.stringify(tokens)}`);
  return found[1];
}

describe("TextMate grammars", () => {
  for (const [scope, file] of Object.entries(grammarFiles)) {
    it(`${file} is valid JSON and every regex compiles in Oniguruma`, () => {
      const grammar = JSON.parse(fs.readFileSync(path.join(root, file), "utf8"));
      assert.equal(grammar.scopeName, scope);
      const all = regexes(grammar, "$", []);
      assert.ok(all.length > 0, "the grammar has rules");
      for (const [where, source] of all) {
        assert.doesNotThrow(() => new oniguruma.OnigScanner([source]), `${where}: ${source}`);
      }
    });
  }

  it("scopes comments, doc comments and block comments", async () => {
    const tokens = await tokenize("/// The arm.\n// plain\nAnyVar x = 1; /* block */");
    assert.match(scopeOf(tokens, " The arm."), /comment\.line\.documentation/);
    assert.match(scopeOf(tokens, " plain"), /comment\.line\.double-slash/);
    assert.match(scopeOf(tokens, " block "), /comment\.block/);
  });

  it("shows an #if 0 block as a comment, nested #if included, and its #else branch as code", async () => {
    const tokens = await tokenize("#if 0\nAnyVar a = 1;\n#if X\nAnyVar b = 2;\n#endif\n#else\nAnyVar c = 3;\n#endif");
    assert.match(scopeOf(tokens, "AnyVar a = 1;"), /comment\.block\.preprocessor\.if-zero/);
    assert.match(scopeOf(tokens, "AnyVar b = 2;"), /comment\.block\.preprocessor\.if-zero/);
    assert.match(scopeOf(tokens, "c"), /variable\.other\.declaration/);
    assert.match(scopeOf(tokens, "else"), /keyword\.control\.directive/);
    assert.doesNotMatch(scopeOf(tokens, "else"), /comment/);
  });

  it("does not take #if 1 or #if X for a comment", async () => {
    const tokens = await tokenize("#if 10\nAnyVar a = 1;\n#endif");
    assert.match(scopeOf(tokens, "a"), /variable\.other\.declaration/);
  });

  it("scopes directives and include paths with path macros", async () => {
    const tokens = await tokenize('#include "<ANYBODY_PATH_BODY>/Arm.any"\n#define SIDE 1\n#path MY_DIR "x"\n#var AnyVar V = #default;\n#ifpathexists "<P>/x"');
    assert.match(scopeOf(tokens, "include"), /keyword\.control\.directive\.include/);
    assert.match(scopeOf(tokens, "<ANYBODY_PATH_BODY>"), /string\.quoted\.double\.include.*variable\.other\.path-macro/);
    assert.match(scopeOf(tokens, "/Arm.any"), /string\.quoted\.double\.include/);
    assert.match(scopeOf(tokens, "SIDE"), /entity\.name\.function\.preprocessor/);
    assert.match(scopeOf(tokens, "MY_DIR"), /variable\.other\.path-macro/);
    assert.match(scopeOf(tokens, "var"), /storage\.modifier\.var/);
    assert.match(scopeOf(tokens, "default"), /storage\.modifier\.var/);
    assert.match(scopeOf(tokens, "ifpathexists"), /keyword\.control\.directive/);
  });

  it("scopes declarations, classes, references and scoping", async () => {
    const tokens = await tokenize("AnyFolder Segs = {\n  AnyRefFrame &Ref = ..Segs.UpperArm;\n  AnyKinMeasure m = Main.A;\n};");
    assert.match(scopeOf(tokens, "AnyFolder"), /support\.class/);
    assert.match(scopeOf(tokens, "Segs"), /variable\.other\.declaration/);
    assert.match(scopeOf(tokens, "&"), /storage\.modifier\.reference/);
    assert.match(scopeOf(tokens, "Ref"), /variable\.other\.declaration/);
    assert.match(scopeOf(tokens, ".."), /keyword\.operator\.scope/);
    assert.match(scopeOf(tokens, "Main"), /variable\.language\.main/);
  });

  it("reads ' as transpose, not the start of a string", async () => {
    const tokens = await tokenize("M = A'*B; AnyVar x = 1;");
    assert.match(scopeOf(tokens, "'"), /keyword\.operator\.transpose/);
    assert.match(scopeOf(tokens, "x"), /variable\.other\.declaration/);
  });

  it("scopes numbers in every form, strings with escapes and constants", async () => {
    const tokens = await tokenize('v = {1, 2.5, .5, 3., 1e-3, 2.5E+10}; s = "a\\"b\\n"; On; Off; pi;');
    for (const n of ["1", "2.5", ".5", "3.", "1e-3", "2.5E+10"]) {
      assert.match(scopeOf(tokens, n), /constant\.numeric/, n);
    }
    assert.match(scopeOf(tokens, '\\"'), /constant\.character\.escape/);
    assert.match(scopeOf(tokens, "\\n"), /constant\.character\.escape/);
    assert.match(scopeOf(tokens, "On"), /constant\.language/);
    assert.match(scopeOf(tokens, "pi"), /constant\.language/);
  });

  it("highlights macro files and settings files", async () => {
    const macro = await tokenize('load "Arm.main.any" -def N="1"\noperation Main.ArmStudy.InverseDynamics\nrun\nexit', "source.anyscript.macro");
    assert.match(scopeOf(macro, "load"), /keyword\.control\.command/);
    assert.match(scopeOf(macro, "-def"), /variable\.parameter\.option/);
    assert.match(scopeOf(macro, "run"), /keyword\.control\.command/);
    const settings = await tokenize("Main.HumanModel.Scale = 0.18;", "source.anyscript.settings");
    assert.match(scopeOf(settings, "Main"), /variable\.language\.main/);
    assert.match(scopeOf(settings, "0.18"), /constant\.numeric/);
  });
});
