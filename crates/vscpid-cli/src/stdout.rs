//! Writing to standard output without panicking.
//!
//! `print!` panics when stdout fails (a closed pipe: `vscpid scenario x | head -1`; a full
//! device: `> /dev/full`), and Rust ignores errors of the final flush at exit. The commands
//! write through [`write`](fn@write) instead, which flushes and returns the error: a closed pipe is
//! [`StdoutClosed`], which `main` turns into a quiet successful exit (the reader chose to stop
//! reading); any other failure is an error naming standard output (non-zero exit). For
//! `print!`s that remain, [`install_panic_hook`] maps the standard library's "failed printing
//! to stdout" panic to the same two outcomes instead of a backtrace and exit code 101.

use std::fmt;
use std::io::{self, Write};

/// Standard output was closed by its reader (`EPIPE`).
#[derive(Debug)]
pub struct StdoutClosed;

impl fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("standard output was closed by its reader")
    }
}

impl std::error::Error for StdoutClosed {}

/// The error for a failed write to stdout.
fn failure(e: io::Error) -> anyhow::Error {
    if e.kind() == io::ErrorKind::BrokenPipe {
        anyhow::Error::new(StdoutClosed)
    } else {
        anyhow::Error::new(e).context("cannot write to standard output")
    }
}

/// Writes `text` to stdout and flushes it.
pub fn write(text: &str) -> anyhow::Result<()> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes()).map_err(failure)?;
    out.flush().map_err(failure)
}

/// Writes `text` to stdout, then finishes the output folder `folder` (marks it complete), so
/// that a folder is complete only when the command exits 0: a failed write leaves it
/// `complete = false` (the folder is dropped unfinished) and is the command's error; a closed
/// pipe, after which the command exits 0, still finishes it.
pub fn write_then_finish(text: &str, folder: vscpid_output::OutputDir) -> anyhow::Result<()> {
    match write(text) {
        Err(e) if !is_closed(&e) => Err(e),
        printed => {
            folder.finish()?;
            printed
        }
    }
}

/// Whether `err` (or one of its causes) is [`StdoutClosed`].
pub fn is_closed(err: &anyhow::Error) -> bool {
    err.chain().any(|c| c.is::<StdoutClosed>())
}

/// Makes a panic of a remaining `print!`/`eprint!` on a failed stdout/stderr exit without a
/// backtrace: quietly with status 0 for a closed pipe, with a one-line error and status 1
/// otherwise. Other panics keep the default hook.
pub fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if let Some(stream) = ["stdout", "stderr"]
            .into_iter()
            .find(|s| msg.starts_with(&format!("failed printing to {s}")))
        {
            if msg.contains("Broken pipe") {
                std::process::exit(0);
            }
            if stream == "stdout" {
                let _ = writeln!(
                    io::stderr(),
                    "error: cannot write to standard output: {msg}"
                );
            }
            std::process::exit(1);
        }
        default(info);
    }));
}
