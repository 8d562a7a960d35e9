//! Range checks for parameters, with the key path of what is wrong.
//!
//! Parameter structs of every stage implement a `check(&self, &mut Checker)` method that
//! records each violation with its dotted key path relative to the stage's table
//! (`"threshold"`, `"vortex.2.radius"`). The scene crate prefixes the table name and turns
//! the path into file, line and column of the offending text. Stages stay free of spans.

/// One violated expectation.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// Dotted key path from the document root, array items by index: `"snowfall.vortex.0.radius"`.
    pub path: String,
    /// What was expected, e.g. `"a number in 0.3..=0.7"`.
    pub expected: String,
}

/// Collects violations under a path prefix.
#[derive(Debug, Default)]
pub struct Checker {
    prefix: Vec<String>,
    /// Violations found so far.
    pub found: Vec<Invalid>,
}

impl Checker {
    /// An empty checker at the document root.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs `f` with `key` pushed onto the path.
    pub fn within(&mut self, key: impl ToString, f: impl FnOnce(&mut Self)) {
        self.prefix.push(key.to_string());
        f(self);
        self.prefix.pop();
    }

    fn path(&self, key: &str) -> String {
        let mut p = self.prefix.join(".");
        if !key.is_empty() {
            if !p.is_empty() {
                p.push('.');
            }
            p.push_str(key);
        }
        p
    }

    /// Records a violation at `key` (empty key = the current table itself).
    pub fn fail(&mut self, key: &str, expected: impl Into<String>) {
        let path = self.path(key);
        self.found.push(Invalid {
            path,
            expected: expected.into(),
        });
    }

    /// Requires `lo <= v <= hi` (and finite). Each bound is widened to its nearest `f32`, so
    /// a value written as the bound itself passes after being read into an `f32` (the `f32`
    /// nearest 0.00005 lies below the `f64` 0.00005).
    pub fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64) {
        let (lo_f32, hi_f32) = ((lo as f32) as f64, (hi as f32) as f64);
        if !(v.is_finite() && v >= lo.min(lo_f32) && v <= hi.max(hi_f32)) {
            self.fail(key, format!("a number in {lo}..={hi}, found {v}"));
        }
    }

    /// Requires `v > 0` (and finite).
    pub fn positive(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.fail(key, format!("a positive number, found {v}"));
        }
    }

    /// Requires `v >= 0` (and finite).
    pub fn non_negative(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.fail(key, format!("a number >= 0, found {v}"));
        }
    }

    /// Requires every component finite.
    pub fn finite(&mut self, key: &str, v: &[f32]) {
        if v.iter().any(|x| !x.is_finite()) {
            self.fail(key, "finite numbers (no NaN or infinity)");
        }
    }

    /// True when nothing was found.
    pub fn is_ok(&self) -> bool {
        self.found.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_nest() {
        let mut c = Checker::new();
        c.within("render", |c| c.range("threshold", 0.9, 0.3, 0.7));
        c.within("snowfall", |c| {
            c.within("vortex", |c| {
                c.within(2, |c| c.positive("radius", f64::NAN))
            })
        });
        assert_eq!(c.found[0].path, "render.threshold");
        assert_eq!(c.found[1].path, "snowfall.vortex.2.radius");
    }

    #[test]
    fn a_bound_written_as_f32_is_in_range() {
        let mut c = Checker::new();
        assert!((5e-5f32 as f64) < 5e-5 && (0.7f32 as f64) < 0.7);
        c.range("grain_size", 5e-5f32 as f64, 5e-5, 0.02);
        c.range("threshold", 0.3f32 as f64, 0.3, 0.7);
        c.range("threshold", 0.7f32 as f64, 0.3, 0.7);
        assert!(c.is_ok(), "{:?}", c.found);
        c.range("grain_size", 4.9e-5f32 as f64, 5e-5, 0.02);
        assert_eq!(c.found.len(), 1);
    }
}
