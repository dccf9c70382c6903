//! SIGINT/SIGTERM during a run: the first one sets the execution's stop flag, so the run
//! finishes its macro step, closes its result files and exits with 128 + the signal's
//! number; a second one ends the process at once (exit 1), for an FMU that hangs, after
//! removing the FMU unpack directories (an exit that skips `Drop` would leave them behind).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use signal_hook::consts::{SIGINT, SIGTERM};

/// The number of the last signal received (0: none), once the handlers are installed.
static RECEIVED: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// Installs the handlers and returns the flag they set.
pub fn stop_flag() -> std::io::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let which = Arc::clone(RECEIVED.get_or_init(|| Arc::new(AtomicUsize::new(0))));
    // The handlers only set atomics (async-signal-safe); a watcher thread does the rest.
    let count = Arc::new(AtomicUsize::new(0));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))?;
        signal_hook::flag::register_usize(sig, Arc::clone(&which), sig as usize)?;
    }
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("exocosim-signals".into())
        .spawn(move || {
            for _ in signals.forever() {
                if count.fetch_add(1, Ordering::SeqCst) >= 1 {
                    exocosim::import::archive::remove_unpacked_dirs();
                    eprintln!("exocosim: second signal, stopping at once");
                    std::process::exit(1);
                }
            }
        })?;
    Ok(flag)
}

/// The signal that stopped the run, if one did.
pub fn received() -> Option<i32> {
    let n = RECEIVED.get()?.load(Ordering::Relaxed);
    (n != 0).then_some(n as i32)
}
