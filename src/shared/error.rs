//! [`KeyError`]: a configuration value that is wrong, with the key that holds it.
//!
//! Validation code names keys through a [`Names`] function, so one check serves a scenario file
//! (`` `dx` ``) and a command line (`` `--dx` ``) without rewriting message text.
use std::fmt;

/// How keys are written in messages: scenario keys, or the command-line flags that set them.
pub type Names<'a> = &'a dyn Fn(&'static str) -> String;

/// Keys as written in a scenario or configuration file: `` `key` ``.
pub fn toml_key(key: &'static str) -> String {
    format!("`{key}`")
}

/// A wrong configuration value: its key and a message (which names keys through [`Names`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyError {
    /// The key whose value is wrong (as in the configuration file).
    pub key: &'static str,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl KeyError {
    pub fn new(key: &'static str, message: impl Into<String>) -> Self {
        Self {
            key,
            message: message.into(),
        }
    }
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for KeyError {}

/// Checks that `v` is a finite positive number; `what` says what the key holds (with its unit).
pub fn positive(name: Names, key: &'static str, v: f64, what: &str) -> Result<(), KeyError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(KeyError::new(
            key,
            format!("{} = {v} must be a positive number ({what})", name(key)),
        ))
    }
}
