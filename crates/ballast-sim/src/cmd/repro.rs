//! `ballast repro [--out DIR] [--json]`: the paper's two simulations, with and without gravity
//! compensation, a table against the paper, figures and CSVs.
use super::{failed, refused};
use ballast_sim::limits::Work;
use ballast_sim::output::OutDir;
use ballast_sim::paper::{
    paper_scenario, repo_root, reported, run_arm, run_hexa, run_hexa_unrotated, ArmResult,
    HexaResult, ARM_SCENARIO, HEXA_SCENARIO,
};
use ballast_sim::report::write_run;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Reproduce the paper's Section 5 (arm with finite-horizon SDDRE, hexacopter with discrete
/// finite-horizon SDRE), each with and without gravity compensation.
#[derive(clap::Args)]
#[command(
    after_help = "Writes <DIR>/{arm,arm_no_gc,hexacopter,hexacopter_no_gc,hexacopter_paper_band,\
hexacopter_unrotated}.csv, the figures \
<DIR>/arm_*.{png,svg} (paper Figs 4-6) and <DIR>/hexacopter_*.{png,svg} (Figs 9-12), and \
<DIR>/repro.json. Exit 0 when the runs completed as designed (the runs without gravity \
compensation are expected to miss or fail)."
)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "results/repro")]
    pub out: PathBuf,
    /// Print only JSON on stdout (the table goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Override a key of both paper scenarios' [sim] table, e.g. `--set sim.step=0.0005`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Serialize)]
struct Repro {
    arm: ArmResult,
    hexacopter: HexaResult,
    arm_no_gc: ArmResult,
    hexacopter_no_gc: HexaResult,
    /// Extra: the gravity-compensated hexacopter with the vehicle file's rotor band.
    hexacopter_paper_band: HexaResult,
    /// Extra: the paper's own simulation as Fig. 12 reads it (hover/SDC model flown by the
    /// command, rotor speeds by eq. 43 with the world force unrotated).
    hexacopter_unrotated: HexaResult,
}

fn f(v: Option<f64>, p: usize) -> String {
    v.map_or("null".into(), |x| format!("{x:.p$}"))
}

fn vecs(v: &Option<Vec<f64>>, p: usize) -> String {
    match v {
        None => "null".into(),
        Some(v) => {
            let s: Vec<String> = v.iter().map(|x| format!("{x:.p$}")).collect();
            format!("[{}]", s.join(", "))
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let root = repo_root();
    // The overrides and budgets are checked on both paper scenarios before any run, and the
    // output directory prepared (files are staged in <out>/.partial-<pid>/).
    let lim = super::limits();
    let (mut steps, mut rows) = (0u128, 0u128);
    for (text, name) in [(ARM_SCENARIO, "arm"), (HEXA_SCENARIO, "hexacopter")] {
        let s = paper_scenario(text, name, &root, &args.set).map_err(refused)?;
        let w = Work::of(&s);
        w.check(&s, &lim).map_err(refused)?;
        // arm: 2 runs; hexacopter: 4 runs
        let k = if name == "arm" { 2 } else { 4 };
        steps = steps.saturating_add(w.steps * k);
        rows = rows.saturating_add(w.rows * k);
    }
    lim.check("steps", "--set", "the six paper runs", steps)
        .map_err(refused)?;
    lim.check("rows", "--set", "recording the six paper runs", rows)
        .map_err(refused)?;
    let out_dir = OutDir::prepare(&args.out).map_err(refused)?;
    let t0 = std::time::Instant::now();
    // The runs are independent: run them on the rayon pool (one core: sequential).
    let mut band = args.set.clone();
    band.push("plant.rotor_limits_rpm=\"vehicle\"".into());
    let ((arm, arm_no), ((hexa, hexa_no), (hexa_band, hexa_unrot))) = rayon::join(
        || {
            rayon::join(
                || run_arm(&root, true, &args.set),
                || run_arm(&root, false, &args.set),
            )
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || run_hexa(&root, true, &args.set),
                        || run_hexa(&root, false, &args.set),
                    )
                },
                || {
                    rayon::join(
                        || run_hexa(&root, true, &band),
                        || run_hexa_unrotated(&root, &args.set),
                    )
                },
            )
        },
    );
    let sim_wall = t0.elapsed().as_secs_f64();
    let mut files = 0usize;
    for (name, run, figs) in [
        ("arm", &arm.run, true),
        ("arm_no_gc", &arm_no.run, false),
        ("hexacopter", &hexa.run, true),
        ("hexacopter_no_gc", &hexa_no.run, false),
        ("hexacopter_paper_band", &hexa_band.run, true),
        ("hexacopter_unrotated", &hexa_unrot.run, true),
    ] {
        if let Some((setup, out)) = run {
            let title = match name {
                "arm" => "Arm, SDDRE + gravity compensation",
                "arm_no_gc" => "Arm, SDDRE without gravity compensation",
                "hexacopter" => "Hexacopter, discrete SDRE + gravity compensation",
                "hexacopter_paper_band" => "Hexacopter, rotors clipped to [2700.8, 2970] rpm",
                "hexacopter_unrotated" => "Hexacopter, hover model, eq. 43 unrotated",
                _ => "Hexacopter, discrete SDRE without gravity compensation",
            };
            files += write_run(
                out_dir.staging(),
                name,
                title,
                setup,
                out,
                figs && !args.no_figures,
            )
            .map_err(failed)?
            .len();
        }
    }
    let rep = Repro {
        arm: arm.result,
        hexacopter: hexa.result,
        arm_no_gc: arm_no.result,
        hexacopter_no_gc: hexa_no.result,
        hexacopter_paper_band: hexa_band.result,
        hexacopter_unrotated: hexa_unrot.result,
    };
    let json = serde_json::to_string_pretty(&rep).map_err(failed)?;
    out_dir
        .write("repro.json", json.as_bytes())
        .map_err(failed)?;
    out_dir.commit().map_err(failed)?;

    let mut t = String::new();
    let a = &rep.arm;
    let h = &rep.hexacopter;
    let _ = writeln!(
        t,
        "Ballast repro vs Nekoo, Acosta & Ollero (2022), Section 5"
    );
    let _ = writeln!(t, "{:<44} {:>22} {:>22}", "quantity", "ours", "paper");
    let row = |t: &mut String, q: &str, o: String, p: &str| {
        let _ = writeln!(t, "{q:<44} {o:>22} {p:>22}");
    };
    row(
        &mut t,
        "arm: ee error to FK(x_des) [mm]",
        f(a.ee_error_mm, 5),
        &format!("{}", reported::ARM_EE_ERROR_MM),
    );
    row(
        &mut t,
        "arm: ee error to printed B [mm]",
        f(a.ee_error_to_point_mm, 4),
        "-",
    );
    row(
        &mut t,
        "arm: final torque [N m]",
        vecs(&a.final_torque, 4),
        "[0, g2, g3]",
    );
    row(
        &mut t,
        "arm: g(q_des) [N m]",
        vecs(&a.gravity_at_target, 4),
        "-",
    );
    row(
        &mut t,
        "arm: peak |torque| [N m]",
        vecs(&a.peak_torque, 2),
        "-",
    );
    row(
        &mut t,
        "arm, no GC: ee error [mm]",
        f(rep.arm_no_gc.ee_error_mm, 1),
        "fails to hold",
    );
    row(
        &mut t,
        "hexa: position error [mm]",
        f(h.position_error_mm, 2),
        &format!("{}", reported::HEXA_POSITION_ERROR_MM),
    );
    row(
        &mut t,
        "hexa: hover speed [rpm]",
        f(h.hover_rpm, 1),
        &format!("~{}", reported::HOVER_RPM),
    );
    row(
        &mut t,
        "hexa: rotor band [rpm]",
        format!("[{}, {}]", f(h.rotor_rpm_min, 1), f(h.rotor_rpm_max, 1)),
        &format!("[{}, {}]", reported::RPM_BAND[0], reported::RPM_BAND[1]),
    );
    row(
        &mut t,
        "hexa: saturated control steps",
        format!(
            "{} / {}",
            h.saturated_steps.unwrap_or(0),
            h.control_steps.unwrap_or(0)
        ),
        "-",
    );
    row(
        &mut t,
        "hexa: final rotor speeds [rpm]",
        vecs(&h.final_rotor_rpm, 0),
        "not similar",
    );
    let hu = &rep.hexacopter_unrotated;
    row(
        &mut t,
        "hexa, paper's reading: position error [mm]",
        f(hu.position_error_mm, 2),
        &format!("{}", reported::HEXA_POSITION_ERROR_MM),
    );
    row(
        &mut t,
        "hexa, paper's reading: rotor band [rpm]",
        format!("[{}, {}]", f(hu.rotor_rpm_min, 1), f(hu.rotor_rpm_max, 1)),
        &format!("[{}, {}]", reported::RPM_BAND[0], reported::RPM_BAND[1]),
    );
    row(
        &mut t,
        "hexa, paper's reading: final speeds [rpm]",
        vecs(&hu.final_rotor_rpm, 0),
        &format!("~{}", reported::HOVER_RPM),
    );
    let hn = &rep.hexacopter_no_gc;
    row(
        &mut t,
        "hexa, no GC: first negative omega^2 [s]",
        format!(
            "{} rotors {:?}",
            f(hn.negative_omega_sq_time_s, 3),
            hn.negative_omega_sq_rotors
        ),
        "eq. 43 fails",
    );
    row(
        &mut t,
        "hexa, no GC: final altitude z [m]",
        f(hn.final_z_m, 3),
        "-",
    );
    for (name, fl) in [
        ("arm", &rep.arm.failure),
        ("arm_no_gc", &rep.arm_no_gc.failure),
        ("hexacopter", &rep.hexacopter.failure),
        ("hexacopter_no_gc", &rep.hexacopter_no_gc.failure),
        ("hexacopter_paper_band", &rep.hexacopter_paper_band.failure),
        ("hexacopter_unrotated", &rep.hexacopter_unrotated.failure),
    ] {
        if let Some(fl) = fl {
            let _ = writeln!(t, "{name}: {fl}");
        }
    }
    let _ = writeln!(
        t,
        "simulations {sim_wall:.3} s, total {:.3} s; {files} files in {}",
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    if args.json {
        eprint!("{t}");
        println!("{json}");
    } else {
        print!("{t}");
    }
    // As designed: both gravity-compensated runs completed; the no-GC runs may miss or fail.
    let ok = rep.arm.failure.is_none() && rep.hexacopter.failure.is_none();
    if !ok {
        eprintln!("error: a gravity-compensated paper run failed (see the table)");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}
