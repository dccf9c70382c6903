//! The `exocosim` binary; the commands live in the `exocosim_cli` library so tests can
//! drive them with a mock model loader.

fn main() -> std::process::ExitCode {
    exocosim_cli::main_entry()
}
