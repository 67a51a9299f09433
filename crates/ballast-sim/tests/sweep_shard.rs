//! Issue 17: `ballast sweep --shard I/N` then `ballast sweep-merge` gives what the unsharded
//! sweep gives — `sweep.csv` equal on every column but `wall_s`, `sweep_summary.json` equal but
//! for its timing fields — for a grid sweep and for a sampled one whose shard boundaries fall
//! inside grid points; bad shards and mismatched, duplicate or missing parts are one-line
//! errors with exit status 2 and nothing written.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ballast<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Exit 2 and a single `error: ...` line on stderr containing `frag`.
fn refused(o: &Output, frag: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(frag),
        "{frag}: {err}"
    );
}

/// `ballast sweep` of the paper arm (0.3 s runs) with `axes`, into `out`, then `extra`.
fn sweep_args(axes: &[&str], out: &Path, extra: &[&str]) -> Vec<String> {
    let scen = root().join("scenarios/paper-arm.toml");
    let mut a: Vec<String> = vec![
        "sweep".into(),
        scen.to_str().unwrap().into(),
        "--set".into(),
        "sim.duration=0.3".into(),
        "--set".into(),
        "controller.horizon=0.3".into(),
        "--quiet".into(),
        "--jobs".into(),
        "1".into(),
        "--out".into(),
        out.to_str().unwrap().into(),
    ];
    a.extend(axes.iter().chain(extra).map(|s| s.to_string()));
    a
}

type Table = (Vec<String>, Vec<Vec<String>>);

fn read_csv(p: &Path) -> Table {
    let mut r = csv::Reader::from_path(p).unwrap();
    let h = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (h, rows)
}

fn same_but_wall(a: &Table, b: &Table) {
    assert_eq!(a.0, b.0);
    assert_eq!(a.1.len(), b.1.len());
    let wall = a.0.iter().position(|c| c == "wall_s").unwrap();
    for (k, (x, y)) in a.1.iter().zip(&b.1).enumerate() {
        for (i, (u, v)) in x.iter().zip(y).enumerate() {
            if i != wall {
                assert_eq!(u, v, "row {k} column {}", a.0[i]);
            }
        }
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep_summary.json")).unwrap())
            .unwrap();
    for k in ["wall_s", "runs_per_s", "jobs"] {
        v.as_object_mut().unwrap().remove(k).unwrap();
    }
    v
}

/// The single run in `base/single`, shards 0/3, 1/3, 2/3 into `base/parts`, merged (parts given
/// out of order) into `base/merged`; checks they agree and returns the parts.
fn shard_and_merge(base: &Path, axes: &[&str], extra: &[&str]) -> Vec<PathBuf> {
    let _ = std::fs::remove_dir_all(base);
    let single = base.join("single");
    let parts = base.join("parts");
    let merged = base.join("merged");
    ok(&ballast(&sweep_args(axes, &single, extra)));
    for i in 0..3 {
        let mut a = sweep_args(axes, &parts, extra);
        a.extend(["--shard".into(), format!("{i}/3")]);
        ok(&ballast(&a));
    }
    let files: Vec<PathBuf> = [2, 0, 1]
        .iter()
        .map(|i| parts.join(format!("sweep.part-{i}-of-3.csv")))
        .collect();
    let mut m = vec!["sweep-merge"];
    m.extend(files.iter().map(|p| p.to_str().unwrap()));
    m.extend(["--out", merged.to_str().unwrap()]);
    ok(&ballast(&m));
    let (a, b) = (
        read_csv(&single.join("sweep.csv")),
        read_csv(&merged.join("sweep.csv")),
    );
    same_but_wall(&a, &b);
    assert_eq!(summary(&single), summary(&merged));
    // Only the parts are in the parts directory (no staging left behind).
    let mut names: Vec<String> = std::fs::read_dir(&parts)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        (0..3)
            .map(|i| format!("sweep.part-{i}-of-3.csv"))
            .collect::<Vec<_>>()
    );
    files
}

#[test]
fn grid_sweep_sharded_and_merged_equals_the_single_run() {
    let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep_shard_grid");
    // 2 x 2 = 4 runs over 3 shards: 2, 1, 1.
    let files = shard_and_merge(
        &base,
        &[
            "--param",
            "controller.kind=\"lqr\",\"sdre\"",
            "--param",
            "controller.gravity_compensation=true,false",
        ],
        &[],
    );
    let t = read_csv(&base.join("merged/sweep.csv"));
    assert_eq!(t.1.len(), 4);
    assert_eq!(
        t.0[..2],
        ["controller.kind", "controller.gravity_compensation"]
    );
    // Bad input: refused with one line, nothing merged.
    let out = base.join("bad");
    let o = |f: &[&Path]| {
        let mut m = vec!["sweep-merge"];
        m.extend(f.iter().map(|p| p.to_str().unwrap()));
        m.extend(["--out", out.to_str().unwrap()]);
        ballast(&m)
    };
    refused(&o(&[&files[0], &files[1]]), "missing 1 of 3 shards: 1");
    refused(
        &o(&[&files[0], &files[0], &files[1], &files[2]]),
        "given twice",
    );
    // A part of another grid (different axis values) is refused naming the grid.
    let other = base.join("other");
    let mut a = sweep_args(
        &[
            "--param",
            "controller.kind=\"lqr\",\"sdre\"",
            "--param",
            "controller.gravity_compensation=false,true",
        ],
        &other,
        &[],
    );
    a.extend(["--shard".into(), "1/3".into()]);
    ok(&ballast(&a));
    let foreign = other.join("sweep.part-1-of-3.csv");
    refused(&o(&[&files[1], &files[2], &foreign]), "grid (--param)");
    // A truncated part.
    let cut = base.join("cut.csv");
    let text = std::fs::read_to_string(&files[2]).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&cut, lines[..lines.len() - 1].join("\n") + "\n").unwrap();
    refused(&o(&[&files[0], &files[1], &cut]), "truncated");
    // A CSV that is not a part.
    refused(&o(&[&base.join("merged/sweep.csv")]), "not a sweep part");
    assert!(!out.exists(), "nothing written for refused merges");
    // Shard arguments out of range: refused before anything runs or is written.
    for (s, frag) in [
        ("3/3", "0..3"),
        ("0/0", "at least 1"),
        ("x", "expected I/N"),
    ] {
        let d = base.join(format!("badshard-{}", s.replace('/', "-")));
        let mut a = sweep_args(&["--param", "controller.kind=\"lqr\""], &d, &[]);
        a.extend(["--shard".into(), s.into()]);
        refused(&ballast(&a), frag);
        assert!(!d.exists(), "{s}: nothing written");
    }
}

#[test]
fn sampled_sweep_sharded_and_merged_equals_the_single_run() {
    let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep_shard_sample");
    // 2 points x 4 samples = 8 runs over 3 shards: 3, 3, 2 (shard 1 spans both points).
    let sample = [
        "--sample",
        "truth.payload.mass=uniform(0,0.3)",
        "--sample",
        "truth.link_mass_scale=normal(1,0.05)",
        "--samples",
        "4",
    ];
    let mut extra = sample.to_vec();
    extra.extend(["--seed", "11"]);
    let files = shard_and_merge(
        &base,
        &["--param", "controller.kind=\"lqr\",\"sdre\""],
        &extra,
    );
    let t = read_csv(&base.join("merged/sweep.csv"));
    let run = t.0.iter().position(|c| c == "run").unwrap();
    let runs: Vec<&str> = t.1.iter().map(|r| r[run].as_str()).collect();
    assert_eq!(runs, ["0", "1", "2", "3", "4", "5", "6", "7"]);
    // The error-distribution figure (a box per controller), drawn by the run and the merge.
    for d in ["single", "merged"] {
        for ext in ["png", "svg"] {
            let f = base.join(d).join(format!("sweep_errors.{ext}"));
            assert!(
                std::fs::metadata(&f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
    }
    // A part drawn with another seed is refused naming the seed.
    let other = base.join("seed12");
    let mut extra12 = sample.to_vec();
    extra12.extend(["--seed", "12", "--shard", "2/3"]);
    ok(&ballast(&sweep_args(
        &["--param", "controller.kind=\"lqr\",\"sdre\""],
        &other,
        &extra12,
    )));
    let out = base.join("bad");
    let o = ballast(&[
        "sweep-merge",
        files[1].to_str().unwrap(),
        files[2].to_str().unwrap(),
        other.join("sweep.part-2-of-3.csv").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    refused(&o, "seed");
    assert!(!out.exists());
}
