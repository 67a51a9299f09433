//! Work budgets (`ballast … --limit NAME=VALUE`), checked before any work starts.
//!
//! | name | default | counts |
//! |---|---|---|
//! | `steps` | 1e8 | integration steps + control updates (+ N backward Riccati steps per `dsdre` update), summed over every run of the command |
//! | `rows` | 1e7 | recorded CSV rows, summed over the runs the command keeps (`run`, `compare`); matrices printed by `riccati` (`dre_d`: N+1 gains, `dre_c`: one per time) |
//! | `grid_points` | 1e6 | runs of a `sweep` (the product of the axis lengths) |
//! | `horizon` | 1e6 | discrete horizon N (`controller.steps`, the `dre_d` case's `N`) |
//! | `matrix_size` | 2000 | largest matrix dimension (the state dimension 2·dof of an arm, n of a Riccati case) |
//! | `input_bytes` | 256 MiB | bytes of one input file or stdin |
//!
//! What one scenario will do ([`Work`], from its keys alone) is in `work.rs`, below the
//! scenario it reads (the scenario carries its `Limits`).

mod work;

pub use work::Work;

use crate::SimError;

/// The budgets; see the module doc.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Integration steps + control updates.
    pub steps: u64,
    /// Recorded rows.
    pub rows: u64,
    /// Sweep grid points.
    pub grid_points: u64,
    /// Discrete Riccati horizon N.
    pub horizon: u64,
    /// Largest matrix dimension.
    pub matrix_size: u64,
    /// Bytes per input.
    pub input_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            steps: 100_000_000,
            rows: 10_000_000,
            grid_points: 1_000_000,
            horizon: 1_000_000,
            matrix_size: 2000,
            input_bytes: crate::input::DEFAULT_INPUT_BYTES,
        }
    }
}

/// The budget names, as `--limit` takes them.
pub const NAMES: [&str; 6] = [
    "steps",
    "rows",
    "grid_points",
    "horizon",
    "matrix_size",
    "input_bytes",
];

impl Limits {
    /// Applies one `NAME=VALUE` (VALUE: a non-negative integer, `1e8`, or with a `KiB`, `MiB`,
    /// `GiB`, `KB`, `MB`, `GB` suffix).
    pub fn set(&mut self, spec: &str) -> Result<(), String> {
        let (name, value) = spec
            .split_once('=')
            .ok_or_else(|| format!("--limit {spec:?}: expected NAME=VALUE"))?;
        let name = name.trim();
        let v = parse_count(value.trim()).ok_or_else(|| {
            format!(
                "--limit {name}: expected a non-negative integer (1e8, 64MiB), got {:?}",
                value.trim()
            )
        })?;
        let slot = match name {
            "steps" => &mut self.steps,
            "rows" => &mut self.rows,
            "grid_points" => &mut self.grid_points,
            "horizon" => &mut self.horizon,
            "matrix_size" => &mut self.matrix_size,
            "input_bytes" => &mut self.input_bytes,
            other => {
                return Err(format!(
                    "--limit {other:?}: unknown budget (expected one of: {})",
                    NAMES.join(", ")
                ))
            }
        };
        *slot = v;
        Ok(())
    }

    /// Errors when `count` exceeds the budget `name`.
    pub fn check(
        &self,
        name: &'static str,
        key: &str,
        what: &str,
        count: u128,
    ) -> Result<(), SimError> {
        let limit = self.get(name);
        if count > limit as u128 {
            return Err(SimError::Limit {
                name,
                key: key.to_string(),
                what: what.to_string(),
                count,
                limit,
            });
        }
        Ok(())
    }

    /// The budget `name` (unknown names: unlimited).
    pub fn get(&self, name: &str) -> u64 {
        match name {
            "steps" => self.steps,
            "rows" => self.rows,
            "grid_points" => self.grid_points,
            "horizon" => self.horizon,
            "matrix_size" => self.matrix_size,
            "input_bytes" => self.input_bytes,
            _ => u64::MAX,
        }
    }
}

fn parse_count(s: &str) -> Option<u64> {
    let (num, mult) = [
        ("KiB", 1u64 << 10),
        ("MiB", 1 << 20),
        ("GiB", 1 << 30),
        ("KB", 1000),
        ("MB", 1_000_000),
        ("GB", 1_000_000_000),
        ("B", 1),
    ]
    .iter()
    .find_map(|(suf, m)| s.strip_suffix(suf).map(|n| (n.trim(), *m)))
    .unwrap_or((s, 1));
    if let Ok(v) = num.parse::<u64>() {
        return v.checked_mul(mult);
    }
    let f: f64 = num.parse().ok()?;
    let x = f * mult as f64;
    (x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= u64::MAX as f64).then_some(x as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_values_parse() {
        let mut l = Limits::default();
        l.set("steps=1e3").unwrap();
        l.set("input_bytes=64MiB").unwrap();
        l.set(" rows = 12 ").unwrap();
        assert_eq!((l.steps, l.input_bytes, l.rows), (1000, 64 << 20, 12));
        assert!(l
            .set("steps=-1")
            .unwrap_err()
            .contains("non-negative integer"));
        assert!(l.set("steps=1.5").is_err());
        assert!(l.set("steps=nan").is_err());
        assert!(l.set("bogus=1").unwrap_err().contains("unknown budget"));
        assert!(l.set("steps").is_err());
    }
}
