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
            && super::polygon::has_polygons(&t)
        {
            table = Some(t);
        }
        let mut scenario: Scenario = match table {
            Some(mut table) => {
                super::polygon::resolve(&mut table, source_name)?;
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
        message.push_str(&format!(" (did you mean `{suggestion}`?)"));
    }
    message
}

/// serde's Rust type names in words a user of the file knows.
fn plain_types(message: &str) -> String {
    [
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
    .fold(message.to_string(), |m, (rust, words)| {
        m.replace(rust, words)
    })
}

/// From serde's "unknown field `x`, expected one of `a`, `b`", the known name nearest to x.
fn suggest_unknown_field(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (unknown, rest) = rest.split_once('`')?;
    let known: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
    known
        .into_iter()
        .map(|k| (edit_distance(unknown, k), k))
        .filter(|(d, k)| *d <= unknown.len().max(k.len()) / 2 + 1)
        .min()
        .map(|(_, k)| k.to_string())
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
