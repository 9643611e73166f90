//! Errors of the mission module: bad parameters, unreadable files, unusable data.

use quad_core::ParamError;
use std::fmt;

/// An error of the mission module. The message always names what is wrong (the parameter,
/// the file, the data set) so it can go straight into an FMU log.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum MissionError {
    /// A parameter is out of its range or inconsistent with another one.
    Param(ParamError),
    /// A file could not be read or parsed.
    File {
        /// The path as given.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// A data set (e.g. an endurance record) cannot be used.
    Data {
        /// What is wrong with it.
        message: String,
    },
}

impl MissionError {
    pub(crate) fn param(name: &str, message: impl Into<String>) -> Self {
        MissionError::Param(ParamError::new(name, message))
    }

    pub(crate) fn file(path: &std::path::Path, message: impl Into<String>) -> Self {
        MissionError::File {
            path: path.display().to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn data(message: impl Into<String>) -> Self {
        MissionError::Data {
            message: message.into(),
        }
    }
}

impl fmt::Display for MissionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MissionError::Param(e) => e.fmt(f),
            MissionError::File { path, message } => write!(f, "file `{path}`: {message}"),
            MissionError::Data { message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for MissionError {}
