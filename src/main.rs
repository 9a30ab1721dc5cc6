//! The `shadelab` binary: the lab window, or `shadelab render` on the
//! command line (see `shadelab --help`).
#![forbid(unsafe_code)]

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
