//! The `sensorless` command-line tool: argument parsing, output and exit codes only. All the work is
//! in the library.

mod cli;

/// mimalloc instead of the system allocator: the analysis makes many small, short-lived vectors
/// (a landscape and push functions per Monte Carlo draw, a belief per search image), and glibc's
/// allocator took about a fifth of a batch run's time in them. Built without transparent huge
/// pages (feature `no_thp`): the kernel zeroed 2 MiB for every large table the plan search touched,
/// about 1 s of system time on the real meshes. The library itself does not choose an allocator; a
/// program using it may.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    cli::run()
}
