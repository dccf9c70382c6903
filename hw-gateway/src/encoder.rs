//! AksIM-2 encoder frames, decoded by a table-driven layout.
//!
//! The lab's AksIM-to-CAN board is custom, so the frame layout is data: a TOML file with
//! one `[[encoder]]` table per encoder (see `hw-gateway/encoders.toml`, which is the
//! built-in [`EncoderLayout::default_3dof`]). Per encoder: CAN ID, DLC, position field
//! (first byte, byte count, byte order, right shift, resolution 18/20 bit), error and
//! warning bits (byte, bit, polarity — AksIM-2 status bits are active low on SPI/BiSS),
//! zero offset, direction (−1 for a specularly mounted encoder) and wrap handling
//! (`pi`: wrapped to [−π, π) as the thesis's wrap operation; `continuous`: unwrapped
//! across frames for encoders that cross ±π).

use crate::frame::Frame;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Which side of the spring an encoder reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Upstream of the spring (harmonic drive output).
    Gear,
    /// Downstream of the spring (the link).
    Link,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wrap {
    Pi,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ByteOrder {
    Little,
    Big,
}

/// A status bit: byte, bit index (0 = LSB) and polarity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct StatusBit {
    pub byte: usize,
    pub bit: u8,
    /// `true`: the condition is signalled by a 0.
    pub active_low: bool,
}

/// Layout of one encoder's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderFrameLayout {
    /// 1-based joint number.
    pub joint: usize,
    pub side: Side,
    pub can_id: u32,
    #[serde(default)]
    pub extended: bool,
    pub dlc: u8,
    pub position_byte: usize,
    pub position_bytes: usize,
    pub byte_order: ByteOrder,
    #[serde(default)]
    pub position_shift: u32,
    /// Resolution: 18 or 20 bits per revolution.
    pub bits: u32,
    pub error: Option<StatusBit>,
    pub warning: Option<StatusBit>,
    #[serde(default)]
    pub offset_ticks: i64,
    /// +1, or −1 for a specular mounting.
    pub direction: i8,
    pub wrap: Wrap,
}

/// A decoded encoder sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderSample {
    pub ticks: u32,
    /// Angle after offset, direction and wrap \[rad\].
    pub angle: f64,
    pub error: bool,
    pub warning: bool,
}

/// All encoder frames on a bus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderLayout {
    pub encoder: Vec<EncoderFrameLayout>,
}

/// A layout that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("encoder layout: {0}")]
pub struct LayoutError(pub String);

fn bit_set(data: &[u8; 8], s: &StatusBit) -> bool {
    let raw = data[s.byte] >> s.bit & 1 == 1;
    raw != s.active_low
}

impl EncoderFrameLayout {
    fn check(&self) -> Result<(), String> {
        let who = format!("encoder joint {} {:?}", self.joint, self.side);
        if self.bits != 18 && self.bits != 20 {
            return Err(format!(
                "{who}: bits = {} (AksIM-2 has 18 or 20)",
                self.bits
            ));
        }
        if self.dlc > 8 || self.position_bytes == 0 || self.position_bytes > 4 {
            return Err(format!("{who}: dlc must be <= 8 and position_bytes 1..4"));
        }
        if self.position_byte + self.position_bytes > usize::from(self.dlc) {
            return Err(format!(
                "{who}: position field runs past the DLC {}",
                self.dlc
            ));
        }
        if 8 * self.position_bytes as u32 - self.position_shift.min(32) < self.bits {
            return Err(format!(
                "{who}: position field too narrow for {} bits",
                self.bits
            ));
        }
        for s in [self.error, self.warning].into_iter().flatten() {
            if s.byte >= usize::from(self.dlc) || s.bit > 7 {
                return Err(format!("{who}: status bit {s:?} outside the frame"));
            }
        }
        if self.direction != 1 && self.direction != -1 {
            return Err(format!("{who}: direction must be 1 or -1"));
        }
        if self.joint == 0 {
            return Err(format!("{who}: joints are numbered from 1"));
        }
        Ok(())
    }

    pub fn counts(&self) -> u32 {
        1 << self.bits
    }

    fn matches(&self, f: &Frame) -> bool {
        f.id == self.can_id && f.extended == self.extended && !f.remote
    }

    /// Decode `f` (None when it is not this encoder's frame or its DLC differs).
    pub fn decode(&self, f: &Frame, previous: Option<f64>) -> Option<EncoderSample> {
        if !self.matches(f) || f.len != self.dlc {
            return None;
        }
        let field = &f.data[self.position_byte..self.position_byte + self.position_bytes];
        let raw = match self.byte_order {
            ByteOrder::Little => field
                .iter()
                .rev()
                .fold(0u64, |a, &b| (a << 8) | u64::from(b)),
            ByteOrder::Big => field.iter().fold(0u64, |a, &b| (a << 8) | u64::from(b)),
        };
        let ticks = ((raw >> self.position_shift) & u64::from(self.counts() - 1)) as u32;
        let rel = (i64::from(ticks) - self.offset_ticks).rem_euclid(i64::from(self.counts()));
        let mut angle = f64::from(self.direction) * rel as f64 * TAU / f64::from(self.counts());
        angle = (angle + PI).rem_euclid(TAU) - PI;
        if self.wrap == Wrap::Continuous
            && let Some(p) = previous
        {
            angle = p + ((angle - p + PI).rem_euclid(TAU) - PI);
        }
        Some(EncoderSample {
            ticks,
            angle,
            error: self.error.is_some_and(|s| bit_set(&f.data, &s)),
            warning: self.warning.is_some_and(|s| bit_set(&f.data, &s)),
        })
    }

    /// The frame an encoder board sends for `angle` (the inverse of [`Self::decode`]).
    pub fn encode(&self, angle: f64, error: bool, warning: bool) -> Frame {
        let n = f64::from(self.counts());
        let t = (f64::from(self.direction) * angle / TAU * n).round() as i64 + self.offset_ticks;
        let ticks = t.rem_euclid(n as i64) as u64;
        let raw = ticks << self.position_shift;
        let mut data = [0u8; 8];
        for i in 0..self.position_bytes {
            let b = (raw >> (8 * i)) as u8;
            let at = match self.byte_order {
                ByteOrder::Little => self.position_byte + i,
                ByteOrder::Big => self.position_byte + self.position_bytes - 1 - i,
            };
            data[at] = b;
        }
        for (s, on) in [(self.error, error), (self.warning, warning)] {
            if let Some(s) = s {
                if on != s.active_low {
                    data[s.byte] |= 1 << s.bit;
                } else {
                    data[s.byte] &= !(1 << s.bit);
                }
            }
        }
        let mut f = if self.extended {
            Frame::new_extended(self.can_id, &data[..usize::from(self.dlc)])
        } else {
            Frame::new(self.can_id, &data[..usize::from(self.dlc)])
        }
        .unwrap_or_else(|_| Frame::std(0x7FF, &[]));
        f.len = self.dlc;
        f
    }
}

impl EncoderLayout {
    /// The documented default (`hw-gateway/encoders.toml`): the 3-dof bench's EC45 SEAs,
    /// 20-bit encoders, the link-side one mounted specularly. Joint j (1..=3): gear-side
    /// frame 0x110 + 2(j−1), link-side 0x111 + 2(j−1); DLC 4; bytes 0..2 the position
    /// (little endian, right-aligned); byte 3 bit 0 = error, bit 1 = warning, both
    /// active low (1 = OK), as AksIM-2 status bits are.
    pub fn default_3dof() -> Self {
        Self::default_for(3)
    }

    /// The default layout for `joints` joints.
    pub fn default_for(joints: usize) -> Self {
        let mut encoder = Vec::new();
        for j in 1..=joints {
            for (k, side) in [(0, Side::Gear), (1, Side::Link)] {
                encoder.push(EncoderFrameLayout {
                    joint: j,
                    side,
                    can_id: 0x110 + 2 * (j as u32 - 1) + k,
                    extended: false,
                    dlc: 4,
                    position_byte: 0,
                    position_bytes: 3,
                    byte_order: ByteOrder::Little,
                    position_shift: 0,
                    bits: 20,
                    error: Some(StatusBit {
                        byte: 3,
                        bit: 0,
                        active_low: true,
                    }),
                    warning: Some(StatusBit {
                        byte: 3,
                        bit: 1,
                        active_low: true,
                    }),
                    offset_ticks: 0,
                    direction: if side == Side::Link { -1 } else { 1 },
                    wrap: Wrap::Pi,
                });
            }
        }
        EncoderLayout { encoder }
    }

    /// Parse a TOML layout and check it.
    pub fn from_toml(text: &str) -> Result<Self, LayoutError> {
        let l: EncoderLayout = toml::from_str(text).map_err(|e| LayoutError(e.to_string()))?;
        l.validate()?;
        Ok(l)
    }

    /// Load from a file.
    pub fn load(path: &std::path::Path) -> Result<Self, LayoutError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| LayoutError(format!("cannot read {}: {e}", path.display())))?;
        Self::from_toml(&text).map_err(|e| LayoutError(format!("{}: {}", path.display(), e.0)))
    }

    pub fn validate(&self) -> Result<(), LayoutError> {
        for (i, e) in self.encoder.iter().enumerate() {
            e.check().map_err(LayoutError)?;
            for other in &self.encoder[..i] {
                if other.can_id == e.can_id && other.extended == e.extended {
                    return Err(LayoutError(format!("CAN id 0x{:X} used twice", e.can_id)));
                }
                if other.joint == e.joint && other.side == e.side {
                    return Err(LayoutError(format!(
                        "joint {} has two {:?} encoders",
                        e.joint, e.side
                    )));
                }
            }
        }
        Ok(())
    }

    /// The index of the encoder whose frame `f` is.
    pub fn find(&self, f: &Frame) -> Option<usize> {
        self.encoder.iter().position(|e| e.matches(f))
    }

    /// The encoder of `joint` (1-based) on `side`.
    pub fn of(&self, joint: usize, side: Side) -> Option<usize> {
        self.encoder
            .iter()
            .position(|e| e.joint == joint && e.side == side)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_built_default_frames() {
        let l = EncoderLayout::default_3dof();
        let gear = &l.encoder[l.of(1, Side::Gear).unwrap()];
        // 90° at 20 bit = 262144 ticks = 0x040000; status 0x03 = no error, no warning.
        let f = Frame::new(0x110, &[0x00, 0x00, 0x04, 0x03]).unwrap();
        let s = gear.decode(&f, None).unwrap();
        assert_eq!(s.ticks, 262_144);
        assert!((s.angle - PI / 2.0).abs() < 1e-12);
        assert!(!s.error && !s.warning);
        // Status 0x02: error bit low = error.
        let f = Frame::new(0x110, &[0x00, 0x00, 0x04, 0x02]).unwrap();
        assert!(gear.decode(&f, None).unwrap().error);
        // Specular link encoder: 270° raw reads as +90°.
        let link = &l.encoder[l.of(1, Side::Link).unwrap()];
        let f = Frame::new(0x111, &[0x00, 0x00, 0x0C, 0x03]).unwrap();
        assert!((link.decode(&f, None).unwrap().angle - PI / 2.0).abs() < 1e-12);
        // Wrong DLC or id: not decoded.
        assert!(
            gear.decode(&Frame::new(0x110, &[0, 0, 4]).unwrap(), None)
                .is_none()
        );
        assert!(
            gear.decode(&Frame::new(0x111, &[0, 0, 4, 3]).unwrap(), None)
                .is_none()
        );
    }

    #[test]
    fn big_endian_18_bit_left_aligned_and_continuous_wrap() {
        let e = EncoderFrameLayout {
            joint: 1,
            side: Side::Gear,
            can_id: 0x300,
            extended: false,
            dlc: 4,
            position_byte: 1,
            position_bytes: 3,
            byte_order: ByteOrder::Big,
            position_shift: 6, // 18 bits left-aligned in 24
            bits: 18,
            error: Some(StatusBit {
                byte: 0,
                bit: 7,
                active_low: false,
            }),
            warning: None,
            offset_ticks: 0,
            direction: 1,
            wrap: Wrap::Continuous,
        };
        // 180° - 1 tick = 131071 = 0x1FFFF; << 6 = 0x7FFFC0.
        let f = Frame::new(0x300, &[0x80, 0x7F, 0xFF, 0xC0]).unwrap();
        let s = e.decode(&f, None).unwrap();
        assert_eq!(s.ticks, 0x1FFFF);
        assert!(s.error);
        // Continuing across +π: previous 3.1 rad, now 180° + 1 tick -> just above π.
        let f2 = e.encode(PI + 1e-4, false, false);
        let s2 = e.decode(&f2, Some(s.angle)).unwrap();
        assert!(s2.angle > PI && s2.angle < PI + 1e-3, "{}", s2.angle);
        // Round trip of encode/decode at the resolution.
        for a in [-3.0, -0.5, 0.0, 0.7, 3.1] {
            let d = e.decode(&e.encode(a, false, true), None).unwrap();
            assert!((d.angle - a).abs() <= TAU / f64::from(1u32 << 18));
            assert!(!d.error);
        }
    }

    #[test]
    fn layout_file_round_trips_and_errors_name_the_problem() {
        let l = EncoderLayout::default_3dof();
        let text = l.to_toml();
        assert_eq!(EncoderLayout::from_toml(&text).unwrap(), l);
        let shipped = include_str!("../encoders.toml");
        assert_eq!(EncoderLayout::from_toml(shipped).unwrap(), l);
        let bad = text.replacen("bits = 20", "bits = 16", 1);
        let e = EncoderLayout::from_toml(&bad).unwrap_err();
        assert!(e.0.contains("bits = 16"), "{e}");
        let dup = text.replacen("can_id = 273", "can_id = 272", 1);
        assert!(
            EncoderLayout::from_toml(&dup)
                .unwrap_err()
                .0
                .contains("used twice")
        );
    }
}
