//! The error a user can fix: bad input or a refused request (exit status 2).

/// Bad input from the user, or a request railsweep refuses before doing any work
/// (exit status 2). The message names what is wrong and how to fix it.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

impl From<crate::params::ParamError> for UsageError {
    fn from(e: crate::params::ParamError) -> Self {
        UsageError(e.to_string())
    }
}
