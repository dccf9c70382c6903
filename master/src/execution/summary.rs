//! What a run measured, and its printed summary.

use std::fmt;
use std::time::Duration;

use crate::algorithm::Algorithm;
use crate::realtime::RealTimeStats;

/// Per-component run statistics.
#[derive(Debug, Clone)]
pub struct ComponentStats {
    pub name: String,
    pub do_step_time: Duration,
    pub steps: u64,
}

#[derive(Debug, Clone)]
pub struct RunSummary {
    pub algorithm: Algorithm,
    pub macro_steps: u64,
    pub step_size: f64,
    pub start_time: f64,
    pub end_time: f64,
    pub wall_time: Duration,
    pub init_time: Duration,
    pub components: Vec<ComponentStats>,
    /// Wall time of the stepping loop not spent in `doStep` (set/get included).
    pub master_time: Duration,
    pub rejected_steps: u64,
    pub output_rows: u64,
    pub realtime: Option<RealTimeStats>,
    /// Set when an FMU asked to terminate early.
    pub terminated_by: Option<String>,
}

impl RunSummary {
    pub fn real_time_factor(&self) -> f64 {
        (self.end_time - self.start_time) / self.wall_time.as_secs_f64().max(1e-12)
    }
}

fn per(total: Duration, count: u64) -> Duration {
    Duration::from_secs_f64(total.as_secs_f64() / count.max(1) as f64)
}

fn fmt_dur(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else if s >= 1e-6 {
        format!("{:.1} µs", s * 1e6)
    } else {
        format!("{} ns", d.as_nanos())
    }
}

impl fmt::Display for RunSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "simulated {} s .. {} s in {} macro steps of {} s ({})",
            self.start_time, self.end_time, self.macro_steps, self.step_size, self.algorithm
        )?;
        writeln!(
            f,
            "wall time {} (initialization {}), real-time factor {:.1}",
            fmt_dur(self.wall_time),
            fmt_dur(self.init_time),
            self.real_time_factor()
        )?;
        let steps = self.macro_steps.max(1);
        for c in &self.components {
            writeln!(
                f,
                "  {:<24} doStep {:>12}  {:>8} steps  {:>10}/step",
                c.name,
                fmt_dur(c.do_step_time),
                c.steps,
                fmt_dur(per(c.do_step_time, c.steps))
            )?;
        }
        writeln!(
            f,
            "  {:<24} {:>19}  {:>8}        {:>10}/macro step",
            "master (exchange, I/O)",
            fmt_dur(self.master_time),
            "",
            fmt_dur(per(self.master_time, steps))
        )?;
        if self.rejected_steps > 0 {
            writeln!(
                f,
                "rejected and retried macro steps: {}",
                self.rejected_steps
            )?;
        }
        if let Some(rt) = &self.realtime {
            writeln!(
                f,
                "real time x{}: lateness p50 {} p99 {} max {}, {} deadline misses (worst overrun {})",
                rt.factor,
                fmt_dur(rt.p50),
                fmt_dur(rt.p99),
                fmt_dur(rt.max),
                rt.deadline_misses,
                fmt_dur(rt.worst_overrun)
            )?;
        }
        if let Some(c) = &self.terminated_by {
            writeln!(f, "terminated early at t = {} by {c}", self.end_time)?;
        }
        write!(f, "{} output rows", self.output_rows)
    }
}
