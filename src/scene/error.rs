use std::fmt;

/// A scene (or `--set`) that cannot be run, with where and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    /// The file, or the `--set` argument, the problem is in.
    pub origin: String,
    /// 1-based line and column, when known.
    pub at: Option<(usize, usize)>,
    /// Names the field and the allowed values.
    pub message: String,
}

impl SceneError {
    pub fn new(origin: impl Into<String>, at: Option<(usize, usize)>, message: impl Into<String>) -> Self {
        SceneError { origin: origin.into(), at, message: message.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.origin, self.message),
            None => write!(f, "{}: {}", self.origin, self.message),
        }
    }
}

impl std::error::Error for SceneError {}
