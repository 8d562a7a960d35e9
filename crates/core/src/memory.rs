//! The memory guard.
//!
//! Every stage can say, before it allocates, how many bytes it will need
//! ([`MemoryEstimate`]); the run adds them up and refuses to start when the total exceeds
//! the budget (`--max-memory`, default 75 % of physical memory), naming the figure and the
//! setting that would reduce it, instead of being killed by the kernel half-way.

use thiserror::Error;

/// What one stage expects to allocate at its peak.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// The stage or buffer, e.g. `"voxelize: solid grid"`.
    pub what: String,
    /// Bytes at peak.
    pub bytes: u64,
    /// What the user can change to reduce it, e.g. `"a larger domain.voxel"`.
    pub reduce_by: String,
}

impl MemoryEstimate {
    /// An estimate for `what` of `bytes`, reducible by `reduce_by`.
    pub fn new(what: impl Into<String>, bytes: u64, reduce_by: impl Into<String>) -> Self {
        Self {
            what: what.into(),
            bytes,
            reduce_by: reduce_by.into(),
        }
    }
}

/// The refusal to run a stage that would not fit.
#[derive(Debug, Error, PartialEq)]
#[error(
    "{what} needs about {} but the memory budget is {}; use {reduce_by}, or raise --max-memory",
    human_bytes(*needed), human_bytes(*budget)
)]
pub struct MemoryError {
    /// The stage that would not fit.
    pub what: String,
    /// Estimated bytes.
    pub needed: u64,
    /// Budget in bytes.
    pub budget: u64,
    /// What would reduce it.
    pub reduce_by: String,
}

/// The budget a run must stay within.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryBudget {
    /// Maximum bytes any stage may hold at its peak.
    pub max_bytes: u64,
}

impl MemoryBudget {
    /// 75 % of physical memory (or 4 GiB where it cannot be read).
    pub fn default_for_machine() -> Self {
        let phys = physical_memory().unwrap_or(16 << 30);
        Self {
            max_bytes: phys / 4 * 3,
        }
    }

    /// Checks one estimate against the budget.
    pub fn check(&self, e: &MemoryEstimate) -> Result<(), MemoryError> {
        if e.bytes > self.max_bytes {
            Err(MemoryError {
                what: e.what.clone(),
                needed: e.bytes,
                budget: self.max_bytes,
                reduce_by: e.reduce_by.clone(),
            })
        } else {
            Ok(())
        }
    }
}

/// Physical memory in bytes, from `/proc/meminfo` (Linux); `None` elsewhere.
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Bytes as a human figure: `"1.5 GiB"`.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Parses a size such as `"12G"`, `"512MiB"`, `"3000000000"`.
pub fn parse_bytes(s: &str) -> Option<u64> {
    let s = s.trim();
    let split = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    let v: f64 = num.parse().ok()?;
    let mult: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024.0f64.powi(4),
        _ => return None,
    };
    (v.is_finite() && v >= 0.0).then_some((v * mult) as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_over_budget_with_figures() {
        let b = MemoryBudget { max_bytes: 1 << 30 };
        assert!(b.check(&MemoryEstimate::new("x", 1 << 29, "y")).is_ok());
        let e = b
            .check(&MemoryEstimate::new(
                "voxelize",
                3 << 30,
                "a larger domain.voxel",
            ))
            .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("3.0 GiB") && msg.contains("1.0 GiB") && msg.contains("domain.voxel"),
            "{msg}"
        );
    }

    #[test]
    fn parses_sizes() {
        assert_eq!(parse_bytes("12G"), Some(12 << 30));
        assert_eq!(parse_bytes("512MiB"), Some(512 << 20));
        assert_eq!(parse_bytes("100"), Some(100));
        assert_eq!(parse_bytes("lots"), None);
    }
}
