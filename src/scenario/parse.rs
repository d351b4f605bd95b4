//! TOML parsing with errors that name the file, the place and the fix.

use super::{Scenario, validate};

/// Why a scenario could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read at all.
    #[error("{source_name}: cannot read the file: {message}")]
    Io {
        /// File name as given.
        source_name: String,
        /// The operating system's reason.
        message: String,
    },
    /// Not valid TOML, a wrong type, a missing or an unknown field.
    #[error("{source_name}: {message}")]
    Parse {
        /// File name as given.
        source_name: String,
        /// The parser's message (with line and column), plus a suggestion where one helps.
        message: String,
    },
    /// Parsed, but a value breaks an invariant.
    #[error("{source_name}: {field} = {value}: expected {expected}")]
    Invalid {
        /// File name as given.
        source_name: String,
        /// Dotted path of the field, e.g. `radars[1].position_km`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
}

impl ScenarioError {
    /// The field this error is about, where it is about one.
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl Scenario {
    /// Parses and validates a scenario. `source_name` names the file in error messages.
    /// Tables the scenario names (`[detection]`) are read relative to the current directory.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str_in(text, source_name, std::path::Path::new(""))
    }

    /// Parses and validates a scenario whose tables are relative to `base_dir`.
    pub fn from_toml_str_in(
        text: &str,
        source_name: &str,
        base_dir: &std::path::Path,
    ) -> Result<Scenario, ScenarioError> {
        let parse_error = |e: toml::de::Error| ScenarioError::Parse {
            source_name: source_name.to_string(),
            message: describe_toml_error(&e, text),
        };
        let mut table = super::latlon::resolve(text, source_name)?;
        if table.is_none()
            && let Ok(t) = text.parse::<toml::Table>()
            && super::zone_input::has_zone_input(&t)
        {
            table = Some(t);
        }
        let mut scenario: Scenario = match table {
            Some(mut table) => {
                super::zone_input::resolve(&mut table, source_name, base_dir)?;
                table.try_into().map_err(parse_error)?
            }
            None => toml::from_str(text).map_err(parse_error)?,
        };
        let invalid = |issue: super::validate::Issue| ScenarioError::Invalid {
            source_name: source_name.to_string(),
            field: issue.field,
            value: issue.value,
            expected: issue.expected,
        };
        validate(&scenario).map_err(invalid)?;
        super::detection::load_tables(&mut scenario, base_dir).map_err(invalid)?;
        super::terrain::load(&mut scenario, base_dir).map_err(invalid)?;
        Ok(scenario)
    }

    /// Checks every invariant again, as reading checks them: for a scenario changed after it
    /// was read (a command line's overrides, a binding's edits). `source_name` names it in
    /// the error, e.g. "scenario.toml with --fit five-point".
    pub fn revalidate(&self, source_name: &str) -> Result<(), ScenarioError> {
        validate(self).map_err(|issue| ScenarioError::Invalid {
            source_name: source_name.to_string(),
            field: issue.field,
            value: issue.value,
            expected: issue.expected,
        })
    }

    /// Reads a scenario from a TOML table of the file's fields (as [`Scenario::to_toml_table`]
    /// gives, or as a binding builds from a dictionary), with the same checks as a file:
    /// unknown fields, types, every invariant, and the tables it names read relative to
    /// `base_dir`. `source_name` names the table in error messages.
    pub fn from_toml_table_in(
        table: toml::Table,
        source_name: &str,
        base_dir: &std::path::Path,
    ) -> Result<Scenario, ScenarioError> {
        // Through the text, so that a table and a file take exactly one path (lat/lon points
        // included) and errors quote the offending `key = value` line.
        let text = toml::to_string(&table).map_err(|e| ScenarioError::Parse {
            source_name: source_name.to_string(),
            message: format!("not representable as TOML: {e}"),
        })?;
        Scenario::from_toml_str_in(&text, source_name, base_dir)
    }

    /// The scenario as a TOML table of the file's fields, absent optional fields left out;
    /// [`Scenario::from_toml_table_in`] reads it back into an equal scenario.
    pub fn to_toml_table(&self) -> toml::Table {
        let mut table =
            toml::Table::try_from(self).expect("every scenario field is representable in TOML");
        // A region polygon is written alone: its box is its bounding box.
        if let Some(toml::Value::Table(region)) = table.get_mut("region")
            && region.contains_key("polygon_km")
        {
            region.remove("x_km");
            region.remove("y_km");
        }
        // Polygon zones go back where a file writes them: `[[obstacles]]` entries.
        if let Some(toml::Value::Array(zones)) = table.remove("polygons") {
            let obstacles = table
                .entry("obstacles")
                .or_insert_with(|| toml::Value::Array(Vec::new()));
            if let toml::Value::Array(list) = obstacles {
                list.extend(zones);
            }
        }
        table
    }

    /// Reads, parses and validates a scenario file.
    pub fn from_file(path: &std::path::Path) -> Result<Scenario, ScenarioError> {
        let source_name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ScenarioError::Io {
            source_name: source_name.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ScenarioError::Parse {
            source_name: source_name.clone(),
            message: format!(
                "not UTF-8 text (invalid byte at offset {}): expected a TOML scenario file",
                e.utf8_error().valid_up_to()
            ),
        })?;
        let base_dir = path.parent().unwrap_or(std::path::Path::new(""));
        Scenario::from_toml_str_in(&text, &source_name, base_dir)
    }
}

/// The toml crate's message on one line, with "did you mean" for unknown fields.
fn describe_toml_error(error: &toml::de::Error, text: &str) -> String {
    // One clean line: the place as "at line L, column C" (from the error's span, counted in
    // characters from 1) and the parser's message without its multi-line quote of the file.
    let place = error.span().map(|span| {
        let before = &text[..span.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        // The offending line itself, quoted, so that the message shows what was written.
        let quote = text.lines().nth(line - 1).map(str::trim).unwrap_or("");
        if quote.is_empty() {
            format!("at line {line}, column {column}: ")
        } else {
            format!("at line {line}, column {column} (`{quote}`): ")
        }
    });
    let reason = plain_types(error.message().trim());
    let mut message = format!("{}{reason}", place.unwrap_or_default())
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
        .chars()
        // Never echo raw control bytes to a terminal.
        .map(|c| {
            if c.is_control() {
                format!("\\u{{{:x}}}", u32::from(c))
            } else {
                c.to_string()
            }
        })
        .collect::<String>();
    if let Some(suggestion) = suggest_unknown_field(error.message()) {
        match unit_of(&suggestion) {
            Some(unit) => {
                message.push_str(&format!(" (did you mean `{suggestion}`, in {unit}?)"));
            }
            None => message.push_str(&format!(" (did you mean `{suggestion}`?)")),
        }
    }
    message
}

/// serde's Rust type names in words a user of the file knows: "a number", "a table", "an
/// array", never `f64`, `struct Vehicle` or "sequence".
fn plain_types(message: &str) -> String {
    // "expected struct Vehicle": the struct's name is the program's, the table the file's.
    let mut message = message.to_string();
    while let Some(at) = message.find("expected struct ") {
        let rest = &message[at + "expected struct ".len()..];
        let name_len = rest
            .find(|c: char| !c.is_alphanumeric() && c != '_')
            .unwrap_or(rest.len());
        message = format!("{}expected a table{}", &message[..at], &rest[name_len..]);
    }
    [
        ("floating point `", "number `"),
        ("invalid type: integer `", "invalid type: whole number `"),
        ("invalid value: integer `", "invalid value: whole number `"),
        ("invalid type: map,", "invalid type: a table,"),
        ("invalid type: sequence,", "invalid type: an array,"),
        ("expected a sequence", "expected an array"),
        ("expected a map", "expected a table"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected a boolean", "expected true or false"),
    ]
    .iter()
    .fold(message, |m, (rust, words)| m.replace(rust, words))
}

/// From serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant"), the
/// known name meant by x.
///
/// Field names end in their unit (`v_max_kmh`, `u_max_ms2`), so a name written with another
/// unit (`v_max_ms`, `altitude_m`) means the field with the same stem, whatever the edit
/// distance says (`v_max_ms` is nearer to `u_max_ms2` by letters). The stems are compared
/// first, then the whole names. The caller names the suggested field's unit ([`unit_of`]).
fn suggest_unknown_field(message: &str) -> Option<String> {
    let rest = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))?;
    let (unknown, rest) = rest.split_once('`')?;
    let known: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
    if let Some((stem, _)) = split_unit(unknown) {
        let by_stem = known
            .iter()
            .filter_map(|k| split_unit(k).map(|(s, _)| (edit_distance(stem, s), *k)))
            .filter(|(d, _)| *d <= 1)
            .min();
        if let Some((_, k)) = by_stem
            && k != unknown
        {
            return Some(k.to_string());
        }
    }
    known
        .into_iter()
        .map(|k| (edit_distance(unknown, k), k))
        .filter(|(d, k)| *d <= unknown.len().max(k.len()) / 2 + 1)
        .min()
        .map(|(_, k)| k.to_string())
}

/// Unit endings of field names, the scenario's own and the ones people write instead, with
/// the unit in words for the scenario's own.
const UNIT_WORDS: &[(&str, Option<&str>)] = &[
    ("km", Some("km")),
    ("kmh", Some("km/h")),
    ("ms2", Some("m/s²")),
    ("s", Some("seconds")),
    ("m2", Some("m²")),
    ("db", Some("dB")),
    ("m", None),
    ("ms", None),
    ("mps", None),
    ("kms", None),
    ("kph", None),
    ("kmph", None),
    ("mph", None),
    ("kn", None),
    ("kt", None),
    ("knots", None),
    ("fps", None),
    ("ft", None),
    ("nm", None),
    ("mi", None),
    ("h", None),
    ("hr", None),
    ("min", None),
    ("sec", None),
    ("ms2s", None),
    ("mss", None),
    ("kms2", None),
    ("g", None),
    ("dbsm", None),
    ("sqm", None),
];

/// A name split at its last `_` when what follows is a unit ending: (stem, ending).
fn split_unit(name: &str) -> Option<(&str, &str)> {
    let (stem, unit) = name.rsplit_once('_')?;
    let lower = unit.to_ascii_lowercase();
    (!stem.is_empty() && UNIT_WORDS.iter().any(|(u, _)| *u == lower)).then_some((stem, unit))
}

/// The unit of a scenario field from its ending, in words: `v_max_kmh` → "km/h".
fn unit_of(name: &str) -> Option<&'static str> {
    let (_, unit) = split_unit(name)?;
    UNIT_WORDS
        .iter()
        .find(|(u, _)| *u == unit)
        .and_then(|(_, words)| *words)
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_field_suggests_nearest_name() {
        let text = super::super::PAPER_FIG6_TOML.replace("v_max_kmh", "vmax_kmh");
        let err = Scenario::from_toml_str(&text, "s.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("s.toml"), "{msg}");
        assert!(msg.contains("vmax_kmh"), "{msg}");
        assert!(msg.contains("did you mean `v_max_kmh`"), "{msg}");
        assert!(msg.contains("line"), "{msg}");
    }

    fn message_of(from: &str, to: &str) -> String {
        let text = super::super::PAPER_FIG6_TOML.replacen(from, to, 1);
        assert_ne!(
            text,
            super::super::PAPER_FIG6_TOML,
            "{from:?} is in the file"
        );
        Scenario::from_toml_str(&text, "s.toml")
            .unwrap_err()
            .to_string()
    }

    /// Issue #20: a field written with another unit means the field of the same stem, by
    /// the unit suffix, not the nearest name by letters (`v_max_ms` is nearer to
    /// `u_max_ms2`); the suggestion says the field's unit.
    #[test]
    fn another_unit_suggests_the_field_of_the_same_stem() {
        let msg = message_of("v_max_kmh", "v_max_ms");
        assert!(msg.contains("did you mean `v_max_kmh`, in km/h?"), "{msg}");
        let msg = message_of("altitude_km", "altitude_m");
        assert!(msg.contains("did you mean `altitude_km`, in km?"), "{msg}");
        let msg = message_of("u_max_ms2", "u_max_mss");
        assert!(msg.contains("did you mean `u_max_ms2`, in m/s²?"), "{msg}");
        let msg = message_of("dt_s", "dt_min");
        assert!(msg.contains("did you mean `dt_s`, in seconds?"), "{msg}");
        let msg = message_of("v_max_kmh", "vmax_kph");
        assert!(msg.contains("did you mean `v_max_kmh`, in km/h?"), "{msg}");
        // A field without a unit still gets the nearest name.
        let msg = message_of("polygon_sides", "polygon_side");
        assert!(msg.contains("did you mean `polygon_sides`?"), "{msg}");
    }

    /// Issue #20: one clean line with line:column and the line as written, types in words
    /// a user knows, never a Rust type or the program's struct names.
    #[test]
    fn parse_errors_are_one_line_in_plain_words() {
        let cases = [
            ("dt_s = 20.0", "dt_s = \"twenty\"", "expected a number"),
            (
                "horizon_steps = 24",
                "horizon_steps = 2.5",
                "number `2.5`, expected a whole number",
            ),
            (
                "start_km = [-4.0, -4.0]",
                "start_km = -4.0",
                "expected an array",
            ),
            ("[vehicle]", "vehicle = 3\n[vehicle_x]", "expected a table"),
            (
                "polygon_sides = 16",
                "polygon_sides = true",
                "expected a whole number",
            ),
        ];
        for (from, to, words) in cases {
            let msg = message_of(from, to);
            assert!(msg.starts_with("s.toml: at line "), "{msg}");
            assert!(msg.contains(", column "), "{msg}");
            assert!(msg.contains(words), "{to}: {msg}");
            assert!(
                !msg.contains('\n') && !msg.contains(" | "),
                "one clean line: {msg}"
            );
            for rust in [
                "f64", "u32", "usize", "struct", "Vehicle", "sequence", "map,",
            ] {
                assert!(!msg.contains(rust), "{to}: {rust} in {msg}");
            }
        }
        let msg = message_of("fit = \"least-squares\"", "fit = \"leastsquares\"");
        assert!(msg.contains("did you mean `least-squares`?"), "{msg}");
    }

    /// Words come from enums: a fit is named in messages as a file writes it.
    #[test]
    fn fit_kinds_read_as_the_file_writes_them() {
        use super::super::FitKind;
        for fit in [
            FitKind::LeastSquares,
            FitKind::FivePoint,
            FitKind::Conservative,
            FitKind::Optimistic,
        ] {
            let written = toml::Value::try_from(fit).unwrap();
            assert_eq!(written.as_str(), Some(fit.to_string().as_str()));
        }
    }

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
    }

    #[test]
    fn wrong_type_names_the_place() {
        let text = super::super::PAPER_FIG6_TOML.replace("dt_s = 20.0", "dt_s = \"twenty\"");
        let msg = Scenario::from_toml_str(&text, "s.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("dt_s"), "{msg}");
        assert!(msg.contains("line"), "{msg}");
    }

    #[test]
    fn toml_table_round_trips() {
        let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        for name in [
            "paper-fig6.toml",
            "paper-fig6-geo.toml",
            "radar-tables.toml",
            "airspace-geojson.toml",
        ] {
            let s = Scenario::from_file(&base.join(name)).expect("shipped scenario");
            let table = s.to_toml_table();
            let back = Scenario::from_toml_table_in(table, name, &base).expect("round trip");
            assert_eq!(back, s, "{name}");
        }
    }

    #[test]
    fn toml_table_is_validated_like_a_file() {
        let mut table = Scenario::paper_fig6().to_toml_table();
        table["time"]["dt_s"] = toml::Value::Float(-1.0);
        let err =
            Scenario::from_toml_table_in(table, "dict", std::path::Path::new("")).unwrap_err();
        assert_eq!(err.field(), Some("time.dt_s"), "{err}");
        assert_eq!(
            err.to_string(),
            "dict: time.dt_s = -1.0: expected a positive number"
        );

        let mut table = Scenario::paper_fig6().to_toml_table();
        table["vehicle"]
            .as_table_mut()
            .expect("a table")
            .insert("vmax_kmh".into(), toml::Value::Float(1.0));
        let msg = Scenario::from_toml_table_in(table, "dict", std::path::Path::new(""))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("did you mean `v_max_kmh`"), "{msg}");
    }

    #[test]
    fn built_in_scenario_parses() {
        let s = Scenario::paper_fig6();
        assert_eq!(s.display_name(), "paper-fig6");
        assert_eq!(s.time.horizon_steps, 24);
        assert_eq!(s.x_breaks_km().len(), 9);
    }
}
