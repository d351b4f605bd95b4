//! The shipped `src/bindings.rs` must declare exactly the functions of the vendored
//! `highs_c_api.h`, each with as many parameters, and every `kHighs*` constant with the
//! header's value: a header updated without regenerating the bindings fails here.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    fs::read_to_string(&path).unwrap_or_else(|err| panic!("{}: {err}", path.display()))
}

/// `/* ... */` and `// ...` comments removed, so that documentation examples in the header
/// are not taken for declarations.
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("/*").into_iter().chain(rest.find("//")).min() {
        out.push_str(&rest[..start]);
        if rest[start..].starts_with("/*") {
            let end = rest[start..]
                .find("*/")
                .map_or(rest.len(), |e| start + e + 2);
            rest = &rest[end..];
        } else {
            let end = rest[start..].find('\n').map_or(rest.len(), |e| start + e);
            rest = &rest[end..];
        }
    }
    out.push_str(rest);
    out
}

/// Number of comma-separated parameters in a parameter list (`void` or nothing is zero).
fn parameter_count(list: &str) -> usize {
    let list = list.trim();
    if list.is_empty() || list == "void" {
        0
    } else {
        list.trim_end_matches(',').split(',').count()
    }
}

/// Function name → parameter count, for every `Highs_*(...)` with external linkage declared
/// in `text`, found by the name followed by its parenthesised list.
fn declarations(text: &str, prefix: &str) -> BTreeMap<String, usize> {
    let mut found = BTreeMap::new();
    let mut rest = text;
    while let Some(at) = rest.find(prefix) {
        let after = &rest[at + prefix.len()..];
        let name_len = after
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(after.len());
        let name = format!("Highs_{}", &after[..name_len]);
        let tail = after[name_len..].trim_start();
        let preceded_by_ident = rest[..at]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_');
        // A `static` function has internal linkage: there is nothing to link, so bindgen
        // rightly binds none (HiGHS 1.16 declares `static const char* Highs_compilationDate`).
        let statement_start = rest[..at].rfind([';', '}', '#']).map_or(0, |i| i + 1);
        let is_static = rest[statement_start..at]
            .split_whitespace()
            .any(|w| w == "static");
        if let (false, false, Some(list)) = (preceded_by_ident, is_static, tail.strip_prefix('('))
            && let Some(close) = list.find(')')
        {
            found.insert(name, parameter_count(&list[..close]));
        }
        rest = &after[name_len..];
    }
    found
}

fn header_constants(header: &str) -> BTreeMap<String, i64> {
    header
        .lines()
        .filter_map(|line| line.trim().strip_prefix("static const HighsInt "))
        .filter_map(|decl| {
            let (name, value) = decl.trim_end_matches(';').split_once('=')?;
            Some((name.trim().to_owned(), value.trim().parse().ok()?))
        })
        .collect()
}

#[test]
fn every_header_function_is_bound_with_its_arity_and_nothing_else() {
    let header = strip_comments(&read("HiGHS/highs/interfaces/highs_c_api.h"));
    let bindings = read("src/bindings.rs");
    let in_header = declarations(&header, "Highs_");
    let in_bindings = declarations(&bindings, "pub fn Highs_");
    assert!(
        in_header.len() > 100,
        "found only {} header functions",
        in_header.len()
    );
    let missing: Vec<_> = in_header
        .keys()
        .filter(|f| !in_bindings.contains_key(*f))
        .collect();
    let extra: Vec<_> = in_bindings
        .keys()
        .filter(|f| !in_header.contains_key(*f))
        .collect();
    assert!(
        missing.is_empty(),
        "in the header, not in bindings.rs: {missing:?}"
    );
    assert!(
        extra.is_empty(),
        "in bindings.rs, not in the header: {extra:?}"
    );
    for (name, count) in &in_header {
        assert_eq!(in_bindings[name], *count, "{name}: parameter count");
    }
}

#[test]
fn every_header_constant_has_its_value_in_the_bindings() {
    let header = header_constants(&read("HiGHS/highs/interfaces/highs_c_api.h"));
    let bindings = read("src/bindings.rs");
    assert!(
        header.len() > 50,
        "found only {} header constants",
        header.len()
    );
    for (name, value) in &header {
        let line = format!("pub const {name}: HighsInt = {value};");
        assert!(bindings.contains(&line), "bindings.rs lacks `{line}`");
    }
}

#[test]
fn the_functions_this_project_and_the_highs_crate_call_link_and_run() {
    // A tiny MILP through the raw API: min x + y, x + 2y >= 3, x, y integer in [0, 5].
    use highs_sys::*;
    unsafe {
        let highs = Highs_create();
        assert_eq!(
            Highs_setBoolOptionValue(highs, c"output_flag".as_ptr(), 0),
            STATUS_OK
        );
        let col_cost = [1.0, 1.0];
        let col_lower = [0.0, 0.0];
        let col_upper = [5.0, 5.0];
        let row_lower = [3.0];
        let row_upper = [f64::INFINITY];
        let a_start = [0, 1];
        let a_index = [0, 0];
        let a_value = [1.0, 2.0];
        let integrality = [VAR_TYPE_INTEGER, VAR_TYPE_INTEGER];
        let status = Highs_passMip(
            highs,
            2,
            1,
            2,
            MATRIX_FORMAT_COLUMN_WISE,
            OBJECTIVE_SENSE_MINIMIZE,
            0.0,
            col_cost.as_ptr(),
            col_lower.as_ptr(),
            col_upper.as_ptr(),
            row_lower.as_ptr(),
            row_upper.as_ptr(),
            a_start.as_ptr(),
            a_index.as_ptr(),
            a_value.as_ptr(),
            integrality.as_ptr(),
        );
        assert_eq!(status, STATUS_OK);
        assert_eq!(Highs_run(highs), STATUS_OK);
        assert_eq!(Highs_getModelStatus(highs), MODEL_STATUS_OPTIMAL);
        let objective = Highs_getObjectiveValue(highs);
        assert!((objective - 2.0).abs() < 1e-9, "objective {objective}");
        Highs_destroy(highs);
    }
}
