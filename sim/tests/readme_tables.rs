//! README's tables of measured figures are generated, so that they cannot go stale: each
//! sits between `<!-- readme-tables:NAME -->` and `<!-- /readme-tables:NAME -->` and must
//! equal its source, the tool's own output committed in `scripts/readme-tables/NAME.md`
//! (`scripts/readme-tables.sh` measures them again with the release binary and rewrites
//! both), or, for the list of the paper's findings, what `sim/tests/paper_findings.rs`'s
//! `#[ignore]` markers say. `PADDYSIM_UPDATE_README=1` writes README instead of comparing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(path: &str) -> String {
    std::fs::read_to_string(repo().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// `text` with the block `name` replaced by `body`, or why it cannot be.
fn splice(text: &str, name: &str, body: &str) -> Result<String, String> {
    let open = format!("<!-- readme-tables:{name} -->\n");
    let close = format!("<!-- /readme-tables:{name} -->");
    let start = text
        .find(&open)
        .ok_or_else(|| format!("README has no marker {open:?}"))?
        + open.len();
    let end = text[start..]
        .find(&close)
        .ok_or_else(|| format!("README has no marker {close:?} after {open:?}"))?
        + start;
    Ok(format!("{}{}{}", &text[..start], body, &text[end..]))
}

/// One finding of `paper_findings.rs`: the test's name and, if it is ignored, why.
struct Finding {
    test: String,
    ignored: Option<String>,
}

/// The `#[test]` functions of a test file and their `#[ignore]` reasons, in file order.
fn findings(source: &str) -> Vec<Finding> {
    let mut out = Vec::new();
    let mut in_test = false;
    let mut ignored = None;
    for line in source.lines().map(str::trim) {
        if line == "#[test]" {
            in_test = true;
            ignored = None;
        } else if let Some(rest) = line.strip_prefix("#[ignore") {
            let reason = rest.trim_start_matches([' ', '=']).trim_end_matches(']');
            ignored = Some(reason.trim_matches('"').to_string());
        } else if let (true, Some(rest)) = (in_test, line.strip_prefix("fn ")) {
            let test = rest.split('(').next().unwrap_or_default().to_string();
            out.push(Finding {
                test,
                ignored: ignored.take(),
            });
            in_test = false;
        }
    }
    out
}

/// The README's table of the findings: which are tested and which are ignored, and why.
fn findings_table(source: &str) -> String {
    let mut s =
        String::from("| test (`sim/tests/paper_findings.rs`) | in `cargo test` |\n|---|---|\n");
    for f in findings(source) {
        let status = match &f.ignored {
            None => "tested, holds".to_string(),
            Some(why) if why.is_empty() => "ignored: does not hold".to_string(),
            Some(why) => format!("ignored: does not hold ({why})"),
        };
        s.push_str(&format!("| `{}` | {status} |\n", f.test));
    }
    s
}

/// Every generated block of README and what it must hold.
fn blocks() -> Vec<(&'static str, String)> {
    vec![
        ("tune", read("scripts/readme-tables/tune.md")),
        (
            "physics-rate",
            read("scripts/readme-tables/physics-rate.md"),
        ),
        (
            "findings",
            findings_table(&read("sim/tests/paper_findings.rs")),
        ),
    ]
}

#[test]
fn readme_tables_equal_their_sources() {
    let before = read("README.md");
    let mut readme = before.clone();
    let mut stale = Vec::new();
    for (name, body) in blocks() {
        let after = splice(&readme, name, &body).unwrap();
        if after != readme {
            stale.push(name);
        }
        readme = after;
    }
    if std::env::var("PADDYSIM_UPDATE_README").as_deref() == Ok("1") {
        if readme != before {
            std::fs::write(repo().join("README.md"), readme).unwrap();
        }
        return;
    }
    assert!(
        stale.is_empty(),
        "README's tables {stale:?} differ from their sources: run `bash \
         scripts/readme-tables.sh` (measures again), or `PADDYSIM_UPDATE_README=1 cargo test \
         -p sim --test readme_tables` (copies the committed sources in)"
    );
}

#[test]
fn the_findings_table_reads_the_ignore_markers() {
    let source = "#[test]\nfn holds() {}\n\n#[test]\n#[ignore = \"12° is 14.8 cm\"]\nfn \
                  fails_on_the_paddy() {}\n#[test]\n#[ignore]\nfn bare() {}\nfn helper() {}\n";
    assert_eq!(
        findings_table(source),
        "| test (`sim/tests/paper_findings.rs`) | in `cargo test` |\n|---|---|\n\
         | `holds` | tested, holds |\n\
         | `fails_on_the_paddy` | ignored: does not hold (12° is 14.8 cm) |\n\
         | `bare` | ignored: does not hold |\n"
    );
}

#[test]
fn a_missing_marker_is_named() {
    let e = splice("no markers here", "tune", "x").unwrap_err();
    assert!(e.contains("readme-tables:tune"), "{e}");
    let text = "a\n<!-- readme-tables:t -->\nold\n<!-- /readme-tables:t -->\nb";
    assert_eq!(
        splice(text, "t", "new\n").unwrap(),
        "a\n<!-- readme-tables:t -->\nnew\n<!-- /readme-tables:t -->\nb"
    );
}
