//! Monte Carlo sampling for `ballast sweep --sample KEY=DIST --samples N --seed S`.
//!
//! Distributions: `uniform(a,b)` (a < b), `normal(mu,sigma)` (σ ≥ 0), `loguniform(a,b)`
//! (0 < a < b: log x uniform on [ln a, ln b]).
//!
//! **Determinism.** Sample k draws from its own generator seeded by
//! `sample_seed(S, k) = splitmix64(S ⊕ splitmix64(k))`; the keys are drawn in the order given.
//! So sample k depends only on S and k (and the list of `--sample` keys), whatever subset of
//! runs is made, in whatever order, on however many threads. Generator: xoshiro256** seeded
//! by SplitMix64 (Blackman & Vigna); normals by Box–Muller on (0, 1] uniforms.
//!
//! **Quantiles** (`sweep_summary.json`): linear interpolation between order statistics,
//! q(p) = x_(⌊h⌋) + (h − ⌊h⌋)(x_(⌊h⌋+1) − x_(⌊h⌋)), h = p (n − 1) (numpy's default), over the
//! finite values of a column; runs without a value (diverged, not applicable) are counted apart.
use crate::SimError;

/// A distribution of `--sample`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dist {
    /// Uniform on [a, b].
    Uniform(f64, f64),
    /// Normal N(μ, σ²).
    Normal(f64, f64),
    /// log-uniform on [a, b], 0 < a < b.
    LogUniform(f64, f64),
}

impl std::fmt::Display for Dist {
    /// `uniform(a,b)`, `normal(mu,sigma)` or `loguniform(a,b)`, numbers in their shortest
    /// round-trip form (parses back to the same distribution).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (name, a, b) = match *self {
            Dist::Uniform(a, b) => ("uniform", a, b),
            Dist::Normal(a, b) => ("normal", a, b),
            Dist::LogUniform(a, b) => ("loguniform", a, b),
        };
        write!(f, "{name}({},{})", toml_number(a), toml_number(b))
    }
}

fn bad(key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: "--sample".into(),
        key: key.into(),
        reason: reason.into(),
    }
}

/// Parses `KEY=DIST`. Errors name the key (or the whole argument when there is no `=`).
pub fn parse_sample(arg: &str) -> Result<(String, Dist), SimError> {
    let (key, d) = arg.split_once('=').ok_or_else(|| {
        bad(
            arg,
            "expected KEY=DIST, e.g. truth.payload.mass=uniform(0,2)",
        )
    })?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(bad(arg, "empty key"));
    }
    let d = d.trim();
    let (name, rest) = d.split_once('(').ok_or_else(|| {
        bad(
            key,
            format!("{d:?}: expected uniform(a,b), normal(mu,sigma) or loguniform(a,b)"),
        )
    })?;
    let args = rest
        .strip_suffix(')')
        .ok_or_else(|| bad(key, format!("{d:?}: missing ')'")))?;
    let v: Vec<f64> = args
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad(key, format!("{d:?}: the parameters must be two numbers")))?;
    if v.len() != 2 || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(key, format!("{d:?}: expected two finite parameters")));
    }
    let (a, b) = (v[0], v[1]);
    let dist = match name.trim() {
        "uniform" => {
            if a >= b {
                return Err(bad(key, format!("uniform({a},{b}): needs a < b")));
            }
            Dist::Uniform(a, b)
        }
        "normal" => {
            if b < 0.0 {
                return Err(bad(key, format!("normal({a},{b}): sigma must be >= 0")));
            }
            Dist::Normal(a, b)
        }
        "loguniform" => {
            if !(0.0 < a && a < b) {
                return Err(bad(key, format!("loguniform({a},{b}): needs 0 < a < b")));
            }
            Dist::LogUniform(a, b)
        }
        other => {
            return Err(bad(
                key,
                format!(
                    "unknown distribution {other:?} (known: uniform(a,b), normal(mu,sigma), \
                     loguniform(a,b))"
                ),
            ))
        }
    };
    Ok((key.to_string(), dist))
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of sample k.
pub fn sample_seed(seed: u64, k: u64) -> u64 {
    splitmix64(seed ^ splitmix64(k))
}

/// xoshiro256** (seeded by SplitMix64).
struct Rng([u64; 4]);

impl Rng {
    fn new(seed: u64) -> Self {
        let mut s = [0u64; 4];
        let mut z = seed;
        for v in s.iter_mut() {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            *v = splitmix64(z.wrapping_sub(0x9E37_79B9_7F4A_7C15));
        }
        Rng(s)
    }
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.0;
        let r = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        r
    }
    /// Uniform on [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Dist {
    fn draw(&self, rng: &mut Rng) -> f64 {
        match *self {
            Dist::Uniform(a, b) => a + (b - a) * rng.unit(),
            Dist::LogUniform(a, b) => (a.ln() + (b.ln() - a.ln()) * rng.unit()).exp(),
            Dist::Normal(mu, sigma) => {
                let u1 = 1.0 - rng.unit(); // (0, 1]
                let u2 = rng.unit();
                mu + sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
            }
        }
    }
}

/// The values of sample k for `keys` (in order), with its seed.
pub fn draw(keys: &[(String, Dist)], seed: u64, k: u64) -> (u64, Vec<f64>) {
    let s = sample_seed(seed, k);
    let mut rng = Rng::new(s);
    (s, keys.iter().map(|(_, d)| d.draw(&mut rng)).collect())
}

/// A value as a TOML literal that parses back to the same f64 (shortest round-trip form).
pub fn toml_number(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// Quantile p ∈ [0, 1] of the sorted slice (linear interpolation; module docs). `None` if empty.
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = p * (n - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distributions_parse_and_refuse_bad_input() {
        assert_eq!(
            parse_sample("truth.payload.mass=uniform(0, 2)").unwrap(),
            ("truth.payload.mass".into(), Dist::Uniform(0.0, 2.0))
        );
        assert_eq!(
            parse_sample("a=normal(1,0.1)").unwrap().1,
            Dist::Normal(1.0, 0.1)
        );
        assert_eq!(
            parse_sample("a=loguniform(0.1,10)").unwrap().1,
            Dist::LogUniform(0.1, 10.0)
        );
        for d in [
            Dist::Uniform(-1.5, 2.0),
            Dist::Normal(0.1, 0.0),
            Dist::LogUniform(1e-3, 7.0),
        ] {
            assert_eq!(parse_sample(&format!("k={d}")).unwrap().1, d, "{d}");
        }
        for (arg, frag) in [
            ("a=uniform(2,1)", "a < b"),
            ("a=normal(0,-1)", "sigma"),
            ("a=loguniform(0,1)", "0 < a"),
            ("a=beta(1,2)", "unknown distribution"),
            ("a=uniform(1)", "two finite"),
            ("a=uniform(1,x)", "two numbers"),
            ("a=uniform(1,2", "missing"),
        ] {
            let e = parse_sample(arg).unwrap_err();
            let SimError::Scenario { key, reason, .. } = &e else {
                panic!()
            };
            assert_eq!(key, "a", "{arg}");
            assert!(reason.contains(frag), "{arg}: {reason}");
            assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn sample_k_depends_only_on_seed_and_k() {
        let keys = vec![
            ("x".to_string(), Dist::Uniform(-1.0, 1.0)),
            ("y".to_string(), Dist::Normal(0.0, 1.0)),
        ];
        let a: Vec<_> = (0..100).map(|k| draw(&keys, 7, k)).collect();
        let b: Vec<_> = (0..100).rev().map(|k| draw(&keys, 7, k)).collect();
        for k in 0..100 {
            assert_eq!(a[k], b[99 - k]);
        }
        assert_ne!(draw(&keys, 8, 3), draw(&keys, 7, 3));
    }

    #[test]
    fn moments_match_the_distributions() {
        // 200 000 draws: standard errors ~2e-3 of σ; tolerances 5 standard errors.
        let n = 200_000u64;
        let keys = vec![
            ("u".to_string(), Dist::Uniform(1.0, 3.0)),
            ("n".to_string(), Dist::Normal(2.0, 0.5)),
            ("l".to_string(), Dist::LogUniform(0.1, 10.0)),
        ];
        let (mut su, mut sn, mut sn2, mut sl) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..n {
            let (_, v) = draw(&keys, 1, k);
            assert!((1.0..3.0).contains(&v[0]) && (0.1..=10.0).contains(&v[2]));
            su += v[0];
            sn += v[1];
            sn2 += v[1] * v[1];
            sl += v[2].ln();
        }
        let nf = n as f64;
        let se = 1.0 / nf.sqrt();
        assert!((su / nf - 2.0).abs() < 5.0 * se * (1.0 / 3f64.sqrt()));
        let mean = sn / nf;
        assert!((mean - 2.0).abs() < 5.0 * se * 0.5);
        let var = sn2 / nf - mean * mean;
        assert!((var - 0.25).abs() < 5.0 * se * 0.25 * 2f64.sqrt());
        // ln x uniform on [ln 0.1, ln 10]: mean 0, sd ln(100)/sqrt(12).
        assert!((sl / nf).abs() < 5.0 * se * 100f64.ln() / 12f64.sqrt());
    }

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0, 10.0];
        // numpy.quantile(v, [0.5, 0.95, 0.99, 1.0]) = 3.0, 8.8, 9.76, 10.0
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert!((quantile(&v, 0.95).unwrap() - 8.8).abs() < 1e-12);
        assert!((quantile(&v, 0.99).unwrap() - 9.76).abs() < 1e-12);
        assert_eq!(quantile(&v, 1.0), Some(10.0));
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(toml_number(2.0), "2.0");
        assert_eq!(toml_number(1e-7).parse::<f64>().unwrap(), 1e-7);
    }
}
