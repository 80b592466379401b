//! The `sensorless` command-line tool: argument parsing, output and exit codes only. All the work is
//! in the library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
