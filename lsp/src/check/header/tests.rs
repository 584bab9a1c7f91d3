use super::*;

fn header(text: &str) -> Header {
    parse(text, "test_x", None).expect("valid header")
}

fn defines(combination: &Combination) -> Vec<(String, Option<String>)> {
    combination
        .defines
        .iter()
        .filter(|(name, _)| name != "TEST_NAME")
        .cloned()
        .collect()
}

fn d(name: &str, value: &str) -> (String, Option<String>) {
    (name.to_owned(), Some(value.to_owned()))
}

#[test]
fn header_is_the_leading_comment_lines() {
    assert_eq!(
        header_code("//a = 1\r\n///b = 2\n// c\nMain = {};\n//d = 3\n"),
        "a = 1\nb = 2\n c\n"
    );
    assert_eq!(header_code(" //a = 1\n"), "");
}

#[test]
fn a_list_of_dicts_is_one_combination_each() {
    let h = header(
        "//define = [\n//  {'A':'1'},  # first\n//#  {'A':'2'},\n//  {'A': 3, \"B\": None},\n//]\nMain = {};\n",
    );
    assert_eq!(h.combinations.len(), 2);
    assert_eq!(defines(&h.combinations[0]), [d("A", "1")]);
    assert_eq!(defines(&h.combinations[1]), [d("A", "3"), d("B", "")]);
    assert_eq!(h.combinations[1].label, "-D A=3 -D B=");
    assert_eq!(h.define_line, 1);
    assert_eq!(
        h.combinations[1].defines.last(),
        Some(&d("TEST_NAME", "\"test_x_1\""))
    );
}

#[test]
fn a_tuple_of_lists_is_their_product() {
    let h = header(
        "//define = (\n// [\n//  {'FP':'\"1\"'},\n//  {'FP':'\"2a\"'},\n// ],\n// [\n//  {'D':0.01},\n//  {'D': 0.5}, {'D': 1e-7}, {'D': True}\n// ],\n//)\n",
    );
    assert_eq!(h.combinations.len(), 8);
    assert_eq!(
        defines(&h.combinations[0]),
        [d("D", "0.01"), d("FP", "\"1\"")]
    );
    assert_eq!(defines(&h.combinations[2])[0], d("D", "1e-07"));
    assert_eq!(
        defines(&h.combinations[7]),
        [d("D", "1"), d("FP", "\"2a\"")]
    );
}

#[test]
fn a_dict_is_one_combination_and_no_define_is_one_empty_one() {
    let h = header("//define = {'X': 'ON'}\n");
    assert_eq!(h.combinations.len(), 1);
    assert_eq!(defines(&h.combinations[0]), [d("X", "ON")]);
    let h = header("// no header here\nMain = {};");
    assert_eq!(h.combinations.len(), 1, "{h:?}");
    assert!(defines(&h.combinations[0]).is_empty());
    let h = header("//define = []\n");
    assert_eq!(h.combinations.len(), 1);
}

#[test]
fn errors_lists_and_other_statements() {
    let h = header(
        "//import pytest\n//ignore_errors = [\"'Set Value' operation on\", 'x']\n//fatal_warnings = True;\n//pytest_markers = [pytest.mark.xfail]\n//save_study=[\n//  \"Main.S\",\n//]\n//expect_errors = ['Unresolved object']\n",
    );
    assert_eq!(h.ignore_errors, ["'Set Value' operation on", "x"]);
    assert_eq!(h.expect_errors, ["Unresolved object"]);
    assert_eq!(h.expect_line, 8);
    assert_eq!(h.ignored, None);
}

#[test]
fn invalid_python_ignores_the_whole_header() {
    // A double comma, and prose after the slashes: both are syntax errors for Python,
    // which AnyPyTools swallows, dropping every setting.
    for text in [
        "//define = [\n//  {'A':'1'},,\n//]\n//ignore_errors = ['x']\n",
        "//define = {'A':'1'}\n// Test related setup.\n",
        "//define = {'A':'1'}\n//Test related setup.\n",
    ] {
        let h = header(text);
        assert!(h.ignored.is_some(), "{text}");
        assert_eq!(h.combinations.len(), 1);
        assert!(defines(&h.combinations[0]).is_empty(), "{text}");
        assert!(h.ignore_errors.is_empty());
    }
}

#[test]
fn malformed_values_are_errors() {
    assert!(parse("//define = 3\n", "t", None).is_err());
    assert!(parse("//define = [1]\n", "t", None).is_err());
    assert!(parse("//define = {'A': [1]}\n", "t", None).is_err());
    assert!(parse("//expect_errors = [1]\n", "t", None).is_err());
    let error = parse(
        "//x = 1\n//define = [{'A': i} for i in range(3)]\n",
        "t",
        None,
    )
    .expect_err("a comprehension is not computed");
    assert_eq!(error.line, 2);
}

#[test]
fn bm_constants_replace_values() {
    let map = parse_bm_constants(
        "## generated\n\n# Mapping\n{\n'ON': '1',\n'_LEG_MODEL_TLEM2_': '2',\n'X': '\"Leg\"',\n}\n",
    )
    .expect("a dict");
    let h = parse(
        "//define = {'BM_ARM':'ON', 'BM_LEG':'_LEG_MODEL_TLEM2_', 'Y': 'X', 'Z': 'other'}\n",
        "t",
        Some(&map),
    )
    .expect("valid");
    assert_eq!(
        defines(&h.combinations[0]),
        [
            d("BM_ARM", "1"),
            d("BM_LEG", "2"),
            d("Y", "\"Leg\""),
            d("Z", "other")
        ]
    );
}

#[test]
fn paths_multiply_with_defines() {
    let h = header("//define = [{'A':'1'}, {'A':'2'}]\n//path = {'P': '../data'}\n");
    assert_eq!(h.combinations.len(), 2);
    assert_eq!(
        h.combinations[1].paths,
        [("P".to_owned(), "../data".to_owned())]
    );
    assert_eq!(h.combinations[1].label, "-D A=2 -p P=../data");
}

#[test]
fn percent_g() {
    for (value, text) in [
        (0.01, "0.01"),
        (0.5, "0.5"),
        (1.0, "1"),
        (1.75, "1.75"),
        (123456.0, "123456"),
        (1234567.0, "1.23457e+06"),
        (0.0001, "0.0001"),
        (0.00001, "1e-05"),
        (-2.5, "-2.5"),
    ] {
        assert_eq!(format_g(value), text, "{value}");
    }
}
