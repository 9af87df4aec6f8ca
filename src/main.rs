//! The `railsweep` binary: a thin shell around [`railsweep::cli::run`].

use clap::Parser;
use railsweep::cli::{run, Cli, UsageError};
use railsweep::params::ParamError;
use std::process::ExitCode;

fn main() -> ExitCode {
    // `railsweep linear --json | head`: end quietly when the reader goes away instead of
    // panicking on a broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => e.exit(), // clap: usage errors exit 2, --help/--version exit 0
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            if let Some(u) = e.downcast_ref::<UsageError>() {
                eprintln!("error: {u}");
                ExitCode::from(2)
            } else if let Some(p) = e.downcast_ref::<ParamError>() {
                eprintln!("error: {p}");
                ExitCode::from(2)
            } else {
                eprintln!("error: {e:#}");
                ExitCode::from(1)
            }
        }
    }
}
