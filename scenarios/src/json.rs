//! Reading one JSON document into a typed value: the one reader of every input file
//! paddysim takes (scenario, sweep, tune, controller configuration, gate baseline, replay
//! configuration, a replay's field plan) and of the sweeps and scenarios the Python package
//! hands over.
//!
//! Why one reader: `serde_json::Deserializer` stops at the end of the first value, so a
//! second object, garbage or a merge-conflict marker after the closing brace was silently
//! ignored; and a file cut short was reported at the path `?` (the key serde had not yet
//! read). Here the rest of the text must be whitespace, and a file that ends early says
//! so with its line and column.

use serde::de::DeserializeOwned;

/// Why a text is not one JSON value of the expected shape.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", at_path(.path, .message))]
pub struct JsonError {
    /// Path of the field where it failed, such as `run.speed_mps` (empty when no field is
    /// to blame: the file ends early, or text follows the value).
    pub path: String,
    /// What is wrong, with the line and column.
    pub message: String,
}

/// `path: message`, or the message alone when no field is to blame.
pub fn at_path(path: &str, message: &str) -> String {
    if path.is_empty() {
        message.to_string()
    } else {
        format!("{path}: {message}")
    }
}

/// `text` as one JSON value of type `T`, nothing but whitespace after it. A type error
/// names the field's path (`guidance.kp: invalid type: string "x", expected f64 at line 3
/// column 17`).
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, JsonError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = known_path(&e.path().to_string());
        of_serde(path, e.into_inner())
    })?;
    de.end().map_err(|e| JsonError {
        path: String::new(),
        message: format!(
            "text after the JSON value at line {} column {}: a file holds one value (a second \
             object, stray text or a merge-conflict marker?)",
            e.line(),
            e.column()
        ),
    })?;
    Ok(value)
}

/// The part of serde_path_to_error's path that was read: it writes `?` for a key it had
/// not reached (`run.?` in a file cut inside `run`), `.` for the top level.
fn known_path(path: &str) -> String {
    let known: Vec<&str> = path
        .split('.')
        .filter(|p| !p.is_empty() && *p != "?")
        .collect();
    known.join(".")
}

fn of_serde(path: String, e: serde_json::Error) -> JsonError {
    if e.is_eof() {
        let inside = if path.is_empty() {
            String::new()
        } else {
            format!(", inside {path}")
        };
        return JsonError {
            path: String::new(),
            message: format!(
                "the file ends early, at line {} column {}{inside}: a value, a closing brace \
                 or bracket is missing",
                e.line(),
                e.column()
            ),
        };
    }
    JsonError {
        path,
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        #[serde(default)]
        a: Inner,
    }

    #[derive(Debug, Default, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        #[serde(default)]
        x: f64,
    }

    /// Caught: a second object, garbage or a merge-conflict marker after the value was
    /// ignored (`serde_json::Deserializer` without `end`).
    #[test]
    fn text_after_the_value_is_refused_with_its_line() {
        for (text, line) in [
            ("{\"a\": {\"x\": 1}}\n{\"a\": {}}\n", 2),
            ("{}\ngarbage", 2),
            ("{\"a\": {}}\n\n>>>>>>> theirs\n", 3),
        ] {
            let e = from_str::<Doc>(text).unwrap_err();
            assert_eq!(e.path, "", "{text:?}");
            assert!(
                e.message
                    .starts_with(&format!("text after the JSON value at line {line} ")),
                "{text:?}: {e}"
            );
        }
        assert_eq!(
            from_str::<Doc>("{\"a\": {\"x\": 2}}\n  \n").unwrap().a.x,
            2.0
        );
    }

    /// Caught: a file cut short was reported at the path `?` (or `a.?`).
    #[test]
    fn a_file_cut_short_says_it_ends_early_with_line_and_column() {
        let e = from_str::<Doc>("{\"a\": {\"x\": 1").unwrap_err();
        assert_eq!(e.path, "");
        assert!(
            e.message
                .starts_with("the file ends early, at line 1 column 13, inside a:"),
            "{e}"
        );
        let e = from_str::<Doc>("{\n  ").unwrap_err();
        assert!(
            e.message
                .starts_with("the file ends early, at line 2 column 2:"),
            "{e}"
        );
        assert!(!e.to_string().contains("?"), "no path `?`: {e}");
    }

    #[test]
    fn a_type_error_names_the_field() {
        let e = from_str::<Doc>("{\"a\": {\"x\": \"high\"}}").unwrap_err();
        assert_eq!(e.path, "a.x");
        assert!(e.message.contains("invalid type: string"), "{e}");
    }
}
