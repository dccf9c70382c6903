//! `exocosim-twin`: the simulated 3-dof bench on a CAN transport (the same entry point
//! the CLI mounts as `exocosim twin`).
//!
//! ```text
//! exocosim-twin [--bus udp:239.74.163.2:43113] [--encoder-bus udp:239.74.163.2:43114]
//!               [--joints 3] [--nodes 1,2,3] [--layout encoders.toml] [--duration S]
//!               [--initial-q Q1,Q2,Q3] [--position-kp KP] [--no-arm]
//!               [--fault AT_S:KIND[:ARGS]]... [--verbose]
//! ```
//! `--initial-q`: the joints' start angles \[rad\] (default mid-range of the stops; motors at
//! ratio·q so the springs start relaxed); `--position-kp`: the drives' position gain [1/s];
//! `--no-arm`: free loads instead of the 3-dof arm (gravity, friction, stops).
//! Fault kinds: `drop:NODE:COUNT`, `delay:NODE:MS`, `heartbeat:NODE`, `following:NODE`,
//! `encoder-error:JOINT:gear|link`, `bus-off`.

use hw_gateway::twin;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match twin::parse_args(&args).and_then(twin::run_twin) {
        Ok(()) => {}
        Err(e) => {
            eprintln!("exocosim-twin: {e}");
            std::process::exit(2);
        }
    }
}
