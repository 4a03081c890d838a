//! Error types. Library code returns these; the binary prints them once and maps them
//! to exit codes (2 for bad input, 3 for a simulation that failed, 1 for a failed
//! expectation, which is not an error but a result).

use std::path::PathBuf;

/// Bad input: a scene, robot file, command-line value or output path that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A file that cannot be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A TOML syntax, type or unknown-key error, at a line and column.
    #[error("{}:{line}:{col}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 if unknown).
        line: usize,
        /// 1-based column (0 if unknown).
        col: usize,
        /// The parser's message, naming the key.
        message: String,
    },
    /// A field whose value is out of range or inconsistent with others.
    #[error("{location}: field `{field}`: {message}")]
    Field {
        /// `file:line:col`, or `file (--set ...)`.
        location: String,
        /// Dotted path of the field, e.g. `control.beta`.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A bad command-line flag or value.
    #[error("{flag}: {message}")]
    Cli {
        /// The flag, e.g. `--set`.
        flag: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

/// A simulation that cannot go on: non-finite or runaway state.
#[derive(Debug, thiserror::Error)]
#[error("simulation diverged at step {step} (t = {time_s:.4} s): {body} {quantity} = {value}; {hint}")]
pub struct SimError {
    /// The step at which the fault was detected.
    pub step: u64,
    /// Simulated time of that step (s).
    pub time_s: f64,
    /// Which body (`module1`, `module2`, `link`).
    pub body: &'static str,
    /// Which quantity (`speed_m_s`, `yaw_rate_rad_s`, `position`, ...).
    pub quantity: &'static str,
    /// Its value.
    pub value: f64,
    /// What to try.
    pub hint: &'static str,
}

/// Any error of a command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The simulation failed (exit code 3).
    #[error(transparent)]
    Sim(#[from] SimError),
}

impl Error {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => 2,
            Error::Sim(_) => 3,
        }
    }
}
