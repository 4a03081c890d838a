//! `ameoba`: see `ameoba --help`.

fn main() -> std::process::ExitCode {
    // Output into a closed pipe (`ameoba check scenes | head`) ends the process quietly,
    // as Unix tools do; Rust ignores SIGPIPE, which makes `println!` panic instead. Sockets
    // (a Rerun viewer's connection) are written with MSG_NOSIGNAL and still see an error.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    ameoba::cli::main_with(std::env::args_os())
}
