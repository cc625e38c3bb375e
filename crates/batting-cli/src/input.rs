//! Reading scenarios by name or path.

use batting::scenario::{Scenario, BUILTINS};
use batting::BattingError;
use std::path::Path;

/// A built-in scenario by name, or a `.toml` / `.json` file by path.
pub fn load_scenario(name_or_path: &str) -> Result<Scenario, BattingError> {
    if BUILTINS.iter().any(|b| b.name == name_or_path) {
        return Scenario::builtin(name_or_path);
    }
    let path = Path::new(name_or_path);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !path.exists() {
        if ext.is_none() {
            return Scenario::builtin(name_or_path); // reports the unknown name
        }
        return Err(BattingError::Parse(format!("{name_or_path}: no such file")));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| BattingError::Parse(format!("{name_or_path}: {e}")))?;
    let parsed = match ext.as_deref() {
        Some("toml") => Scenario::from_toml(&text),
        Some("json") => Scenario::from_json(&text),
        _ => {
            return Err(BattingError::Parse(format!(
                "{name_or_path}: a scenario file must end in .toml or .json"
            )))
        }
    };
    parsed.map_err(|e| match e {
        BattingError::Parse(m) => BattingError::Parse(format!("{name_or_path}: {m}")),
        other => other,
    })
}
