//! The built-in scenario library, compiled into the binary. Each scenario is a JSON file
//! under `scenarios/builtin/` (data, not code) that gives only what differs from the
//! defaults; `paddysim scenarios show NAME` prints it in full.

use crate::scenario::Scenario;
use crate::validate::{parse, ScenarioError};

/// The built-in scenarios: name and JSON text.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "paper-row-0.3",
        include_str!("../builtin/paper-row-0.3.json"),
    ),
    (
        "paper-row-0.7",
        include_str!("../builtin/paper-row-0.7.json"),
    ),
    (
        "paper-row-1.2",
        include_str!("../builtin/paper-row-1.2.json"),
    ),
    ("go-turn-back", include_str!("../builtin/go-turn-back.json")),
];

/// Names of the built-in scenarios, in library order.
pub fn names() -> impl Iterator<Item = &'static str> {
    BUILTIN.iter().map(|(name, _)| *name)
}

/// A built-in scenario by name; `None` if there is no such scenario.
pub fn get(name: &str) -> Option<Result<Scenario, ScenarioError>> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| parse(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_validates_and_is_named_after_its_file() {
        for (name, _) in BUILTIN {
            let s = get(name).unwrap().unwrap();
            assert_eq!(&s.name, name);
            assert!(!s.description.is_empty());
        }
        assert!(get("no-such-scenario").is_none());
    }

    #[test]
    fn paper_rows_use_the_papers_gains() {
        let slow = get("paper-row-0.3").unwrap().unwrap();
        assert_eq!(
            (slow.controller.guidance.kp, slow.controller.guidance.kd),
            (0.5, 0.5)
        );
        assert_eq!(slow.run.speed_mps, 0.3);
        let fast = get("paper-row-1.2").unwrap().unwrap();
        assert_eq!(
            (fast.controller.guidance.kp, fast.controller.guidance.kd),
            (0.2, 0.2)
        );
        assert_eq!(fast.controller.guidance.ki, 0.0);
    }
}
