//! Errors of the command line and their exit status: 2 for bad usage, a bad scene (including
//! a scene too big for the memory budget) or an input file that cannot be used, 1 for anything
//! else. Every error keeps its cause ([`std::error::Error::source`]); `main` prints the chain.

use snowscape_core::Stage;
use snowscape_scene::SceneError;
use std::path::{Path, PathBuf};

/// A library error carried as the cause of a [`CliError`].
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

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
    #[error("{message}")]
    Input {
        /// What is wrong, naming the file.
        message: String,
        /// The reader's error, if one.
        #[source]
        source: Option<Cause>,
    },
    /// A file that could not be written.
    #[error("cannot write {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A stage failed.
    #[error("the {stage} stage failed")]
    Stage {
        /// The stage.
        stage: Stage,
        /// What went wrong.
        source: Cause,
    },
    /// `--strict` and warnings (already printed).
    #[error("--strict: {0} warning(s), printed above, stop the run")]
    Strict(usize),
    /// SIGINT or SIGTERM stopped the run at a safe point (exit status 130 or 143).
    #[error("stopped by {}: {what}", signal.name())]
    Interrupted {
        /// The signal.
        signal: crate::interrupt::Signal,
        /// What is complete and how to go on.
        what: String,
    },
    /// The noise texture could not be made (`snowscape noise`).
    #[error("the noise texture could not be made")]
    Texture(#[from] snowscape_texture::TextureError),
}

impl CliError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_)
            | CliError::Scene(_)
            | CliError::Input { .. }
            | CliError::Strict(_) => 2,
            CliError::Write { .. } | CliError::Stage { .. } | CliError::Texture(_) => 1,
            CliError::Interrupted { signal, .. } => signal.exit_code(),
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
    pub fn stage<E>(stage: Stage) -> impl FnOnce(E) -> CliError
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        move |e| CliError::Stage {
            stage,
            source: Box::new(e),
        }
    }

    /// An input file `file` that cannot be read: its reader's error is the cause.
    pub fn unreadable<E>(file: &Path) -> impl FnOnce(E) -> CliError + '_
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        move |e| CliError::Input {
            message: format!("cannot use {}", file.display()),
            source: Some(Box::new(e)),
        }
    }

    /// An input file that can be read but not used, with what was expected.
    pub fn input(message: String) -> CliError {
        CliError::Input {
            message,
            source: None,
        }
    }
}

impl From<SceneError> for CliError {
    fn from(e: SceneError) -> Self {
        CliError::Scene(Box::new(e))
    }
}
