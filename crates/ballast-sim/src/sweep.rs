//! Sweep tables, and sweeps cut into deterministic shards and merged back
//! (`ballast sweep … --shard I/N`, `ballast sweep-merge PART... --out DIR`, and
//! `ballast.sweep(client=…)` from Python).
//!
//! **Runs.** A sweep of P grid points (the cartesian product of the `--param` axes, the last
//! axis varying fastest) with S samples per point (S = 1 without `--sample`) has R = P·S runs;
//! run r is grid point ⌊r/S⌋, sample r mod S. Its row of `sweep.csv` ([`record`]) depends only
//! on the sweep's definition and r (samples: [`crate::sample`]).
//!
//! **Slices.** Shard I of N (0 ≤ I < N) is the contiguous run range [Iq + min(I, m),
//! (I+1)q + min(I+1, m)) with (q, m) = divmod(R, N) ([`shard_bounds`]): sizes differ by at most
//! one, the larger first, and the N ranges partition 0..R in order. N > R is allowed (the last
//! shards are empty), so an array size need not divide the run count.
//!
//! **Parts.** A shard writes `sweep.part-I-of-N.csv` ([`part_name`]): one header line
//! `# ballast-sweep-part {JSON}` ([`PartHeader`]: the sweep's [`Definition`], I, N, its run
//! range, its `jobs` and `wall_s`), then the CSV of [`write_csv`] for its runs. The definition
//! holds what decides the rows: the Ballast version, a 64-bit FNV-1a hash of the scenario file's
//! bytes, the `--set`, `--param` and `--sample` arguments (normalised), S, the seed (with
//! `--sample` only) and the columns. [`merge`] refuses parts whose definitions differ (naming the
//! first field that does), duplicate or missing shards and parts whose rows do not match their
//! range, before anything is written. The merged rows are the unsharded run's rows, in run order,
//! written by the same [`write_csv`] and summarised by the same [`Summary`]; so `sweep.csv` is
//! byte-identical but for `wall_s`, and `sweep_summary.json` identical but for the timing fields
//! (`wall_s`, `runs_per_s`, `jobs`; a merge reports the sum of the parts' `wall_s` and the largest
//! of their `jobs`). Files a scenario points to (the URDF) are not hashed: every shard must see the
//! same ones.
pub use crate::sweep_summary::{record, Summary, COLUMNS, ERROR_COLUMNS};
use crate::SimError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The first characters of a part file's header line.
pub const PART_MAGIC: &str = "# ballast-sweep-part ";

/// Version of the part header's format.
pub const PART_FORMAT: u32 = 1;

/// What decides the rows of a sweep; parts merge only when theirs are equal.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Definition {
    /// Ballast version that made the rows.
    pub ballast: String,
    /// The scenario file's name (for messages; not compared).
    pub scenario: String,
    /// FNV-1a 64 of the scenario file's bytes, 16 hex digits.
    pub scenario_hash: String,
    /// `--set KEY=VALUE` overrides, in order.
    pub set: Vec<String>,
    /// `--param` axes, normalised to `KEY=V1;V2;...`.
    pub params: Vec<String>,
    /// `--sample` keys, normalised to `KEY=dist(a,b)`.
    pub sample: Vec<String>,
    /// Samples per grid point (1 without `--sample`).
    pub samples: usize,
    /// `--seed` (only with `--sample`).
    pub seed: Option<u64>,
    /// Runs of the whole sweep.
    pub runs: usize,
    /// The CSV header.
    pub columns: Vec<String>,
}

impl Definition {
    /// The first field in which `self` and `other` differ (the scenario name is not compared):
    /// `(field, self's value, other's value)`.
    pub fn difference(&self, other: &Definition) -> Option<(&'static str, String, String)> {
        let d = |f: &'static str, a: String, b: String| (a != b).then_some((f, a, b));
        d(
            "Ballast version",
            self.ballast.clone(),
            other.ballast.clone(),
        )
        .or_else(|| {
            d(
                "scenario file (hash of its bytes)",
                format!("{} {}", self.scenario, self.scenario_hash),
                format!("{} {}", other.scenario, other.scenario_hash),
            )
            .filter(|_| self.scenario_hash != other.scenario_hash)
        })
        .or_else(|| d("--set", self.set.join(" "), other.set.join(" ")))
        .or_else(|| {
            d(
                "grid (--param)",
                self.params.join(" "),
                other.params.join(" "),
            )
        })
        .or_else(|| d("--sample", self.sample.join(" "), other.sample.join(" ")))
        .or_else(|| {
            d(
                "--samples",
                self.samples.to_string(),
                other.samples.to_string(),
            )
        })
        .or_else(|| {
            let s = |x: Option<u64>| x.map_or("none".into(), |v| v.to_string());
            d("seed", s(self.seed), s(other.seed))
        })
        .or_else(|| d("runs", self.runs.to_string(), other.runs.to_string()))
        .or_else(|| d("columns", self.columns.join(","), other.columns.join(",")))
    }
}

/// The header of a part file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartHeader {
    /// [`PART_FORMAT`].
    pub format: u32,
    /// The sweep.
    pub definition: Definition,
    /// I.
    pub shard: usize,
    /// N.
    pub shards: usize,
    /// First run of the part.
    pub start: usize,
    /// One past its last run.
    pub end: usize,
    /// Threads it ran on.
    pub jobs: usize,
    /// Wall time of its runs, s.
    pub wall_s: f64,
}

/// A part read back: its header and rows (as text, in run order).
#[derive(Debug, Clone)]
pub struct Part {
    /// Where it was read from (for messages).
    pub name: String,
    /// Its header line.
    pub header: PartHeader,
    /// Its rows.
    pub rows: Vec<Vec<String>>,
}

fn shard_err(part: impl Into<String>, reason: impl Into<String>) -> SimError {
    SimError::Shard {
        part: part.into(),
        reason: reason.into(),
    }
}

/// 64-bit FNV-1a of `bytes`, as 16 hex digits.
pub fn fnv64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The run range of shard `index` of `count` over `total` runs (module doc). Errors when
/// `count` is 0 or `index` ≥ `count`.
pub fn shard_bounds(total: usize, index: usize, count: usize) -> Result<Range<usize>, SimError> {
    if count == 0 {
        return Err(shard_err(
            "--shard",
            format!("{index}/0: the shard count N must be at least 1"),
        ));
    }
    if index >= count {
        return Err(shard_err(
            "--shard",
            format!(
                "{index}/{count}: the shard index must be in 0..{count} (0 to {})",
                count - 1
            ),
        ));
    }
    let (q, m) = (total / count, total % count);
    let start = index * q + index.min(m);
    Ok(start..start + q + usize::from(index < m))
}

/// Parses `I/N` (both non-negative integers; the range is checked by [`shard_bounds`]).
pub fn parse_shard(arg: &str) -> Result<(usize, usize), SimError> {
    let bad = || {
        shard_err(
            "--shard",
            format!("{arg:?}: expected I/N with 0 <= I < N, e.g. 0/100"),
        )
    };
    let (i, n) = arg.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    shard_bounds(0, i, n)?;
    Ok((i, n))
}

/// `sweep.part-I-of-N.csv`.
pub fn part_name(index: usize, count: usize) -> String {
    format!("sweep.part-{index}-of-{count}.csv")
}

/// Writes the CSV of `columns` and `rows` (the body of `sweep.csv` and of a part).
pub fn write_csv(
    w: impl std::io::Write,
    columns: &[String],
    rows: &[Vec<String>],
) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(w);
    w.write_record(columns)?;
    for r in rows {
        w.write_record(r)?;
    }
    w.flush()?;
    Ok(())
}

/// The text of a part file.
pub fn part_text(header: &PartHeader, rows: &[Vec<String>]) -> Result<String, SimError> {
    let json =
        serde_json::to_string(header).map_err(|e| shard_err("part header", e.to_string()))?;
    let mut out = format!("{PART_MAGIC}{json}\n").into_bytes();
    write_csv(&mut out, &header.definition.columns, rows)
        .map_err(|e| shard_err("part", e.to_string()))?;
    String::from_utf8(out).map_err(|e| shard_err("part", e.to_string()))
}

/// Writes the part file into `dir` from `body` (a file holding the CSV of its rows, header row
/// first): the header line, then `body` copied, into a temporary file renamed into place
/// (within `dir`, so that shards writing into one shared directory, even from hosts or pods whose
/// process ids coincide, never see each other's half-written files). Returns its path; `body` is left for the caller to remove.
pub fn finish_part(dir: &Path, header: &PartHeader, body: &Path) -> Result<PathBuf, SimError> {
    let json =
        serde_json::to_string(header).map_err(|e| shard_err("part header", e.to_string()))?;
    let io = |p: &Path, e: std::io::Error| SimError::Io {
        path: p.to_path_buf(),
        source: e,
    };
    let name = part_name(header.shard, header.shards);
    let nonce = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let tmp = dir.join(format!(".{name}.partial-{}-{nonce}", std::process::id()));
    let fin = dir.join(&name);
    let copy = || -> Result<(), std::io::Error> {
        use std::io::Write;
        let mut out = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        writeln!(out, "{PART_MAGIC}{json}")?;
        std::io::copy(&mut std::fs::File::open(body)?, &mut out)?;
        out.flush()
    };
    if let Err(e) = copy() {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(&tmp, e));
    }
    if let Err(e) = std::fs::rename(&tmp, &fin) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(&fin, e));
    }
    Ok(fin)
}

/// Parses a part file's text (`name` for messages). Checks the header line, that the CSV header
/// is the definition's columns, and that the rows fill the part's run range.
pub fn parse_part(text: &str, name: &str) -> Result<Part, SimError> {
    let (first, body) = text.split_once('\n').unwrap_or((text, ""));
    let json = first.strip_prefix(PART_MAGIC).ok_or_else(|| {
        shard_err(
            name,
            format!(
                "not a sweep part: the first line does not start with {:?} (parts are the \
                 sweep.part-I-of-N.csv files of `ballast sweep --shard I/N`)",
                PART_MAGIC.trim_end()
            ),
        )
    })?;
    let header: PartHeader =
        serde_json::from_str(json).map_err(|e| shard_err(name, format!("bad part header: {e}")))?;
    if header.format != PART_FORMAT {
        return Err(shard_err(
            name,
            format!(
                "part format {} (this Ballast reads format {PART_FORMAT})",
                header.format
            ),
        ));
    }
    let want = shard_bounds(header.definition.runs, header.shard, header.shards)
        .map_err(|e| shard_err(name, format!("its header: {e}")))?;
    if want != (header.start..header.end) {
        return Err(shard_err(
            name,
            format!(
                "its header gives runs {}..{} but shard {}/{} of {} runs is {}..{}",
                header.start,
                header.end,
                header.shard,
                header.shards,
                header.definition.runs,
                want.start,
                want.end
            ),
        ));
    }
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(body.as_bytes());
    let cols: Vec<String> = rd
        .headers()
        .map_err(|e| shard_err(name, format!("CSV header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if cols != header.definition.columns {
        return Err(shard_err(
            name,
            "its CSV header differs from the columns its part header records",
        ));
    }
    let run_col = cols.iter().position(|c| c == "run");
    let mut rows = Vec::with_capacity(header.end - header.start);
    for (j, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| shard_err(name, format!("CSV row {}: {e}", j + 1)))?;
        let row: Vec<String> = rec.iter().map(str::to_string).collect();
        let run = header.start + j;
        if let Some(c) = run_col {
            if row[c] != run.to_string() {
                return Err(shard_err(
                    name,
                    format!("CSV row {} has run {:?}, expected {run}", j + 1, row[c]),
                ));
            }
        }
        rows.push(row);
        if rows.len() > header.end - header.start {
            break;
        }
    }
    if rows.len() != header.end - header.start {
        return Err(shard_err(
            name,
            format!(
                "{} rows, but shard {}/{} has {} runs ({}..{}); the part is truncated or edited",
                rows.len(),
                header.shard,
                header.shards,
                header.end - header.start,
                header.start,
                header.end
            ),
        ));
    }
    Ok(Part {
        name: name.to_string(),
        header,
        rows,
    })
}

/// Parts merged: the rows of the whole sweep in run order.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The sweep.
    pub definition: Definition,
    /// Every run's row.
    pub rows: Vec<Vec<String>>,
    /// The sum of the parts' `wall_s`.
    pub wall_s: f64,
    /// The largest of the parts' `jobs`.
    pub jobs: usize,
}

/// Merges parts (in any order). Refuses (one line, naming the parts) an empty list, parts of
/// different sweeps ([`Definition::difference`]) or shard counts, a shard given twice and
/// missing shards.
pub fn merge(parts: Vec<Part>) -> Result<Merged, SimError> {
    let Some(first) = parts.first() else {
        return Err(shard_err("sweep-merge", "no parts given"));
    };
    let (def, n) = (first.header.definition.clone(), first.header.shards);
    for p in &parts[1..] {
        if let Some((field, a, b)) = def.difference(&p.header.definition) {
            return Err(shard_err(
                &p.name,
                format!(
                    "from a different sweep than {}: {field} {b:?} here, {a:?} there",
                    first.name
                ),
            ));
        }
        if p.header.shards != n {
            return Err(shard_err(
                &p.name,
                format!(
                    "shard {}/{} does not go with {} (shard {}/{n})",
                    p.header.shard, p.header.shards, first.name, first.header.shard
                ),
            ));
        }
    }
    let mut by_index: BTreeMap<usize, Part> = BTreeMap::new();
    for p in parts {
        if let Some(q) = by_index.get(&p.header.shard) {
            return Err(shard_err(
                &p.name,
                format!("shard {}/{n} given twice (also {})", p.header.shard, q.name),
            ));
        }
        by_index.insert(p.header.shard, p);
    }
    let missing: Vec<String> = (0..n)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(shard_err(
            "sweep-merge",
            format!(
                "missing {} of {n} shards: {} (of {})",
                missing.len(),
                crate::input::abbreviate(&missing, "shards"),
                part_name(0, n).replace("-0-", "-I-")
            ),
        ));
    }
    let mut rows = Vec::with_capacity(def.runs);
    let (mut wall_s, mut jobs) = (0.0, 0);
    for (_, p) in by_index {
        wall_s += p.header.wall_s;
        jobs = jobs.max(p.header.jobs);
        rows.extend(p.rows);
    }
    Ok(Merged {
        definition: def,
        rows,
        wall_s,
        jobs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs_in_order() {
        for total in [0usize, 1, 2, 7, 100, 101] {
            for count in 1..12 {
                let mut next = 0;
                let mut sizes = Vec::new();
                for i in 0..count {
                    let r = shard_bounds(total, i, count).unwrap();
                    assert_eq!(r.start, next, "{total} {i}/{count}");
                    next = r.end;
                    sizes.push(r.len());
                }
                assert_eq!(next, total);
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1);
                assert!(sizes.windows(2).all(|w| w[0] >= w[1]), "larger first");
            }
        }
        // 10 runs over 3 shards: 4, 3, 3 (Python's divmod slicing).
        assert_eq!(shard_bounds(10, 0, 3).unwrap(), 0..4);
        assert_eq!(shard_bounds(10, 2, 3).unwrap(), 7..10);
    }

    #[test]
    fn bad_shards_are_one_line_errors() {
        for (arg, frag) in [
            ("3/3", "0..3"),
            ("0/0", "at least 1"),
            ("1", "expected I/N"),
            ("-1/3", "expected I/N"),
            ("a/b", "expected I/N"),
        ] {
            let e = parse_shard(arg).unwrap_err().to_string();
            assert!(e.contains(frag) && !e.contains('\n'), "{arg}: {e}");
        }
        assert_eq!(parse_shard(" 2 / 5").unwrap(), (2, 5));
    }

    fn def(runs: usize, seed: Option<u64>) -> Definition {
        Definition {
            ballast: "0.0.0".into(),
            scenario: "s.toml".into(),
            scenario_hash: fnv64(b"x"),
            set: vec![],
            params: vec!["a=1;2".into()],
            sample: vec![],
            samples: 1,
            seed,
            runs,
            columns: vec!["a".into(), "e".into(), "failure".into()],
        }
    }

    fn part(d: &Definition, i: usize, n: usize) -> Part {
        let r = shard_bounds(d.runs, i, n).unwrap();
        let rows: Vec<Vec<String>> = r
            .clone()
            .map(|k| vec![k.to_string(), format!("{}", k as f64 * 0.5), String::new()])
            .collect();
        let h = PartHeader {
            format: PART_FORMAT,
            definition: d.clone(),
            shard: i,
            shards: n,
            start: r.start,
            end: r.end,
            jobs: 1,
            wall_s: 1.0,
        };
        parse_part(&part_text(&h, &rows).unwrap(), &format!("p{i}")).unwrap()
    }

    #[test]
    fn merge_orders_parts_and_refuses_mismatches() {
        let d = def(5, None);
        let m = merge(vec![part(&d, 2, 3), part(&d, 0, 3), part(&d, 1, 3)]).unwrap();
        let runs: Vec<&str> = m.rows.iter().map(|r| r[0].as_str()).collect();
        assert_eq!(runs, ["0", "1", "2", "3", "4"]);
        assert_eq!(m.wall_s, 3.0);
        let one = |r: Result<Merged, SimError>| {
            let e = r.unwrap_err().to_string();
            assert!(!e.contains('\n'), "{e}");
            e
        };
        let e = one(merge(vec![part(&d, 0, 3), part(&d, 2, 3)]));
        assert!(e.contains("missing 1 of 3 shards: 1"), "{e}");
        let e = one(merge(vec![part(&d, 0, 2), part(&d, 0, 2), part(&d, 1, 2)]));
        assert!(e.contains("given twice"), "{e}");
        let e = one(merge(vec![part(&d, 0, 2), part(&d, 1, 3)]));
        assert!(e.contains("does not go with"), "{e}");
        let e = one(merge(vec![part(&d, 0, 2), part(&def(5, Some(1)), 1, 2)]));
        assert!(e.contains("seed"), "{e}");
        let mut other = d.clone();
        other.params = vec!["a=1;3".into()];
        let e = one(merge(vec![part(&d, 0, 2), part(&other, 1, 2)]));
        assert!(e.contains("grid"), "{e}");
        other = d.clone();
        other.ballast = "9.9.9".into();
        let e = one(merge(vec![part(&d, 0, 2), part(&other, 1, 2)]));
        assert!(e.contains("Ballast version"), "{e}");
        assert!(one(merge(vec![])).contains("no parts"));
    }

    #[test]
    fn edited_or_foreign_parts_are_refused() {
        let d = def(5, None);
        let h = part(&d, 0, 2).header;
        let text = part_text(&h, &[vec!["0".into(), "0".into(), String::new()]]).unwrap();
        let e = parse_part(&text, "p").unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        let e = parse_part("a,b\n1,2\n", "q").unwrap_err().to_string();
        assert!(e.contains("not a sweep part"), "{e}");
        let mut h2 = h.clone();
        h2.end = 2;
        let e = parse_part(&part_text(&h2, &[]).unwrap(), "r")
            .unwrap_err()
            .to_string();
        assert!(e.contains("shard 0/2 of 5 runs is 0..3"), "{e}");
    }

    #[test]
    fn fnv64_matches_the_published_vectors() {
        // FNV-1a 64 test vectors (Fowler/Noll/Vo reference: "" and "a").
        assert_eq!(fnv64(b""), "cbf29ce484222325");
        assert_eq!(fnv64(b"a"), "af63dc4c8601ec8c");
    }
}
