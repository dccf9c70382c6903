//! `exocosim` binary: all logic lives in the library ([`exocosim::cli`]).

fn main() -> std::process::ExitCode {
    exocosim::cli::main_entry()
}
