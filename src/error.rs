//! Error types. Library code returns these; the binary prints them once and maps them
//! to exit codes (2 for bad input, 3 for a simulation that failed, 130 for an interrupted
//! command, 1 for a failed expectation, which is not an error but a result).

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

/// Why a run stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultKind {
    /// A guard in the step: non-finite or runaway state, joints coming apart, a wall
    /// penetrated too deeply.
    Guard,
    /// SIGINT or SIGTERM: the run stopped at a step boundary.
    Interrupted,
    /// A wall-time limit (`ameoba check --timeout-s`) passed: the run stopped at a step
    /// boundary (`value` is the limit in seconds).
    TimedOut,
}

/// A simulation that cannot go on (a guard tripped) or was interrupted.
#[derive(Clone, Debug)]
pub struct SimError {
    /// What stopped it.
    pub kind: FaultKind,
    /// The step at which the fault was detected (steps completed).
    pub step: u64,
    /// Simulated time of that step (s).
    pub time_s: f64,
    /// Which body (`module1`, `module2`, `link`, or `joint1`, `joint2`); empty when interrupted.
    pub body: &'static str,
    /// Which quantity (`speed_m_s`, `yaw_rate_rad_s`, `separation_m`, ...), or the signal.
    pub quantity: &'static str,
    /// Its value.
    pub value: f64,
    /// The bound it passed.
    pub bound: f64,
    /// What to try.
    pub hint: &'static str,
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kind {
            FaultKind::Guard => write!(
                f,
                "simulation stopped at step {} (t = {:.4} s): {} {} = {} is beyond its bound {}; {}",
                self.step, self.time_s, self.body, self.quantity, self.value, self.bound, self.hint
            ),
            FaultKind::Interrupted => write!(
                f,
                "interrupted by {} at step {} (t = {:.4} s)",
                self.quantity, self.step, self.time_s
            ),
            FaultKind::TimedOut => write!(
                f,
                "stopped at step {} (t = {:.4} s of simulated time): its wall time passed the {} s limit (--timeout-s)",
                self.step, self.time_s, self.value
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// Any error of a command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The simulation failed (exit code 3) or was interrupted (exit code 130).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A command other than a single run was interrupted (exit code 130); what it says
    /// was kept.
    #[error("interrupted: {0}")]
    Interrupted(String),
}

impl Error {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => 2,
            Error::Sim(e) if e.kind == FaultKind::Interrupted => 130,
            Error::Sim(_) => 3,
            Error::Interrupted(_) => 130,
        }
    }
}
