//! The hostile-input corpus (`tests/hostile/cases.toml`, see `tests/hostile/README.md`), run
//! through the `ballast` binary. For every case: the exit status (0, 1 or 2), a first stderr
//! line `error: …` naming the key or file, no panic, finished within 10 s and 1 GiB of address
//! space (a wall-clock guard kills the child; `prlimit --as` bounds its memory — bounds, not
//! timing assertions), no file outside the output directory, no staging directory left.
//! Cases run in parallel threads. Plus: a failing `compare` or `sweep` leaves its output
//! directory as it was.
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use toml::{Table, Value};

const WALL: Duration = Duration::from_secs(10);
const MEMORY_BYTES: u64 = 1 << 30;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn corpus() -> PathBuf {
    root().join("tests/hostile")
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("hostile-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every path below `d` (relative), directories included.
fn tree(d: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&p) else {
            continue;
        };
        for e in rd.flatten() {
            let path = e.path();
            out.insert(path.strip_prefix(d).unwrap().to_path_buf());
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                stack.push(path);
            }
        }
    }
    out
}

/// Sets the dotted `key` of `t` to the TOML literal `val` (`None`: removes it).
fn edit(t: &mut Table, key: &str, val: Option<&str>) {
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = t;
    for p in &parts[..parts.len() - 1] {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()))
            .as_table_mut()
            .unwrap();
    }
    let last = parts[parts.len() - 1];
    match val {
        None => {
            cur.remove(last);
        }
        Some(v) => {
            let parsed: Table = toml::from_str(&format!("v = {v}"))
                .unwrap_or_else(|e| panic!("corpus value {v:?} of {key}: {e}"));
            cur.insert(last.to_string(), parsed["v"].clone());
        }
    }
}

fn placeholders(s: &str) -> String {
    let models = root().join("models").canonicalize().unwrap();
    s.replace("@MODELS@", models.to_str().unwrap()).replace(
        "@VEHICLE@",
        models.join("hexacopter.toml").to_str().unwrap(),
    )
}

/// One case, expanded from the manifest.
#[derive(Clone, Debug)]
struct Case {
    name: String,
    args: Vec<String>,
    /// Scenario text written to `@SCEN`.
    scenario: Option<String>,
    /// Text written to `@INPUT`.
    input: Option<String>,
    /// Text on stdin.
    stdin: Option<String>,
    /// A file redirected to stdin.
    stdin_file: Option<String>,
    /// Preparation: `out_file` (a file where @OUT goes), `fifo` (@TMP/fifo), `out_exists`.
    prepare: Vec<String>,
    exit: i32,
    mention: Vec<String>,
}

fn strings(v: Option<&Value>) -> Vec<String> {
    match v {
        None => vec![],
        Some(Value::String(s)) => vec![s.clone()],
        Some(Value::Array(a)) => a
            .iter()
            .map(|x| x.as_str().expect("strings").to_string())
            .collect(),
        Some(o) => panic!("expected strings, got {o}"),
    }
}

/// The scenario text of a case: a base fixture with `set` (TOML literals), `remove`, `append`,
/// or a verbatim `text`.
fn scenario_of(c: &Table) -> Option<String> {
    if let Some(t) = c.get("text").and_then(Value::as_str) {
        return Some(placeholders(t));
    }
    let base = c.get("scenario").and_then(Value::as_str)?;
    let text = std::fs::read_to_string(corpus().join(format!("{base}.toml"))).unwrap();
    let mut t: Table = toml::from_str(&placeholders(&text)).unwrap();
    if let Some(Value::Table(set)) = c.get("set") {
        for (k, v) in set {
            edit(
                &mut t,
                k,
                Some(v.as_str().expect("set values are TOML literals")),
            );
        }
    }
    for k in strings(c.get("remove")) {
        edit(&mut t, &k, None);
    }
    let mut s = toml::to_string(&t).unwrap();
    if let Some(a) = c.get("append").and_then(Value::as_str) {
        s.push('\n');
        s.push_str(a);
    }
    if let Some(n) = c.get("pad").and_then(Value::as_integer) {
        let pad = " \n".repeat(n as usize / 2);
        s = format!("{pad}{s}{pad}");
    }
    Some(s)
}

fn input_of(c: &Table) -> Option<String> {
    let mut s = match (c.get("input"), c.get("input_file")) {
        (Some(Value::String(s)), _) => placeholders(s),
        (_, Some(Value::String(f))) => std::fs::read_to_string(corpus().join(f)).unwrap(),
        _ => return None,
    };
    if let Some(n) = c.get("pad").and_then(Value::as_integer) {
        let pad = " \n\t".repeat(n as usize / 3);
        s = format!("{pad}{s}{pad}");
    }
    if let Some(n) = c.get("repeat").and_then(Value::as_integer) {
        // `[` + n copies of `item,` + last `]`: a long JSON array
        let item = c["repeat_item"].as_str().unwrap();
        let mut big = String::with_capacity(item.len() * n as usize + 2);
        big.push('[');
        for i in 0..n {
            if i > 0 {
                big.push(',');
            }
            big.push_str(item);
        }
        big.push(']');
        s = s.replace("@REPEAT@", &big);
    }
    Some(s)
}

fn load() -> Vec<Case> {
    let text = std::fs::read_to_string(corpus().join("cases.toml")).unwrap();
    let m: Table = toml::from_str(&text).unwrap();
    let mut cases = Vec::new();
    let one = |c: &Table, name: String, scenario: Option<String>, mention: Vec<String>| Case {
        name,
        args: strings(c.get("args")),
        scenario,
        input: input_of(c),
        stdin: c.get("stdin").and_then(Value::as_str).map(placeholders),
        stdin_file: c
            .get("stdin_file")
            .and_then(Value::as_str)
            .map(String::from),
        prepare: strings(c.get("prepare")),
        exit: c["exit"].as_integer().unwrap() as i32,
        mention,
    };
    for c in m["case"].as_array().unwrap() {
        let c = c.as_table().unwrap();
        cases.push(one(
            c,
            c["name"].as_str().unwrap().to_string(),
            scenario_of(c),
            strings(c.get("mention")),
        ));
    }
    // families: every key of `keys` set to every value of `values`
    for f in m["family"].as_array().unwrap() {
        let f = f.as_table().unwrap();
        for key in strings(f.get("keys")) {
            for val in strings(f.get("values")) {
                let mut c = f.clone();
                let mut set = Table::new();
                set.insert(key.clone(), Value::String(val.clone()));
                c.insert("set".into(), Value::Table(set));
                let mut mention = strings(f.get("mention"));
                if mention.is_empty() {
                    mention.push(key.clone());
                }
                let name = format!("{}:{key}={val}", f["name"].as_str().unwrap());
                cases.push(one(&c, name, scenario_of(&c), mention));
            }
        }
    }
    cases
}

/// `1,2,...,n`.
fn seq(n: usize) -> String {
    (1..=n).map(|i| i.to_string()).collect::<Vec<_>>().join(",")
}

/// Runs one case; `Err` says what is wrong.
fn run_case(c: &Case, bin: &Path) -> Result<(), String> {
    let dir = scratch(
        &c.name
            .replace(['/', ':', '=', '"', ' ', '[', ']', ','], "_"),
    );
    let out = dir.join("out");
    let sub = |s: &str| {
        s.replace("@SCEN", dir.join("scen.toml").to_str().unwrap())
            .replace("@INPUT", dir.join("input.json").to_str().unwrap())
            .replace("@OUT", out.to_str().unwrap())
            .replace("@TMP", dir.to_str().unwrap())
            .replace("@DATA", corpus().to_str().unwrap())
            .replace("@MODELS", root().join("models").to_str().unwrap())
            .replace("@SEQ100", &seq(100))
            .replace("@SEQ", &seq(101))
    };
    if let Some(s) = &c.scenario {
        std::fs::write(dir.join("scen.toml"), sub(s)).unwrap();
    }
    if let Some(s) = &c.input {
        std::fs::write(dir.join("input.json"), s).unwrap();
    }
    for p in &c.prepare {
        match p.as_str() {
            "out_file" => std::fs::write(&out, "not a directory").unwrap(),
            "out_exists" => {
                std::fs::create_dir_all(&out).unwrap();
                std::fs::write(out.join("keep.txt"), "old").unwrap();
            }
            "fifo" => {
                let st = Command::new("mkfifo")
                    .arg(dir.join("fifo"))
                    .status()
                    .unwrap();
                assert!(st.success());
            }
            other => panic!("unknown prepare {other}"),
        }
    }
    let before = tree(&dir);
    let out_before = tree(&out);
    let mut cmd = Command::new("prlimit");
    cmd.arg(format!("--as={MEMORY_BYTES}"))
        .arg("--")
        .arg(bin)
        .args(c.args.iter().map(|a| sub(a)))
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    match (&c.stdin, &c.stdin_file) {
        (Some(_), _) => cmd.stdin(Stdio::piped()),
        (_, Some(f)) => cmd.stdin(std::fs::File::open(sub(f)).unwrap()),
        _ => cmd.stdin(Stdio::null()),
    };
    let mut child = cmd.spawn().map_err(|e| format!("spawn: {e}"))?;
    if let Some(s) = &c.stdin {
        use std::io::Write;
        let mut w = child.stdin.take().unwrap();
        let s = s.clone();
        // a writer thread: the child may refuse stdin early and close it
        std::thread::spawn(move || {
            let _ = w.write_all(s.as_bytes());
        });
    }
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        use std::io::Read;
        let _ = stderr.read_to_end(&mut s);
        s
    });
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if t0.elapsed() > WALL {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("not finished within {WALL:?} (killed)"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = String::from_utf8_lossy(&reader.join().unwrap()).into_owned();
    let code = status.code().unwrap_or(-1);
    let first = err
        .lines()
        .find(|l| {
            !l.starts_with("warning: ")
                && !l.starts_with("validating: ")
                && !l.starts_with("progress: ")
        })
        .unwrap_or("");
    if err.contains("panicked") || code == 101 {
        return Err(format!("panic: {err}"));
    }
    if code != c.exit {
        return Err(format!("exit {code}, expected {}: {err}", c.exit));
    }
    if code != 0 {
        let line0 = err.lines().next().unwrap_or("");
        if !line0.starts_with("error: ") {
            return Err(format!("first stderr line is not `error: …`: {err}"));
        }
        for m in &c.mention {
            if !first.contains(&sub(m)) {
                return Err(format!("first error line does not name {m:?}: {first}"));
            }
        }
    }
    // nothing outside the output directory (results/ in the working directory without --out)
    let outside: Vec<_> = tree(&dir)
        .difference(&before)
        .filter(|p| !p.starts_with("out") && !p.starts_with("results"))
        .cloned()
        .collect();
    if !outside.is_empty() {
        return Err(format!("files outside the output directory: {outside:?}"));
    }
    if let Some(p) = tree(&dir)
        .iter()
        .find(|p| p.to_string_lossy().contains(".partial-"))
    {
        return Err(format!("staging directory left: {}", p.display()));
    }
    // a refused command leaves the output directory as it was
    if code == 2 && tree(&out) != out_before {
        return Err(format!(
            "refused, but the output directory changed: {:?} -> {:?}",
            out_before,
            tree(&out)
        ));
    }
    if code == 2 && tree(&dir).iter().any(|p| p.starts_with("results")) {
        return Err("refused, but results/ was created".into());
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

#[test]
fn hostile_corpus() {
    let cases = load();
    assert!(cases.len() >= 150, "corpus has {} cases", cases.len());
    let names: BTreeSet<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    for cmd in ["run", "compare", "sweep", "riccati", "dynamics", "repro"] {
        assert!(
            cases
                .iter()
                .any(|c| c.args.first().map(String::as_str) == Some(cmd)),
            "no case for {cmd}"
        );
    }
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_ballast"));
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(c) = cases.get(i) else { break };
                if let Err(e) = run_case(c, &bin) {
                    failures.lock().unwrap().push(format!("{}: {e}", c.name));
                }
            });
        }
    });
    let f = failures.into_inner().unwrap();
    assert!(
        f.is_empty(),
        "{} of {} cases failed:\n{}",
        f.len(),
        cases.len(),
        f.join("\n")
    );
}

/// `compare` and `sweep` failing (a controller the scenario cannot build, a grid point with an
/// unknown key) leave an existing output directory byte for byte as it was, and create none.
#[test]
fn failing_compare_or_sweep_leaves_the_output_directory_as_it_was() {
    let bin = env!("CARGO_BIN_EXE_ballast");
    let dir = scratch("as-it-was");
    let text = placeholders(&std::fs::read_to_string(corpus().join("arm.toml")).unwrap());
    let scen = dir.join("arm.toml");
    std::fs::write(&scen, text).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("run.csv"), "old content").unwrap();
    std::fs::write(out.join("lqr_gc.csv"), "old lqr").unwrap();
    let snapshot = |d: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        tree(d)
            .into_iter()
            .map(|p| {
                let full = d.join(&p);
                (p, std::fs::read(&full).unwrap_or_default())
            })
            .collect()
    };
    let before = snapshot(&out);
    for args in [
        vec!["compare", "--controllers", "lqr,mpc"],
        vec!["compare", "--controllers", "lqr,dsdre"], // dsdre needs steps or sample_time
        vec![
            "sweep",
            "--param",
            "controller.R=0.1,1",
            "--param",
            "sim.bogus=1,2",
        ],
        vec!["sweep", "--param", "sim.duration=0.05,-1"],
    ] {
        let o = Command::new(bin)
            .args(&args[..1])
            .arg(&scen)
            .args(&args[1..])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert_eq!(
            snapshot(&out),
            before,
            "{args:?} changed the output directory"
        );
        // and no directory is created when there was none
        let fresh = dir.join("fresh/deeper");
        let o = Command::new(bin)
            .args(&args[..1])
            .arg(&scen)
            .args(&args[1..])
            .arg("--out")
            .arg(&fresh)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        assert!(
            !dir.join("fresh").exists(),
            "{args:?} created its directory"
        );
    }
    // the same directory after a successful compare holds the new files and the old ones
    let o = Command::new(bin)
        .arg("compare")
        .arg(&scen)
        .args(["--controllers", "lqr", "--no-figures", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(out.join("run.csv")).unwrap(), b"old content");
    assert_ne!(std::fs::read(out.join("lqr_gc.csv")).unwrap(), b"old lqr");
    assert!(!tree(&out)
        .iter()
        .any(|p| p.to_string_lossy().contains(".partial-")));
    let _ = std::fs::remove_dir_all(&dir);
}
