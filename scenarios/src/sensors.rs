//! Sensor parameters of a scenario (placeholder until the sensor models land).

use serde::{Deserialize, Serialize};

/// The sensors of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SensorsSpec {}

impl SensorsSpec {
    /// Check the parameters.
    pub fn validate(&self) -> Result<(), crate::ScenarioError> {
        Ok(())
    }
}
