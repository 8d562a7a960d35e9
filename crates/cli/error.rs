//! Errors of the command line and their exit status: 2 for bad usage or a bad scene
//! (including a scene too big for the memory budget), 1 for anything else.

use snowscape_scene::SceneError;
use std::path::{Path, PathBuf};

/// Everything that can stop a command.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad usage: a flag value or combination that cannot work.
    #[error("{0}")]
    Usage(String),
    /// A scene that does not parse or validate, or does not fit the machine.
    #[error(transparent)]
    Scene(Box<SceneError>),
    /// An input file that cannot be used.
    #[error("{0}")]
    Input(String),
    /// A file that could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A stage failed.
    #[error("{stage}: {message}")]
    Stage {
        /// The stage.
        stage: &'static str,
        /// What went wrong.
        message: String,
    },
}

impl CliError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) | CliError::Scene(_) | CliError::Input(_) => 2,
            CliError::Write { .. } | CliError::Stage { .. } => 1,
        }
    }

    /// A write error for `path`.
    pub fn write(path: &Path) -> impl FnOnce(std::io::Error) -> CliError + '_ {
        move |source| CliError::Write {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A stage error.
    pub fn stage(stage: &'static str) -> impl FnOnce(String) -> CliError {
        move |message| CliError::Stage { stage, message }
    }
}

impl From<SceneError> for CliError {
    fn from(e: SceneError) -> Self {
        CliError::Scene(Box::new(e))
    }
}
