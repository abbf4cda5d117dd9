//! `trgail`: the one command-line binary. Parses arguments, sets up logging,
//! runs the chosen subcommand and turns any error into one clear line.

use clap::Parser;
use trgail::{cli, commands};
use std::process::ExitCode;

fn main() -> ExitCode {
    // Like other Unix tools, end quietly when stdout's reader goes away
    // (`trgail ... | head`, `--help | less`): Rust ignores SIGPIPE, which turns
    // a closed pipe into a panic in `println!`.
    set_sigpipe(libc::SIG_DFL);
    // Small MLPs: candle's thread pool costs more than it gives (STACK.md).
    // Set before any candle call; a user's RAYON_NUM_THREADS wins.
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
    let cli = cli::Cli::parse();
    if cli.command.uses_network() {
        // A role's sockets: a peer gone mid-write (a router at shutdown, a TLS link
        // torn down) is an EPIPE for the transport to handle, not a reason to die
        // (CI saw the secure compose router killed by SIGPIPE, exit 141).
        set_sigpipe(libc::SIG_IGN);
    }
    init_tracing(cli.verbose);
    match commands::run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // `{:#}` prints the whole context chain on one line, no backtrace.
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

/// Sets SIGPIPE's disposition. Called only from `main` before any thread exists.
fn set_sigpipe(disposition: libc::sighandler_t) {
    // SAFETY: changing a signal's disposition to SIG_DFL or SIG_IGN, from the
    // main thread before any other thread exists, has no memory-safety
    // preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, disposition);
    }
}

fn init_tracing(verbose: u8) {
    let default = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        // Colour only on a terminal: `docker compose logs` and log files get plain text.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(false)
        .init();
}
