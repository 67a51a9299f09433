//! Issue 16 item 3: a sweep worker that keeps its parsed URDF, its models and its controllers
//! across runs (`ballast_sim::reuse::Reuse`) writes the same rows as one that builds every run
//! from scratch — every column but `wall_s`, bit for bit (as text, the shortest round-trip
//! digits) — on an arm and on a vehicle, over controller kinds, with and without gravity
//! compensation, with `[truth]` samples, and with the controller spec itself changing from one
//! sample to the next (a sampled `controller.R`). A reset controller must then be a fresh one:
//! warm starts, held gains, step counters and diagnostics all forgotten. The counters show the
//! reuse happened (one URDF parse for all arm runs, controllers reused), so the test can fail.
use ballast_sim::limits::Limits;
use ballast_sim::reuse::Reuse;
use ballast_sim::sample::{draw, parse_sample, toml_number};
use ballast_sim::scenario::Scenario;
use ballast_sim::sweep::{record, COLUMNS};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A block of runs: grid points (overrides) × `samples` draws of `sample` (seed 7).
struct Set<'a> {
    points: Vec<Vec<&'a str>>,
    sample: &'a [&'a str],
    samples: u64,
}

/// The rows of `sets` run one after the other on one worker, without `wall_s`.
fn rows(scenario: &Path, common: &[&str], sets: &[Set], w: &mut Reuse) -> Vec<Vec<String>> {
    let lim = Limits::default();
    let table = Scenario::read_table(scenario, &lim).unwrap();
    let wall = COLUMNS.iter().position(|c| *c == "wall_s").unwrap();
    let mut out = Vec::new();
    for set in sets {
        let dists: Vec<_> = set
            .sample
            .iter()
            .map(|a| parse_sample(a).unwrap())
            .collect();
        for p in &set.points {
            for k in 0..set.samples {
                let mut ov: Vec<String> = common.iter().map(|s| s.to_string()).collect();
                ov.extend(p.iter().map(|s| s.to_string()));
                let (_, v) = draw(&dists, 7, k);
                ov.extend(
                    dists
                        .iter()
                        .zip(v)
                        .map(|((key, _), x)| format!("{key}={}", toml_number(x))),
                );
                let res = Scenario::from_table(&table, scenario, &ov, &lim)
                    .and_then(|s| w.run(&s))
                    .map_err(|e| e.to_string());
                let mut row = record(&res);
                row.remove(wall);
                row.insert(0, ov.join(" "));
                out.push(row);
            }
        }
    }
    out
}

fn assert_same(a: &[Vec<String>], b: &[Vec<String>]) {
    assert_eq!(a.len(), b.len());
    let mut cols: Vec<&str> = COLUMNS.to_vec();
    cols.retain(|c| *c != "wall_s");
    for (x, y) in a.iter().zip(b) {
        for (i, (u, v)) in x.iter().zip(y).enumerate() {
            let col = if i == 0 { "overrides" } else { cols[i - 1] };
            assert_eq!(u, v, "run {}: column {col}", x[0]);
        }
    }
}

fn kinds<'a>(kinds: &[&'a str], gc: &[&'a str]) -> Vec<Vec<&'a str>> {
    kinds
        .iter()
        .flat_map(|k| gc.iter().map(move |g| vec![*k, *g]))
        .collect()
}

#[test]
fn arm_rows_with_reuse_equal_fresh_rows() {
    let scenario = root().join("scenarios/paper-arm.toml");
    let common = [
        "sim.duration=0.3",
        "controller.horizon=0.3",
        "controller.sample_time=0.01",
    ];
    let truth = [
        "truth.payload.mass=uniform(0,0.2)",
        "truth.link_mass_scale=normal(1,0.05)",
    ];
    let sets = [
        Set {
            points: kinds(
                &[
                    "controller.kind=\"sdre\"",
                    "controller.kind=\"sddre\"",
                    "controller.kind=\"lqr\"",
                    "controller.kind=\"dlqr\"",
                    "controller.kind=\"dsdre\"",
                    "controller.kind=\"pd-gravity\"",
                    "controller.kind=\"computed-torque\"",
                ],
                &[
                    "controller.gravity_compensation=true",
                    "controller.gravity_compensation=false",
                ],
            ),
            sample: &truth,
            samples: 3,
        },
        // the controller changes with every sample (R), between runs that reuse one
        Set {
            points: vec![
                vec!["controller.kind=\"sdre\""],
                vec!["controller.kind=\"sddre\""],
                vec!["controller.kind=\"sdre\"", "controller.R=0.1"],
            ],
            sample: &["controller.R=uniform(0.05,0.2)", truth[0]],
            samples: 3,
        },
        Set {
            points: vec![vec!["controller.kind=\"sdre\""]],
            sample: &truth,
            samples: 4,
        },
    ];
    let mut fresh = Reuse::fresh();
    let mut reuse = Reuse::new();
    let a = rows(&scenario, &common, &sets, &mut fresh);
    let b = rows(&scenario, &common, &sets, &mut reuse);
    assert_same(&a, &b);
    assert!(a.iter().all(|r| r[8].is_empty()), "every run completes");
    let (f, r) = (fresh.stats(), reuse.stats());
    assert_eq!(f.urdf_parses, a.len());
    assert_eq!(r.urdf_parses, 1, "one parse for every run of the worker");
    assert!(r.model_builds <= 2, "{r:?}");
    assert_eq!(f.controller_reuses, 0);
    // every run builds or reuses a controller and a probe (those with a hold period)
    assert!(r.controller_reuses > r.controller_builds, "{r:?}");
    assert_eq!(
        r.controller_builds + r.controller_reuses,
        f.controller_builds,
        "{r:?} {f:?}"
    );
}

#[test]
fn vehicle_rows_with_reuse_equal_fresh_rows() {
    let scenario = root().join("scenarios/paper-hexacopter.toml");
    let common = ["sim.duration=0.6", "controller.horizon=0.6"];
    let sets = [
        Set {
            points: vec![
                vec!["controller.kind=\"dsdre\""],
                vec!["controller.kind=\"sdre\""],
                vec!["controller.kind=\"lqr\""],
                vec![
                    "controller.kind=\"dsdre\"",
                    "controller.gravity_compensation=false",
                ],
            ],
            sample: &[
                "truth.mass_scale=uniform(0.95,1.05)",
                "truth.thrust_coefficient_scale=normal(1,0.02)",
            ],
            samples: 3,
        },
        Set {
            points: vec![vec!["controller.kind=\"sdre\""]],
            sample: &[
                "controller.R=uniform(0.5,2)",
                "truth.mass_scale=uniform(0.95,1.05)",
            ],
            samples: 3,
        },
    ];
    let mut fresh = Reuse::fresh();
    let mut reuse = Reuse::new();
    let a = rows(&scenario, &common, &sets, &mut fresh);
    let b = rows(&scenario, &common, &sets, &mut reuse);
    assert_same(&a, &b);
    assert!(a.iter().all(|r| r[8].is_empty()), "every run completes");
    let r = reuse.stats();
    assert!(r.controller_reuses > r.controller_builds, "{r:?}");
}

fn cli(out: &Path, extra: &[&str]) -> Vec<Vec<String>> {
    let mut args: Vec<String> = [
        "sweep",
        root().join("scenarios/paper-arm.toml").to_str().unwrap(),
        "--set",
        "sim.duration=0.3",
        "--param",
        "controller.kind=\"sdre\",\"lqr\"",
        "--sample",
        "truth.payload.mass=uniform(0,0.2)",
        "--samples",
        "6",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    let st = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(&args)
        .status()
        .unwrap();
    assert!(st.success());
    let mut r = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let wall = r
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == "wall_s")
        .unwrap();
    r.records()
        .map(|x| {
            let mut v: Vec<String> = x.unwrap().iter().map(str::to_string).collect();
            v.remove(wall);
            v
        })
        .collect()
}

#[test]
fn sweep_csv_with_reuse_equals_no_reuse() {
    let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep_reuse");
    let _ = std::fs::remove_dir_all(&base);
    let a = cli(&base.join("fresh"), &["--no-reuse", "--jobs", "1"]);
    let b = cli(&base.join("reuse"), &["--jobs", "2"]);
    assert_eq!(a.len(), 12);
    assert_eq!(a, b);
}
