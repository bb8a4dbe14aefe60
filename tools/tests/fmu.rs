//! The packaged FMUs, loaded with fmi-rs: `lvfmu build` (once per test process, into a temp
//! directory), `lvfmu validate`, the exported symbols, and closed loops plant + autopilot with
//! Gauss-Seidel coupling compared with the reference crate's sampled loop
//! (`lv_reference::sim::simulate_sampled`).
//!
//! Master (one communication step [t, t+h]): read the plant's outputs at t, set them (and
//! Θc(t)) as the autopilot's inputs, read its `delta_c`, step the autopilot, set `delta_c` on
//! the plant, step the plant. Value references are looked up by name in each FMU's
//! modelDescription.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_cosim::master;
use lv_package::fmu_build;
use lv_package::validate;

use fmi_rs::fmi2::builder::FMU2Builder;
use lv_reference::autopilot::Autopilot;
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::guidance::Command;
use lv_reference::integrate::{Dopri5, Tolerances};
use lv_reference::scenario::{self, AutopilotKind as Ap, Run};
use lv_reference::sim::{simulate_sampled, summarize, ClosedLoop, Convergence, Trajectory};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::sync::OnceLock;

/// The registered FMUs' identifiers.
fn ids() -> Vec<&'static str> {
    lv_fmus::FMUS.iter().map(|f| f.id).collect()
}

/// The plant's and one autopilot's identifiers (from the registry).
fn plant_id() -> &'static str {
    lv_fmus::plant().id
}

fn autopilot_id(kind: Ap) -> &'static str {
    lv_fmus::autopilot(kind).unwrap().id
}

/// `lvfmu build --out <tmp>/fmu`, once per test process.
fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lvfmu-fmus");
        let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("build").arg("--out").arg(&dir).output().unwrap();
        assert!(
            out.status.success(),
            "lvfmu build failed ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        for id in ids() {
            assert!(stdout.contains(&format!("{id}.fmu")), "lvfmu build did not report {id}.fmu:\n{stdout}");
        }
        dir
    })
}

fn fmu_path(id: &str) -> PathBuf {
    fmu_dir().join(format!("{id}.fmu"))
}

// ---------------------------------------------------------------------------------------------
// Packaging and validation
// ---------------------------------------------------------------------------------------------

#[test]
fn build_writes_the_documented_layout() {
    for id in ids() {
        let f = std::fs::File::open(fmu_path(id)).unwrap();
        let mut z = zip::ZipArchive::new(f).unwrap();
        let mut names: Vec<String> =
            (0..z.len()).map(|i| z.by_index(i).unwrap().name().unwrap().into_owned()).collect();
        names.sort();
        let want = [
            "binaries/linux64/".to_string() + id + ".so",
            "documentation/index.html".into(),
            "modelDescription.xml".into(),
        ];
        assert_eq!(names, want, "{id}");
        for i in 0..z.len() {
            let e = z.by_index(i).unwrap();
            assert_eq!(e.compression(), zip::CompressionMethod::Deflated, "{id}: {}", e.name().unwrap());
        }
    }
}

#[test]
fn lvfmu_validate_passes_on_all_four() {
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
        .arg("validate")
        .args(ids().into_iter().map(fmu_path))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "lvfmu validate failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for id in ids() {
        assert!(stdout.contains(&format!("{id}.fmu: 0 errors, 0 warnings")), "{id}:\n{stdout}");
    }
}

#[test]
fn lvfmu_validate_fails_on_a_broken_fmu() {
    // A PD binary under the plant's modelDescription: the table check passes (it is the
    // plant's XML), but the binary is missing; and a non-zip file.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lvfmu-broken");
    std::fs::create_dir_all(&dir).unwrap();
    let pd = autopilot_id(Ap::Pd);
    let xml = lv_model_description::to_xml((lv_fmus::plant().model_info)(), "2024-01-01T00:00:00Z")
        .replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    let so = {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu_path(pd)).unwrap()).unwrap();
        let mut f = z.by_name(&fmu_build::binary_entry(pd)).unwrap();
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut b).unwrap();
        b
    };
    let broken = dir.join(format!("{}.fmu", plant_id()));
    {
        use std::io::Write;
        let mut z = zip::ZipWriter::new(std::fs::File::create(&broken).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        z.start_file("modelDescription.xml", o).unwrap();
        z.write_all(xml.as_bytes()).unwrap();
        z.start_file(fmu_build::binary_entry(pd), o).unwrap();
        z.write_all(&so).unwrap();
        z.finish().unwrap();
    }
    let rep = validate::validate_fmu(&broken);
    eprintln!("{rep}");
    let checks: Vec<&str> = rep.diags.iter().filter(|d| d.level == validate::Level::Error).map(|d| d.check).collect();
    for c in ["fmi-version", "model-identifier", "layout", "table", "fmi-rs"] {
        assert!(checks.contains(&c), "no `{c}` error in:\n{rep}");
    }
    let garbage = dir.join("garbage.fmu");
    std::fs::write(&garbage, b"not a zip").unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("validate").arg(&garbage).arg(&broken).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success());
    assert!(stdout.contains("error[zip]: not a zip archive"), "{stdout}");
    assert!(stdout.contains("garbage.fmu: 1 error, 0 warnings"), "{stdout}");
}

#[test]
fn exported_symbols_are_exactly_the_44_fmi2_functions() {
    for id in ids() {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
        let mut f = z.by_name(&fmu_build::binary_entry(id)).unwrap();
        let mut so = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut so).unwrap();
        let exported = validate::exported_symbols(&so).unwrap();
        let want: std::collections::BTreeSet<String> = validate::FMI2_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        assert_eq!(exported, want, "{id}: {:?}", validate::symbol_diff(&exported));
    }
    // The diff names what is wrong; a non-ELF binary is refused.
    let mut some: std::collections::BTreeSet<String> =
        validate::FMI2_FUNCTIONS[1..].iter().map(|s| s.to_string()).collect();
    some.insert("rust_eh_personality".into());
    let (missing, extra) = validate::symbol_diff(&some);
    assert_eq!(missing, ["fmi2GetTypesPlatform"]);
    assert_eq!(extra, ["rust_eh_personality"]);
    assert!(validate::exported_symbols(b"\x7fELF garbage").is_err());
}

/// The FMI 3.0 FMUs of the same `lvfmu build` (both versions by default): `<dir>3`.
fn fmu3_path(id: &str) -> PathBuf {
    fmu_dir().with_file_name("lvfmu-fmus3").join(format!("{id}.fmu"))
}

#[test]
fn fmi3_binaries_export_exactly_the_fmi3_functions() {
    use lv_cosim::fmi_version::FmiVersion;
    let host = lv_cosim::platform::Platform::host().unwrap();
    for id in ids() {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu3_path(id)).unwrap()).unwrap();
        assert!(z.by_name(&FmiVersion::V2.entry(host, id)).is_err(), "{id}: an FMI 2.0 folder in the FMI 3.0 FMU");
        let mut f = z.by_name(&FmiVersion::V3.entry(host, id)).unwrap();
        let mut so = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut so).unwrap();
        let exported = validate::exported_symbols(&so).unwrap();
        let want: std::collections::BTreeSet<String> = lv_fmi3::FMI3_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        assert_eq!(exported, want, "{id}: {:?}", lv_package::binary::symbol_diff_in(&exported, FmiVersion::V3));
    }
    assert!(lv_fmi3::FMI3_FUNCTIONS.len() > 60, "{}", lv_fmi3::FMI3_FUNCTIONS.len());
}

#[test]
fn lvfmu_validate_accepts_the_fmi3_fmus_and_names_what_is_wrong() {
    let paths: Vec<PathBuf> = ids().into_iter().map(fmu3_path).collect();
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("validate").args(&paths).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    for id in ids() {
        assert!(stdout.contains(&format!("{id}.fmu: 0 errors, 0 warnings")), "{id}:\n{stdout}");
    }
    assert!(stdout.contains("binaries/x86_64-linux/lv_pd.so: ELF"), "{stdout}");
    // The FMI 2.0 binary in an FMI 3.0 archive: the symbols and the folder are named.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fmi3-mixed");
    std::fs::create_dir_all(&dir).unwrap();
    let pd = "lv_pd";
    let read = |path: &Path, entry: &str| {
        let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
        let mut f = z.by_name(entry).unwrap();
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut b).unwrap();
        b
    };
    let xml3 = String::from_utf8(read(&fmu3_path(pd), "modelDescription.xml")).unwrap();
    let so2 = read(&fmu_path(pd), &fmu_build::binary_entry(pd));
    let doc = String::from_utf8(read(&fmu3_path(pd), "documentation/index.html")).unwrap();
    let mixed = dir.join(format!("{pd}.fmu"));
    fmu_build::write_fmu(
        &mixed,
        &xml3,
        &[("binaries/x86_64-linux/lv_pd.so".to_string(), &so2), ("binaries/linux64/lv_pd.so".to_string(), &so2)],
        &doc,
    )
    .unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("validate").arg(&mixed).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{stdout}");
    assert!(stdout.contains("error[symbols]") && stdout.contains("FMI 3.0 functions not exported"), "{stdout}");
    assert!(stdout.contains("platform folder `linux64` is not an FMI 3.0 name: use `x86_64-linux`"), "{stdout}");
}

#[test]
fn fmi_rs_validate_finds_nothing() {
    for id in ids() {
        let b = FMU2Builder::new(&fmu_path(id)).unwrap();
        let problems: Vec<String> = b.model_description.validate().into_iter().map(|p| p.message).collect();
        assert!(problems.is_empty(), "{id}: {problems:?}");
        assert_eq!(b.model_description.coSimulation.as_ref().unwrap().modelIdentifier, id);
        let k = fmu_build::known(id).unwrap();
        assert_eq!(b.model_description.guid, lv_model_description::token((k.model_info)()), "{id}");
    }
}

// ---------------------------------------------------------------------------------------------
// A slave with names
// ---------------------------------------------------------------------------------------------

/// The co-simulation master's slave ([`master::Slave`]) of one FMU, a failing call a test
/// failure (with the FMU's log).
struct Slave(RefCell<master::Slave>);

fn ok<T>(r: anyhow::Result<T>) -> T {
    r.unwrap_or_else(|e| panic!("{e:#}"))
}

impl Slave {
    /// Unpacks (its own temp directory) and instantiates a Co-Simulation instance.
    fn new(id: &str, instance: &str) -> Slave {
        Slave(RefCell::new(ok(master::Slave::load(&fmu_path(id), instance))))
    }

    fn set(&self, name: &str, x: f64) {
        ok(self.0.borrow_mut().set(name, x));
    }

    /// A parameter by name, Real or Integer after the modelDescription.
    fn set_param(&self, name: &str, x: f64) {
        ok(self.0.borrow_mut().set_param(name, x));
    }

    fn get(&self, name: &str) -> f64 {
        ok(self.0.borrow_mut().get(name))
    }

    fn init(&self, t_end: f64) {
        ok(self.0.borrow_mut().enter_init(t_end));
    }

    fn exit_init(&self) {
        ok(self.0.borrow_mut().exit_init());
    }

    fn step(&self, t: f64, h: f64) {
        ok(self.0.borrow_mut().do_step(t, h));
    }

    /// fmi2GetFMUstate + serialize, then free.
    fn save(&self) -> Vec<u8> {
        ok(self.0.borrow_mut().save_state())
    }

    /// deserialize + fmi2SetFMUstate, then free.
    fn restore(&self, bytes: &[u8]) {
        ok(self.0.borrow_mut().restore_state(bytes));
    }
}

// ---------------------------------------------------------------------------------------------
// The closed loop
// ---------------------------------------------------------------------------------------------

/// Whether the autopilot FMU of `kind` has an input `delta` (the actuator state).
fn reads_delta(kind: Ap) -> bool {
    use lv_model_description::Causality;
    let info = (lv_fmus::autopilot(kind).unwrap().model_info)();
    info.var_by_name("delta").is_some_and(|v| v.causality == Causality::Input)
}

struct Loop {
    plant: Slave,
    ap: Slave,
    /// The autopilot has an input `delta` (the actuator state).
    reads_delta: bool,
    command: Command,
    /// The run's criterion (what [`Loop::run`] measures its extremes against).
    crit: Convergence,
    h: f64,
    /// Index of the next communication point: t = k·h.
    k: usize,
}

impl Loop {
    /// Instantiates plant + autopilot for a scenario run, sets the parameters and initializes.
    fn new(run: &Run, kind: Ap, h: f64, t_end: f64) -> Loop {
        let plant = Slave::new(plant_id(), "plant");
        let ap = Slave::new(autopilot_id(kind), "autopilot");
        plant.init(t_end);
        ap.init(t_end);
        // The parameters the co-simulation master sets (the registry's), the sampled gain set.
        let gains = Gains::case_study(Variant::Paper);
        for (n, x) in (lv_fmus::plant().parameters)(run, &gains, GainSet::Sampled) {
            plant.set_param(n, x);
        }
        let mut run = run.clone();
        run.autopilot = kind;
        for (n, x) in (lv_fmus::autopilot(kind).unwrap().parameters)(&run, &gains, GainSet::Sampled) {
            ap.set_param(n, x);
        }
        plant.exit_init();
        let lp =
            Loop { plant, ap, reads_delta: reads_delta(kind), command: run.command, crit: run.convergence, h, k: 0 };
        lp.feed_autopilot(0.0);
        lp.ap.exit_init();
        lp
    }

    fn feed_autopilot(&self, t: f64) {
        self.ap.set("theta", self.plant.get("theta"));
        self.ap.set("q", self.plant.get("q"));
        if self.reads_delta {
            self.ap.set("delta", self.plant.get("delta"));
        }
        self.ap.set("theta_c", self.command.theta_c(t));
    }

    fn t(&self) -> f64 {
        self.k as f64 * self.h
    }

    /// Recorded row at the current communication point, in `sim::COLUMNS` order.
    fn row(&self, dc: f64) -> [f64; 11] {
        let t = self.t();
        let p = &self.plant;
        [
            t,
            p.get("theta"),
            p.get("q"),
            p.get("delta"),
            p.get("delta_sat"),
            dc,
            self.command.theta_c(t),
            p.get("u"),
            p.get("w"),
            p.get("G"),
            p.get("mass"),
        ]
    }

    /// One Gauss-Seidel communication step; returns the row of the point it started from.
    fn step(&mut self) -> [f64; 11] {
        let t = self.t();
        self.feed_autopilot(t);
        let dc = self.ap.get("delta_c");
        self.plant.set("delta_c", dc);
        let row = self.row(dc);
        self.ap.step(t, self.h);
        self.plant.step(t, self.h);
        self.k += 1;
        row
    }

    /// `n` steps, then the row of the point reached (Δc computed there, not applied).
    fn run(&mut self, n: usize) -> Trajectory {
        let mut traj = Trajectory::watching(self.t() + n as f64 * self.h, &self.crit);
        for _ in 0..n {
            let t = self.t();
            traj.push_observed(self.step(), self.command.theta_c_dot(t));
        }
        self.feed_autopilot(self.t());
        let dc = self.ap.get("delta_c");
        self.plant.set("delta_c", dc);
        traj.push_observed(self.row(dc), self.command.theta_c_dot(self.t()));
        traj
    }
}

fn reference_sampled(run: &Run, kind: Ap, h: f64, t_end: f64) -> Trajectory {
    let gains = Gains::case_study(Variant::Paper);
    let ap: Box<dyn Autopilot> = match kind {
        Ap::Pd => Box::new(gains.pd),
        Ap::AdaptivePd => gains.autopilot(scenario::AutopilotKind::AdaptivePd),
        Ap::Backstepping => panic!("no reference comparison for the sampled backstepping gain set"),
    };
    let lp = ClosedLoop { plant: run.plant, autopilot: ap.as_ref(), command: run.command };
    let tol = Tolerances { rtol: 1e-12, atol: 1e-14, ..Tolerances::default() };
    let mut pi = Dopri5::new(tol);
    let mut ai = Dopri5::new(tol);
    simulate_sampled(&lp, &run.x0, t_end, &run.convergence, h, &mut pi, &mut ai)
}

/// The sampled PD loop as the plant FMU integrates it: a new Dormand–Prince per communication
/// step (no derivative carried over from the previous step, whose held Δc differed), started
/// with the step size the previous one proposed. `simulate_sampled` instead carries one
/// integrator, whose FSAL derivative (same t, same x) is reused across the change of Δc.
fn reference_per_step(run: &Run, h: f64, t_end: f64) -> Trajectory {
    use lv_reference::integrate::Integrator;
    use lv_reference::plant::{ITHETA, N_PLANT};
    use lv_reference::sim::HeldPlant;
    let gains = Gains::case_study(Variant::Paper);
    let lp = ClosedLoop { plant: run.plant, autopilot: &gains.pd, command: run.command };
    let mut x = run.x0.to_array().to_vec();
    let mut h_next = 0.0;
    let n = (t_end / h).round() as usize;
    let mut traj = Trajectory::default();
    for k in 0..=n {
        let t = k as f64 * h;
        let mut row = [0.0; 11];
        row[0] = t;
        row[1] = x[ITHETA];
        traj.rows.push(row);
        if k == n {
            break;
        }
        let dc = lp.delta_c(t, &x);
        let mut integ = Dopri5::new(Tolerances { rtol: 1e-12, atol: 1e-14, h_init: h_next, ..Tolerances::default() });
        let mut tt = t;
        integ.advance(&HeldPlant { plant: run.plant, delta_c: dc }, &mut tt, &mut x[..N_PLANT], t + h).unwrap();
        h_next = integ.step_size();
    }
    traj
}

/// max over common rows of |a − b| in column `c`.
fn max_diff(a: &Trajectory, b: &Trajectory, c: usize) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len());
    a.rows.iter().zip(&b.rows).map(|(x, y)| (x[c] - y[c]).abs()).fold(0.0, f64::max)
}

/// Horizon of the long runs: 575 s unless `LVFMU_TEST_HORIZON` says otherwise.
fn horizon(full: f64) -> f64 {
    std::env::var("LVFMU_TEST_HORIZON").ok().and_then(|s| s.parse().ok()).map_or(full, |x: f64| x.min(full))
}

#[test]
fn pd_fig4_matches_the_reference_sampled_loop() {
    let run = scenario::runs("fig4", 20, 1).unwrap().remove(0);
    assert_eq!(run.plant.tau_a, 0.0);
    let h = 1e-3;
    let t_end = horizon(run.t_end);
    let n = (t_end / h).round() as usize;
    fmu_dir();
    let t0 = std::time::Instant::now();
    let fmu = Loop::new(&run, Ap::Pd, h, t_end).run(n);
    let t_fmu = t0.elapsed();
    let t1 = std::time::Instant::now();
    let reference = reference_sampled(&run, Ap::Pd, h, t_end);
    let t_ref = t1.elapsed();
    assert!(reference.error.is_none(), "{:?}", reference.error);
    let dtheta = max_diff(&fmu, &reference, 1).to_degrees();
    let dq = max_diff(&fmu, &reference, 2).to_degrees();
    let ddc = max_diff(&fmu, &reference, 5).to_degrees();
    let s = summarize(&fmu);
    let per_step = reference_per_step(&run, h, t_end);
    let dtheta_per_step = max_diff(&fmu, &per_step, 1).to_degrees();
    eprintln!(
        "pd fig4 s00 (theta0 {:.3} deg, q0 {:.4} rad/s, thrust {:.0} N), h = {h} s, {t_end} s ({n} steps): \
         max |dTheta| = {dtheta:.3e} deg, max |dQ| = {dq:.3e} deg/s, max |d delta_c| = {ddc:.3e} deg; \
         tracking error {:.3e} deg; FMU loop {:.2?}, reference {:.2?}; \
         vs the reference model with a fresh integrator per step (as the plant FMU does): max |dTheta| = {dtheta_per_step:.3e} deg",
        run.x0.theta.to_degrees(),
        run.x0.q,
        run.plant.thrust,
        s.tracking_error.to_degrees(),
        t_fmu,
        t_ref
    );
    assert!(dtheta <= 1e-3, "max |dTheta| = {dtheta} deg");
    assert!(dtheta_per_step <= 1e-9, "max |dTheta| vs per-step reference = {dtheta_per_step} deg");
    if t_end == run.t_end {
        assert!(s.converged, "{s:?}");
    }
}

#[test]
fn backstepping_sampled_gains_converge_on_an_i4_sample() {
    let run = scenario::runs("fig7", 20, 1).unwrap().remove(0);
    assert!(run.plant.tau_a > 0.0);
    let h = 1e-2;
    let t_end = run.t_end;
    let n = (t_end / h).round() as usize;
    let fmu = Loop::new(&run, Ap::Backstepping, h, t_end).run(n);
    let s = summarize(&fmu);
    eprintln!(
        "backstepping gain_set 0, fig7 s00 (theta0 {:.2} deg, thrust {:.0} N, tau_a {:.3} s), h = {h} s: converged {}, \
         tracking error {:.3e} deg, rate error {:.3e} deg/s, max |delta| {:.3} deg",
        run.x0.theta.to_degrees(),
        run.plant.thrust,
        run.plant.tau_a,
        s.converged,
        s.tracking_error.to_degrees(),
        s.rate_error.to_degrees(),
        s.max_abs_delta.to_degrees()
    );
    assert!(s.converged, "{s:?}");
    assert!(s.max_abs_delta < 10f64.to_radians(), "{s:?}");
}

#[test]
fn adaptive_pd_fig8_tracks() {
    let run = scenario::runs("fig8", 20, 1).unwrap().remove(1);
    assert_eq!(run.autopilot, scenario::AutopilotKind::AdaptivePd);
    assert_eq!(run.plant.tau_a, 0.0);
    let h = 1e-2;
    let t_end = run.t_end;
    let n = (t_end / h).round() as usize;
    let fmu = Loop::new(&run, Ap::AdaptivePd, h, t_end).run(n);
    let s = summarize(&fmu);
    let reference = reference_sampled(&run, Ap::AdaptivePd, h, t_end);
    let dtheta = max_diff(&fmu, &reference, 1).to_degrees();
    eprintln!(
        "adaptive PD fig8, h = {h} s: converged {}, tracking error {:.3e} deg, max |Theta - Theta_c| {:.3e} deg; \
         vs reference sampled loop: max |dTheta| = {dtheta:.3e} deg",
        s.converged,
        s.tracking_error.to_degrees(),
        s.max_error.to_degrees()
    );
    assert!(s.converged, "{s:?}");
    assert!(dtheta <= 1e-2, "max |dTheta| = {dtheta} deg");
}

/// Runs `n1` steps, saves both FMU states (serialized bytes), runs `n2` more; then fresh
/// instances (unpacked anew) restore the bytes and run the same `n2` steps: every recorded
/// number must be bit-identical.
fn state_roundtrip(kind: Ap, figure: &str, index: usize, h: f64, n1: usize, n2: usize) {
    let run = scenario::runs(figure, 20, 1).unwrap().remove(index);
    let t_end = run.t_end;
    let mut a = Loop::new(&run, kind, h, t_end);
    a.run(n1);
    let (plant_bytes, ap_bytes) = (a.plant.save(), a.ap.save());
    let k = a.k;
    let first = a.run(n2);

    let mut b = Loop {
        plant: Slave::new(plant_id(), "plant2"),
        ap: Slave::new(autopilot_id(kind), "autopilot2"),
        reads_delta: reads_delta(kind),
        command: run.command,
        crit: run.convergence,
        h,
        k,
    };
    b.plant.restore(&plant_bytes);
    b.ap.restore(&ap_bytes);
    let second = b.run(n2);
    assert_eq!(first.rows.len(), second.rows.len());
    for (r1, r2) in first.rows.iter().zip(&second.rows) {
        let bits1: Vec<u64> = r1.iter().map(|x| x.to_bits()).collect();
        let bits2: Vec<u64> = r2.iter().map(|x| x.to_bits()).collect();
        assert_eq!(bits1, bits2, "{kind:?}: restored run differs at t = {}: {r1:?} vs {r2:?}", r1[0]);
    }
    eprintln!(
        "{kind:?} {figure}: state saved at t = {} s ({} + {} bytes), {n2} steps replayed bit for bit",
        k as f64 * h,
        plant_bytes.len(),
        ap_bytes.len()
    );
}

#[test]
fn fmu_state_restored_in_fresh_instances_replays_bit_for_bit() {
    state_roundtrip(Ap::Pd, "fig4", 0, 1e-2, 1000, 1000);
    state_roundtrip(Ap::Backstepping, "fig7", 0, 1e-2, 1000, 1000);
    state_roundtrip(Ap::AdaptivePd, "fig9", 1, 1e-2, 35_000, 2000);
}
