//! The exit codes and the report of an error.

/// The exit codes, listed after `--help` (and in docs/outputs.md, "Exit codes").
pub(crate) const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  an internal error (a bug: please report it)
  2  bad input: a command-line argument, a scenario file that does not parse or has an
     impossible value, a plant the method does not apply to (the analysis verdict; analyze
     prints it and exits 2), or an output folder refused (another study's records, a lock
     held by another process)
  3  I/O failure: a file or folder that cannot be read or written
  4  a run diverged or stopped early (run, paper: any run; sweep, montecarlo, merge:
     every run, or more than --max-failed-share of them); outputs are still written";

/// What went wrong, as an exit code (see [`EXIT_CODES`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Exit {
    /// 1: nothing below classifies the error.
    Internal = 1,
    /// 2: a scenario, an argument, a verdict or an output folder refused.
    Input = 2,
    /// 3: a file or folder that cannot be read or written.
    Io = 3,
    /// 4: a run diverged or stopped early.
    RunFailed = 4,
}

/// Runs stopped early: the command wrote what they computed and exits with [`Exit::RunFailed`].
#[derive(Debug)]
pub(crate) struct RunsFailed {
    pub(crate) failed: usize,
    pub(crate) total: usize,
    /// "stopped early; their partial trajectories were written", "failed", …
    pub(crate) what: String,
    /// "; the first: <reason>" or "".
    pub(crate) first: String,
}

impl std::fmt::Display for RunsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (n, total, what, first) = (self.failed, self.total, &self.what, &self.first);
        write!(f, "{n} of {total} runs {what}{first}")
    }
}

impl std::error::Error for RunsFailed {}

/// Plants the method does not apply to, by the analysis `deadzone analyze` printed: the
/// command exits with [`Exit::Input`], as a run of such a plant would be refused.
#[derive(Debug)]
pub(crate) struct NotApplicable {
    /// Each plant and its verdict in words.
    pub(crate) verdicts: Vec<(String, String)>,
}

impl std::fmt::Display for NotApplicable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let each: Vec<String> = (self.verdicts.iter())
            .map(|(plant, verdict)| format!("{plant}: {verdict}"))
            .collect();
        write!(f, "the method is not established for {}", each.join("; "))
    }
}

impl std::error::Error for NotApplicable {}

/// The exit code of an error: the first error of its chain (outermost first) that is one of
/// the library's typed errors decides; an error nothing classifies is internal.
pub(crate) fn classify(e: &anyhow::Error) -> Exit {
    use deadzone::output::OutputError;
    use deadzone::scenario::ScenarioError;
    use deadzone::study::{StudyError, UnknownMetric};
    for cause in e.chain() {
        if cause.is::<RunsFailed>() {
            return Exit::RunFailed;
        }
        if cause.is::<NotApplicable>() {
            return Exit::Input;
        }
        if cause.is::<ScenarioError>()
            || cause.is::<UnknownMetric>()
            || cause.is::<deadzone::run::RunError>()
            || cause.is::<deadzone::design::DesignError>()
        {
            return Exit::Input;
        }
        if let Some(o) = cause.downcast_ref::<OutputError>() {
            return match o {
                OutputError::Io { .. } => Exit::Io,
                OutputError::Plot { .. } => Exit::Internal,
            };
        }
        if let Some(s) = cause.downcast_ref::<StudyError>() {
            return match s {
                StudyError::Io { .. } => Exit::Io,
                StudyError::Output(OutputError::Io { .. }) => Exit::Io,
                StudyError::Output(OutputError::Plot { .. }) => Exit::Internal,
                // A definition, a shard argument, or a folder refused.
                _ => Exit::Input,
            };
        }
        if cause.is::<std::io::Error>() {
            return Exit::Io;
        }
    }
    Exit::Internal
}

/// The error and its causes, outermost first, each said once: a cause whose text its
/// wrapper already quotes (`cannot write F: <os error>` over the `<os error>` itself) is
/// left out.
pub(crate) fn message(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let text = cause.to_string();
        // A wrapper may quote its source trimmed (the TOML parser's message ends in a newline).
        if parts
            .last()
            .is_some_and(|prev| prev.contains(text.trim_end()))
        {
            continue;
        }
        parts.push(text);
    }
    parts.join(": ")
}
