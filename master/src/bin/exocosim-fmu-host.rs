//! `exocosim-fmu-host`: serves one FMU instance over stdin/stdout for a master running with
//! `--isolate` (the same as the hidden `exocosim fmu-host` subcommand; see
//! [`exocosim::proxy::host`]). Point `EXOCOSIM_FMU_HOST` at it to use it instead.

fn main() -> std::process::ExitCode {
    exocosim::proxy::host::serve_stdio()
}
