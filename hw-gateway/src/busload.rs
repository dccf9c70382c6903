//! Bus-load budget: worst-case frame lengths with bit stuffing, per cycle, against the
//! bitrate — computed before the gateway starts, so an overloaded bus is refused instead
//! of silently missing deadlines.
//!
//! Worst-case length of a classic CAN frame with `n` data bytes (Davis, Burns, Bril,
//! Lukkien 2007, "CAN schedulability analysis: refuted, revisited and revised"):
//! 11-bit ids `8n + 47 + ⌊(34 + 8n − 1)/4⌋` bits, 29-bit ids `8n + 67 + ⌊(54 + 8n − 1)/4⌋`
//! (including the 3-bit interframe space; stuffing can hit 34/54 + 8n bits).

/// Worst-case bits on the wire of one frame.
pub fn worst_case_bits(data_bytes: u8, extended: bool) -> u32 {
    let n = u32::from(data_bytes.min(8));
    if extended {
        8 * n + 67 + (54 + 8 * n - 1) / 4
    } else {
        8 * n + 47 + (34 + 8 * n - 1) / 4
    }
}

/// A group of frames on one bus.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameClass {
    /// What they are, e.g. "RPDO1 (0x201..0x203)".
    pub name: String,
    pub data_bytes: u8,
    pub extended: bool,
    /// Frames per cycle (fractional for every-n-th-SYNC PDOs or slow heartbeats).
    pub per_cycle: f64,
    /// May this class live on another bus (encoder frames may; SYNC and the PDOs of the
    /// drives it synchronises may not).
    pub movable: bool,
}

impl FrameClass {
    pub fn bits_per_cycle(&self) -> f64 {
        self.per_cycle * f64::from(worst_case_bits(self.data_bytes, self.extended))
    }
}

/// The budget of one bus.
#[derive(Debug, Clone, PartialEq)]
pub struct BusBudget {
    pub bus: String,
    pub bitrate: f64,
    pub cycle: f64,
    pub classes: Vec<FrameClass>,
}

impl BusBudget {
    /// Worst-case bits per cycle.
    pub fn bits_per_cycle(&self) -> f64 {
        self.classes.iter().map(FrameClass::bits_per_cycle).sum()
    }

    /// Worst-case load, 0..1+.
    pub fn load(&self) -> f64 {
        self.bits_per_cycle() / (self.bitrate * self.cycle)
    }

    /// A one-line-per-class report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "bus {}: {:.0} bit/s, cycle {:.3} ms, worst-case load {:.1} %\n",
            self.bus,
            self.bitrate,
            self.cycle * 1e3,
            100.0 * self.load()
        );
        for c in &self.classes {
            s.push_str(&format!(
                "  {:<40} {:>6.2} frames/cycle x {:>3} bits = {:>7.1} bits/cycle ({:.1} %)\n",
                c.name,
                c.per_cycle,
                worst_case_bits(c.data_bytes, c.extended),
                c.bits_per_cycle(),
                100.0 * c.bits_per_cycle() / (self.bitrate * self.cycle)
            ));
        }
        s
    }

    /// `Err` with the classes to move to a second bus when the load exceeds `threshold`.
    pub fn check(&self, threshold: f64) -> Result<(), String> {
        if self.load() <= threshold {
            return Ok(());
        }
        let capacity = self.bitrate * self.cycle * threshold;
        let mut movable: Vec<&FrameClass> = self.classes.iter().filter(|c| c.movable).collect();
        movable.sort_by(|a, b| b.bits_per_cycle().total_cmp(&a.bits_per_cycle()));
        let mut left = self.bits_per_cycle();
        let mut moved = Vec::new();
        for c in movable {
            if left <= capacity {
                break;
            }
            left -= c.bits_per_cycle();
            moved.push(c.name.clone());
        }
        let advice = if left <= capacity && !moved.is_empty() {
            format!(
                "move {} to a second bus (leaves {:.1} %)",
                moved.join(", "),
                100.0 * left / (self.bitrate * self.cycle)
            )
        } else {
            "even without movable frames the bus is over budget: lengthen the cycle, raise the bitrate, send TPDO2 on fewer SYNCs or split the drives over two buses".to_string()
        };
        Err(format!(
            "bus {} worst-case load {:.1} % exceeds the {:.0} % budget; {}.\n{}",
            self.bus,
            100.0 * self.load(),
            100.0 * threshold,
            advice,
            self.report()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_lengths() {
        // 8 data bytes, 11-bit id: 64 + 47 + 24 = 135 bits; empty SYNC: 55 bits.
        assert_eq!(worst_case_bits(8, false), 135);
        assert_eq!(worst_case_bits(0, false), 55);
        assert_eq!(worst_case_bits(6, false), 115);
        assert_eq!(worst_case_bits(8, true), 160);
    }

    #[test]
    fn three_drives_and_six_encoders_do_not_fit_one_megabit_bus() {
        let drive = |name: &str, n: u8, per: f64| FrameClass {
            name: name.into(),
            data_bytes: n,
            extended: false,
            per_cycle: per,
            movable: false,
        };
        let mut b = BusBudget {
            bus: "can0".into(),
            bitrate: 1e6,
            cycle: 1e-3,
            classes: vec![
                drive("SYNC", 0, 1.0),
                drive("RPDO1", 6, 3.0),
                drive("TPDO1", 6, 3.0),
                drive("TPDO2", 8, 0.3),
            ],
        };
        b.classes.push(FrameClass {
            name: "AksIM-2 frames".into(),
            data_bytes: 4,
            extended: false,
            per_cycle: 6.0,
            movable: true,
        });
        let e = b.check(0.8).unwrap_err();
        assert!(e.contains("move AksIM-2 frames to a second bus"), "{e}");
        b.classes.pop();
        assert!(b.check(0.8).is_ok(), "{}", b.report());
        assert!((b.load() - (55.0 + 6.0 * 115.0 + 0.3 * 135.0) / 1000.0).abs() < 1e-12);
    }
}
