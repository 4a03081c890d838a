//! `ameoba`: see `ameoba --help`.

fn main() -> std::process::ExitCode {
    ameoba::cli::main_with(std::env::args_os())
}
