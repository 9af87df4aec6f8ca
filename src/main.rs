//! The `railsweep` binary: a thin shell around [`railsweep::cli::run`].
//!
//! Exit status: 0 success; 1 a run failed (a back end error, an I/O error); 2 bad input
//! or a refused request (nothing was done); 130 interrupted by Ctrl-C or SIGTERM (the
//! finished batches are kept, `run --resume` continues).

use clap::Parser;
use railsweep::cli::{run, Cli};
use railsweep::error::UsageError;
use railsweep::params::ParamError;
use railsweep::stability::LinearError;
use std::process::ExitCode;

/// Silences libwayland-client's "XDG_RUNTIME_DIR is invalid or not set" lines. Mesa's
/// Vulkan drivers load it to offer Wayland surfaces, and it looks for a compositor when
/// wgpu enumerates adapters; railsweep is headless and never uses a display. Without a
/// runtime folder there is no compositor to find, so pointing `WAYLAND_DISPLAY` at an
/// absolute path that cannot exist makes that search fail quietly. Called first thing
/// in `main`, before any thread exists; a real Wayland session is left alone.
fn headless_environment() {
    let runtime_ok = std::env::var_os("XDG_RUNTIME_DIR")
        .map(std::path::PathBuf::from)
        .is_some_and(|p| p.is_dir());
    let wayland_set = std::env::var_os("WAYLAND_DISPLAY").is_some()
        || std::env::var_os("WAYLAND_SOCKET").is_some();
    if !runtime_ok && !wayland_set {
        std::env::set_var("WAYLAND_DISPLAY", "/nonexistent/railsweep-is-headless");
    }
}

fn main() -> ExitCode {
    headless_environment();
    // `railsweep linear --json | head`: end quietly when the reader goes away instead of
    // panicking on a broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    railsweep::interrupt::install();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => e.exit(), // clap: usage errors exit 2, --help/--version exit 0
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            let usage = e.downcast_ref::<UsageError>().is_some()
                || e.downcast_ref::<ParamError>().is_some()
                || matches!(e.downcast_ref::<LinearError>(), Some(LinearError::Param(_)));
            if usage {
                eprintln!("error: {e}");
                ExitCode::from(2)
            } else {
                eprintln!("error: {e:#}");
                ExitCode::from(1)
            }
        }
    }
}
