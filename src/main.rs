//! The `ripples` command line: a thin layer over the library.

mod cli;

fn main() -> std::process::ExitCode {
    // Rust ignores SIGPIPE, so printing to a closed pipe would panic; the
    // default action ends the process quietly, as other command-line tools do.
    #[cfg(unix)]
    // SAFETY: called before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cli::main()
}
