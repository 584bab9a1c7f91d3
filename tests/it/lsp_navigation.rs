//! Navigation, hover and structure requests of the language server, driven over stdio on the arm
//! model of `fixtures/arm_nav` (three files: the main file, its segments and its parameters).

use std::path::{Path, PathBuf};

use anyscript_tests::lsp::{LspClient, file_uri, position_of};
use anyscript_tests::workspace_root;
use serde_json::{Value, json};

fn fixture_dir() -> PathBuf {
    workspace_root().join("tests/fixtures/arm_nav")
}

/// A server with the arm model open and analysed, with its main file's URI and text.
struct Session {
    client: LspClient,
    init: Value,
    main_uri: String,
    main_text: String,
    segments_uri: String,
    segments_text: String,
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).expect("the fixture exists")
}

fn start() -> Session {
    let dir = fixture_dir();
    let main = dir.join("ArmNav.main.any");
    let mut client = LspClient::start();
    let init = client.initialize(&dir, false, Value::Null);
    let main_uri = client.open(&main, 1);
    let diagnostics = client.diagnostics(&main_uri, Some(1));
    assert!(diagnostics.is_empty(), "{diagnostics:#?}");
    let segments = dir.join("Segments.any");
    Session {
        client,
        init,
        main_uri,
        main_text: read(&main),
        segments_uri: file_uri(&segments),
        segments_text: read(&segments),
    }
}

fn at(uri: &str, position: Value) -> Value {
    json!({"textDocument": {"uri": uri}, "position": position})
}

/// `uri line:character-character` of a location, with the URI's file name only.
fn place(location: &Value) -> String {
    let uri = location["uri"].as_str().unwrap_or("");
    let name = uri.rsplit('/').next().unwrap_or(uri);
    let range = &location["range"];
    format!(
        "{name} {}:{}-{}",
        range["start"]["line"], range["start"]["character"], range["end"]["character"]
    )
}

/// `name line:character-character` of the first occurrence of `needle` (plus `shift`) spanning
/// `len` characters.
fn expected(name: &str, text: &str, needle: &str, shift: usize, len: usize) -> String {
    let position = position_of(text, needle, shift);
    let character = position["character"].as_u64().unwrap_or(0) as usize;
    format!(
        "{name} {}:{character}-{}",
        position["line"],
        character + len
    )
}

#[test]
fn definition_follows_references_and_declaration_stops_at_them() {
    let mut s = start();
    // `ElbowNode` in `..Segs.UpperArm.ElbowNode`: the `AnyRefNode ElbowNode` line of the
    // included file.
    let use_site = position_of(
        &s.main_text,
        "&UpperArmNode = ..Segs.UpperArm.ElbowNode",
        32,
    );
    let definition = s
        .client
        .request("textDocument/definition", at(&s.main_uri, use_site));
    assert_eq!(
        place(&definition["result"]),
        expected(
            "Segments.any",
            &s.segments_text,
            "AnyRefNode ElbowNode = {sRel = {0.2",
            11,
            9
        )
    );

    // `ElbowRef` is a reference: definition goes on to `ElbowNode`, declaration stops at
    // `&ElbowRef`.
    let through = position_of(&s.main_text, "ElbowRef.sRel", 2);
    let definition = s
        .client
        .request("textDocument/definition", at(&s.main_uri, through.clone()));
    assert_eq!(
        place(&definition["result"]),
        expected(
            "Segments.any",
            &s.segments_text,
            "AnyRefNode ElbowNode = {sRel = {0.2",
            11,
            9
        )
    );
    let declaration = s
        .client
        .request("textDocument/declaration", at(&s.main_uri, through));
    assert_eq!(
        place(&declaration["result"]),
        expected("ArmNav.main.any", &s.main_text, "&ElbowRef", 1, 8)
    );

    // An include path leads to the file.
    let include = position_of(&s.main_text, "\"Segments.any\"", 3);
    let definition = s
        .client
        .request("textDocument/definition", at(&s.main_uri, include));
    assert_eq!(place(&definition["result"]), "Segments.any 0:0-0");
    s.client.shutdown();
}

#[test]
fn rename_edits_every_use_and_references_count_them() {
    let mut s = start();
    let declaration = position_of(&s.segments_text, "ElbowNode = {sRel = {0.2", 0);
    let references = s.client.request(
        "textDocument/references",
        json!({"textDocument": {"uri": s.segments_uri}, "position": declaration,
               "context": {"includeDeclaration": true}}),
    );
    let found = references["result"].as_array().cloned().unwrap_or_default();
    assert_eq!(found.len(), 3, "{references:#}");

    let prepare = s.client.request(
        "textDocument/prepareRename",
        at(&s.segments_uri, declaration.clone()),
    );
    assert_eq!(prepare["result"]["placeholder"], json!("ElbowNode"));
    let rename = s.client.request(
        "textDocument/rename",
        json!({"textDocument": {"uri": s.segments_uri}, "position": declaration,
               "newName": "Elbow"}),
    );
    let changes = rename["result"]["changes"]
        .as_object()
        .cloned()
        .unwrap_or_default();
    let mut edits: Vec<String> = changes
        .iter()
        .flat_map(|(uri, edits)| {
            edits
                .as_array()
                .cloned()
                .unwrap_or_default()
                .into_iter()
                .map(move |edit| {
                    assert_eq!(edit["newText"], json!("Elbow"));
                    place(&json!({"uri": uri, "range": edit["range"]}))
                })
        })
        .collect();
    edits.sort();
    let mut wanted = vec![
        expected(
            "ArmNav.main.any",
            &s.main_text,
            "&UpperArmNode = ..Segs.UpperArm.ElbowNode",
            32,
            9,
        ),
        expected(
            "ArmNav.main.any",
            &s.main_text,
            "ElbowRef = Segs.UpperArm.ElbowNode",
            25,
            9,
        ),
        expected(
            "Segments.any",
            &s.segments_text,
            "ElbowNode = {sRel = {0.2",
            0,
            9,
        ),
    ];
    wanted.sort();
    assert_eq!(edits, wanted, "{rename:#}");

    // A built-in member keeps its name: the rename is refused with the reason.
    let mass = position_of(&s.segments_text, "Mass = 2*a", 1);
    let refused = s.client.request(
        "textDocument/rename",
        json!({"textDocument": {"uri": s.segments_uri}, "position": mass, "newName": "M"}),
    );
    let message = refused["error"]["message"].as_str().unwrap_or("");
    assert!(message.contains("built-in member"), "{refused:#}");
    s.client.shutdown();
}

#[test]
fn include_paths_are_document_links() {
    let mut s = start();
    let links = s.client.request(
        "textDocument/documentLink",
        json!({"textDocument": {"uri": s.main_uri}}),
    );
    let targets: Vec<String> = links["result"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|link| {
            let target = link["target"].as_str().unwrap_or("");
            format!(
                "{} -> {}",
                link["range"]["start"]["line"],
                target.rsplit('/').next().unwrap_or(target)
            )
        })
        .collect();
    let line = |needle: &str| position_of(&s.main_text, needle, 0)["line"].clone();
    assert_eq!(
        targets,
        [
            format!("{} -> Parameters.any", line("#include \"Parameters.any\"")),
            format!("{} -> Segments.any", line("#include \"Segments.any\"")),
        ]
    );
    s.client.shutdown();
}

/// `a/b/c` for every symbol of a documentSymbol answer.
fn symbol_paths(symbols: &Value, prefix: &str, out: &mut Vec<String>) {
    for symbol in symbols.as_array().cloned().unwrap_or_default() {
        let path = format!("{prefix}{}", symbol["name"].as_str().unwrap_or(""));
        out.push(path.clone());
        symbol_paths(&symbol["children"], &format!("{path}/"), out);
    }
}

#[test]
fn outline_folding_and_the_model_tree() {
    let mut s = start();
    let symbols = s.client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": s.main_uri}}),
    );
    let mut paths = Vec::new();
    symbol_paths(&symbols["result"], "", &mut paths);
    for wanted in [
        "Main/ArmModel/GlobalRef/Shoulder",
        "Main/ArmModel/Jnts/Elbow/UpperArmNode",
        "Main/ArmModel/Drivers/ElbowMotion/Jnt",
        "Main/ArmModel/ElbowRef",
        "Main/ArmStudy/Model",
    ] {
        assert!(paths.iter().any(|p| p == wanted), "{wanted} in {paths:#?}");
    }
    // The segments are declared in the included file: its own outline holds them.
    let symbols = s.client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": s.segments_uri}}),
    );
    let mut paths = Vec::new();
    symbol_paths(&symbols["result"], "", &mut paths);
    assert!(
        paths.contains(&"Segs/UpperArm/ElbowNode".to_owned()),
        "{paths:#?}"
    );

    let folds = s.client.request(
        "textDocument/foldingRange",
        json!({"textDocument": {"uri": s.main_uri}}),
    );
    let if_line = position_of(&s.main_text, "#if USE_DRIVERS", 0)["line"].clone();
    let else_line = position_of(&s.main_text, "#else", 0)["line"]
        .as_u64()
        .unwrap_or(0);
    let folds = folds["result"].as_array().cloned().unwrap_or_default();
    assert!(
        folds
            .iter()
            .any(|f| f["startLine"] == if_line && f["endLine"] == json!(else_line - 1)),
        "{folds:#?}"
    );

    let tree = s.client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.modelTree", "arguments": [{"uri": s.main_uri}]}),
    );
    let root = &tree["result"];
    assert_eq!(root["name"], json!("Main"));
    let arm = root["children"]
        .as_array()
        .and_then(|children| children.iter().find(|c| c["name"] == json!("ArmModel")))
        .cloned()
        .unwrap_or_default();
    assert_eq!(arm["absoluteName"], json!("Main.ArmModel"));
    assert_eq!(arm["class"], json!("AnyFolder"));
    assert_eq!(arm["uri"], json!(s.main_uri));
    assert_eq!(
        arm["range"]["start"],
        position_of(&s.main_text, "ArmModel = {", 0)
    );
    let elbow_ref = arm["children"]
        .as_array()
        .and_then(|children| children.iter().find(|c| c["name"] == json!("ElbowRef")))
        .cloned()
        .unwrap_or_default();
    assert_eq!(
        elbow_ref["target"],
        json!("Main.ArmModel.Segs.UpperArm.ElbowNode")
    );

    let symbols = s
        .client
        .request("workspace/symbol", json!({"query": "ElbowNode"}));
    let names: Vec<String> = symbols["result"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|s| {
            format!(
                "{}.{}",
                s["containerName"].as_str().unwrap_or(""),
                s["name"].as_str().unwrap_or("")
            )
        })
        .collect();
    assert!(
        names.contains(&"Main.ArmModel.Segs.UpperArm.ElbowNode".to_owned())
            && names.contains(&"Main.ArmModel.Segs.ForeArm.ElbowNode".to_owned()),
        "{names:#?}"
    );
    s.client.shutdown();
}

#[test]
fn semantic_tokens_decode_to_the_expected_types() {
    let mut s = start();
    let legend = &s.init["result"]["capabilities"]["semanticTokensProvider"]["legend"];
    let types: Vec<String> = legend["tokenTypes"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|t| t.as_str().unwrap_or("").to_owned())
        .collect();
    let modifiers: Vec<String> = legend["tokenModifiers"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|t| t.as_str().unwrap_or("").to_owned())
        .collect();
    let tokens = s.client.request(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": s.main_uri}}),
    );
    let data: Vec<u64> = tokens["result"]["data"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .filter_map(Value::as_u64)
        .collect();
    // Decode the relative encoding into (line, text, type, modifiers).
    let lines: Vec<&str> = s.main_text.lines().collect();
    let (mut line, mut start) = (0u64, 0u64);
    let mut decoded = Vec::new();
    for chunk in data.chunks(5) {
        let [delta_line, delta_start, length, ty, bits] = chunk else {
            panic!("a token has five numbers: {chunk:?}");
        };
        if *delta_line > 0 {
            line += delta_line;
            start = *delta_start;
        } else {
            start += delta_start;
        }
        let text = &lines[line as usize][start as usize..(start + length) as usize];
        let names: Vec<&str> = modifiers
            .iter()
            .enumerate()
            .filter(|(bit, _)| bits & (1 << bit) != 0)
            .map(|(_, name)| name.as_str())
            .collect();
        decoded.push((
            line,
            format!(
                "{text}:{}{}",
                types[*ty as usize],
                if names.is_empty() {
                    String::new()
                } else {
                    format!("[{}]", names.join(","))
                }
            ),
        ));
    }
    let on_line = |needle: &str| {
        let wanted = position_of(&s.main_text, needle, 0)["line"]
            .as_u64()
            .unwrap_or(0);
        decoded
            .iter()
            .filter(|(line, _)| *line == wanted)
            .map(|(_, token)| token.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        on_line("AnyRefNode &UpperArmNode = ..Segs.UpperArm.ElbowNode"),
        [
            "AnyRefNode:class[defaultLibrary]",
            "UpperArmNode:reference[declaration]",
            "Segs:variable",
            "UpperArm:variable",
            "ElbowNode:variable",
        ]
    );
    assert_eq!(
        on_line("AnyVec3 ElbowPos = .ArmModel.ElbowRef.sRel"),
        [
            "AnyVec3:class[defaultLibrary]",
            "ElbowPos:variable[declaration]",
            "ArmModel:variable",
            "ElbowRef:reference",
            "sRel:property[defaultLibrary]",
        ]
    );
    assert_eq!(on_line("#if USE_DRIVERS"), ["USE_DRIVERS:macro"]);
    s.client.shutdown();
}

#[test]
fn hover_shows_values_and_doc_comments() {
    let mut s = start();
    let mass = position_of(&s.segments_text, "Mass = 2*a", 1);
    let hover = s
        .client
        .request("textDocument/hover", at(&s.segments_uri, mass));
    let text = hover["result"]["contents"]["value"].as_str().unwrap_or("");
    assert!(text.contains("Value: `4`"), "{text}");
    assert!(text.contains("Member of `AnySeg`"), "{text}");

    let arm = position_of(&s.main_text, "ArmModel = {", 2);
    let hover = s.client.request("textDocument/hover", at(&s.main_uri, arm));
    let text = hover["result"]["contents"]["value"].as_str().unwrap_or("");
    assert!(
        text.contains("The arm, everything the study simulates."),
        "{text}"
    );

    let node = position_of(&s.segments_text, "ElbowNode = {sRel = {0.2", 2);
    let hover = s
        .client
        .request("textDocument/hover", at(&s.segments_uri, node));
    let text = hover["result"]["contents"]["value"].as_str().unwrap_or("");
    assert!(text.contains("Where the forearm hinges."), "{text}");
    s.client.shutdown();
}
