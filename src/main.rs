//! The `ppmlab` binary.
fn main() -> std::process::ExitCode {
    ppmlab::cli::main_with(ppmlab::clustering::Registry::with_builtins())
}
