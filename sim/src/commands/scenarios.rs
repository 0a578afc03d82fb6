//! `paddysim scenarios`: the built-in library, listed or printed in full; a scenario file
//! checked without running it.

use anyhow::{Context, Result};

/// The widest line of the list, in characters: a terminal's width with a margin.
pub const LIST_WIDTH_CHARS: usize = 100;

/// The column the one-line descriptions start at.
const NAME_WIDTH_CHARS: usize = 16;

/// List the built-ins, each with one short line of its description (the full text is in
/// `paddysim scenarios show NAME`).
pub fn list() -> Result<()> {
    for name in scenarios::builtin::names() {
        let s = super::scenario_input::load_scenario(name)?;
        let room = LIST_WIDTH_CHARS - NAME_WIDTH_CHARS - 1;
        println!(
            "{name:NAME_WIDTH_CHARS$} {}",
            one_line(&s.description, room)
        );
    }
    // On stderr: stdout stays the list itself, a name a line, for scripts to read.
    eprintln!("The full description and every field: paddysim scenarios show NAME");
    Ok(())
}

/// The first sentence of `text` without its parenthesised asides, cut at a word to at most
/// `width_chars` characters (with "…" where it was cut): the line a list can hold.
pub fn one_line(text: &str, width_chars: usize) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut plain = String::new();
    let mut depth = 0usize;
    for (i, &c) in chars.iter().enumerate() {
        // A sentence ends at a full stop before a capital or the end ("Fig. 6" goes on).
        let ends = c == '.'
            && match chars.get(i + 1) {
                None => true,
                Some(n) => n.is_whitespace() && chars.get(i + 2).is_none_or(|n| n.is_uppercase()),
            };
        match c {
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            _ if depth > 0 => {}
            _ if ends => break,
            _ => plain.push(c),
        }
    }
    // "gains (Kp = 0.5) and" loses its aside and one of the two spaces around it.
    let plain = plain.split_whitespace().collect::<Vec<_>>().join(" ");
    let plain = plain.replace(" ,", ",").replace(" :", ":");
    if plain.chars().count() <= width_chars {
        return plain;
    }
    let mut cut = String::new();
    for word in plain.split(' ') {
        if cut.chars().count() + word.chars().count() + 2 > width_chars {
            break;
        }
        if !cut.is_empty() {
            cut.push(' ');
        }
        cut.push_str(word);
    }
    format!("{}…", cut.trim_end_matches([',', ';', ':']))
}

/// Print one built-in in full, as JSON to copy and edit.
pub fn show(name: &str) -> Result<()> {
    let s = scenarios::builtin::get(name)
        .with_context(|| {
            let names: Vec<&str> = scenarios::builtin::names().collect();
            format!(
                "no built-in scenario {name:?} (built-ins: {})",
                names.join(", ")
            )
        })?
        .with_context(|| format!("built-in scenario {name}"))?;
    println!("{}", serde_json::to_string_pretty(&s)?);
    Ok(())
}

/// Check a scenario file (or a built-in) without running it: the file read with its
/// field paths, then every range and cross-check of `scenarios::validate`.
pub fn validate(name_or_path: &str) -> Result<()> {
    let s = super::scenario_input::load_scenario(name_or_path)?;
    println!("{name_or_path}: valid ({}: {})", s.name, s.description);
    Ok(())
}
