//! Real-time pacing of macro steps against a monotonic clock.
//!
//! The deadline of the macro step ending at simulation time `t` is
//! `wall_start + (t − t_start) / factor`. After computing a step the master sleeps until
//! [`SPIN_MARGIN`] before the deadline (the OS wakes threads late by tens of µs) and then
//! spins on the clock, so the step boundary lands within a few µs of the deadline. A step
//! whose computation ends after its deadline is a miss; the master does not try to catch
//! up by skipping steps (that would change the numerical result), it just runs late.

use std::time::{Duration, Instant};

/// How long before a deadline the pacer stops sleeping and starts spinning.
pub const SPIN_MARGIN: Duration = Duration::from_micros(80);

pub struct Pacer {
    factor: f64,
    start_wall: Instant,
    start_time: f64,
    /// Lateness of each step boundary after pacing (ns; 0 when exactly on time).
    lateness_ns: Vec<u64>,
    misses: u64,
    worst_overrun: Duration,
    waited: Duration,
}

/// Lateness statistics of a paced run.
#[derive(Debug, Clone, Default)]
pub struct RealTimeStats {
    pub factor: f64,
    pub steps: u64,
    pub p50: Duration,
    pub p99: Duration,
    pub max: Duration,
    /// Steps whose computation ended after their deadline.
    pub deadline_misses: u64,
    pub worst_overrun: Duration,
}

impl Pacer {
    /// `factor` = simulated seconds per wall-clock second (1.0 = real time).
    ///
    /// On Linux this also lowers the main thread's timer slack to 1 µs (the per-process
    /// `/proc/self/timerslack_ns` is the main thread's; the CLI paces there): the default
    /// 50 µs lets `sleep` wake up to 50 µs late, which eats most of [`SPIN_MARGIN`].
    pub fn new(factor: f64, start_time: f64) -> Pacer {
        #[cfg(target_os = "linux")]
        {
            // Best effort: without it pacing still works, just with more lateness.
            let _ = std::fs::write("/proc/self/timerslack_ns", "1000");
        }
        Pacer {
            factor,
            start_wall: Instant::now(),
            start_time,
            lateness_ns: Vec::new(),
            misses: 0,
            worst_overrun: Duration::ZERO,
            waited: Duration::ZERO,
        }
    }

    /// Restarts the clock (after initialization, which is not paced).
    pub fn restart(&mut self) {
        self.start_wall = Instant::now();
    }

    pub fn deadline(&self, sim_time: f64) -> Instant {
        let secs = ((sim_time - self.start_time) / self.factor).max(0.0);
        self.start_wall + Duration::from_secs_f64(secs)
    }

    /// Waits for the deadline of the step ending at `sim_time`.
    pub fn wait_until(&mut self, sim_time: f64) {
        let deadline = self.deadline(sim_time);
        let now = Instant::now();
        if now > deadline {
            self.misses += 1;
            self.worst_overrun = self.worst_overrun.max(now - deadline);
            self.lateness_ns.push((now - deadline).as_nanos() as u64);
            return;
        }
        let begin = now;
        if deadline - now > SPIN_MARGIN {
            std::thread::sleep(deadline - now - SPIN_MARGIN);
        }
        let mut now = Instant::now();
        while now < deadline {
            std::hint::spin_loop();
            now = Instant::now();
        }
        self.lateness_ns.push((now - deadline).as_nanos() as u64);
        self.waited += now - begin;
    }

    /// Total time spent waiting for deadlines (not master work).
    pub fn waited(&self) -> Duration {
        self.waited
    }

    pub fn stats(&self) -> RealTimeStats {
        let mut v = self.lateness_ns.clone();
        v.sort_unstable();
        let pick = |q: f64| -> Duration {
            if v.is_empty() {
                return Duration::ZERO;
            }
            let i = ((v.len() - 1) as f64 * q).round() as usize;
            Duration::from_nanos(v[i])
        };
        RealTimeStats {
            factor: self.factor,
            steps: v.len() as u64,
            p50: pick(0.5),
            p99: pick(0.99),
            max: pick(1.0),
            deadline_misses: self.misses,
            worst_overrun: self.worst_overrun,
        }
    }
}
