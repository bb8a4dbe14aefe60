//! # lv_guidance — the guidance command θc(t) as an FMI 2.0 FMU (Co-Simulation and Model Exchange)
//!
//! No inputs; outputs the commanded pitch angle `theta_c` and its rate `theta_c_dot` at the
//! FMU's simulation time, selected by the Integer parameter `profile`:
//!
//! | `profile` | command |
//! |---|---|
//! | 0 | constant: θc = `theta_constant`, θ̇c = 0 (Figs 3 and 6: Θc = 0) |
//! | 1 (default) | the case study's pitch program, [`lv_reference::guidance::PitchProgram`] (one function, the cubic blend θa + (θb − θa)·s²(3 − 2s)): from `theta_start` at `t_start` to `theta_end` at `t_end`, held outside; with t_start = 0 it is the reference's program bit for bit |
//! | 2 | a table of up to [`TABLE_POINTS`] points (`table_t_i`, `table_theta_i`, i = 1..`table_n`), `interpolation` 0 = linear, 1 = monotone cubic (Fritsch–Carlson, C¹; see [`table`]); held outside [t_1, t_n] |
//!
//! The table comes from parameters (an SSP parameter set or any master's start values), not
//! from a resource file: lv-fmi2's `Model` does not see `fmuResourceLocation`.
//!
//! Memory-less: the outputs are a function of time, written at initialization (t = startTime)
//! and after each `fmi2DoStep(t, h)` (at t + h). Every parameter is `fixed` (set before
//! initialization). Refused with fmi2Error and a message naming the variable: a `profile`,
//! `interpolation` or `table_n` outside its values, `t_end` ≤ `t_start`, table times not
//! strictly increasing over the points in use.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

pub mod table;

use lv_fmu_core::{Model, ModelError, Values};
use lv_model_description::{units, ModelInfo};
use lv_reference::guidance::{Command, PitchProgram};
use std::sync::OnceLock;
use table::Interpolation;

/// Number of table points (`table_t_1..`, `table_theta_1..`).
pub const TABLE_POINTS: usize = 8;

/// `profile` values.
pub const PROFILE_CONSTANT: i32 = 0;
pub const PROFILE_BLEND: i32 = 1;
pub const PROFILE_TABLE: i32 = 2;

/// Default table: two points, the case study's program end points (with `interpolation` = 1 it
/// is the blend of `profile` = 1); points 3..8 unused.
const T_DEFAULT: [f64; TABLE_POINTS] = [0.0, 575.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
const THETA_DEFAULT: [f64; TABLE_POINTS] = [0.17453292519943295, 0.6981317007977318, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

static UNITS: [lv_model_description::UnitDef; 3] = [units::RAD, units::RAD_PER_S, units::S];

lv_fmu_core::variables! {
    /// The guidance FMU's variables (blend defaults from [`PitchProgram::default`]).
    fn variables() {
        let p = PitchProgram::default();
    }
    independent {
        time: f64 = 0 => independent("Simulation time").unit("s"),
    }
    outputs Outputs {
        theta_c: f64 = 10 => output("Commanded pitch angle Θc(t)").unit("rad").display("deg"),
        theta_c_dot: f64 = 11 => output("Commanded pitch rate dΘc/dt (0 where the command is held)")
            .unit("rad/s")
            .display("deg/s"),
    }
    parameters Params {
        profile: i32 = 20 => fixed(
            1.0,
            "Command profile: 0 = constant (theta_constant), 1 = cubic blend (theta_start at t_start to theta_end \
             at t_end; the case study's pitch program), 2 = table (table_n points, interpolation)",
        )
        .range(0.0, 2.0)
        .check(|x| x == 0.0 || x == 1.0 || x == 2.0, "0 (constant), 1 (cubic blend) or 2 (table)"),
        theta_constant: f64 = 21 => tunable(0.0, "Command of profile 0, rad").unit("rad").display("deg"),
        theta_start: f64 = 22 => tunable(p.theta_start, "Blend (profile 1): Θc before and at t_start, rad")
            .unit("rad")
            .display("deg"),
        theta_end: f64 = 23 => tunable(p.theta_end, "Blend (profile 1): Θc at and after t_end, rad")
            .unit("rad")
            .display("deg"),
        t_start: f64 = 24 => tunable(0.0, "Blend (profile 1): start time, s (t_end > t_start)").unit("s"),
        t_end: f64 = 25 => tunable(p.t_end, "Blend (profile 1): end time, s (> t_start); the case study's tf = 575 s")
            .unit("s"),
        interpolation: i32 = 26 => fixed(1.0, "Table (profile 2): 0 = linear, 1 = monotone cubic (Fritsch-Carlson, C1)")
            .range(0.0, 1.0)
            .check(|x| x == 0.0 || x == 1.0, "0 (linear) or 1 (monotone cubic)"),
        table_n: i32 = 27 => fixed(2.0, "Table (profile 2): number of points in use, 2..8 (points 1..table_n)")
            .range(2.0, 8.0)
            .check(|x| (2.0..=8.0).contains(&x) && x.fract() == 0.0, "an integer in 2..=8"),
        table_t_1: f64 = 30 => tunable(T_DEFAULT[0], "Table point 1: time t_1, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_2: f64 = 31 => tunable(T_DEFAULT[1], "Table point 2: time t_2, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_3: f64 = 32 => tunable(T_DEFAULT[2], "Table point 3: time t_3, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_4: f64 = 33 => tunable(T_DEFAULT[3], "Table point 4: time t_4, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_5: f64 = 34 => tunable(T_DEFAULT[4], "Table point 5: time t_5, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_6: f64 = 35 => tunable(T_DEFAULT[5], "Table point 6: time t_6, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_7: f64 = 36 => tunable(T_DEFAULT[6], "Table point 7: time t_7, s (points 1..table_n: strictly increasing)").unit("s"),
        table_t_8: f64 = 37 => tunable(T_DEFAULT[7], "Table point 8: time t_8, s (points 1..table_n: strictly increasing)").unit("s"),
        table_theta_1: f64 = 40 => tunable(THETA_DEFAULT[0], "Table point 1: command θ_1, rad").unit("rad").display("deg"),
        table_theta_2: f64 = 41 => tunable(THETA_DEFAULT[1], "Table point 2: command θ_2, rad").unit("rad").display("deg"),
        table_theta_3: f64 = 42 => tunable(THETA_DEFAULT[2], "Table point 3: command θ_3, rad").unit("rad").display("deg"),
        table_theta_4: f64 = 43 => tunable(THETA_DEFAULT[3], "Table point 4: command θ_4, rad").unit("rad").display("deg"),
        table_theta_5: f64 = 44 => tunable(THETA_DEFAULT[4], "Table point 5: command θ_5, rad").unit("rad").display("deg"),
        table_theta_6: f64 = 45 => tunable(THETA_DEFAULT[5], "Table point 6: command θ_6, rad").unit("rad").display("deg"),
        table_theta_7: f64 = 46 => tunable(THETA_DEFAULT[6], "Table point 7: command θ_7, rad").unit("rad").display("deg"),
        table_theta_8: f64 = 47 => tunable(THETA_DEFAULT[7], "Table point 8: command θ_8, rad").unit("rad").display("deg"),
    }
}

static DEPS: [(u32, &[u32]); 2] = [(vr::THETA_C, &[]), (vr::THETA_C_DOT, &[])];

/// The variable table of the guidance FMU (built once).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_guidance",
        model_identifier: "lv_guidance",
        description: "Guidance command Θc(t) and its rate: constant, the case study's cubic blend, or a table",
        author: "lvfmu",
        variables: variables(),
        outputs_depend_on: &DEPS,
        units: &UNITS,
        // Model Exchange too: no continuous states; the outputs are functions of time, recomputed
        // whenever fmi2SetTime moves it (as at every communication point in Co-Simulation).
        model_exchange: true,
        ..ModelInfo::DEFAULT
    })
}

/// The documentation page (`documentation/index.html` of the FMU).
pub fn documentation_html() -> String {
    documentation().html(model_info())
}

/// What the FMU is and its equations, written once for both pages (`documentation/index.html` and
/// `docs/fmus/<id>.md`, `lvfmu docs`).
pub fn documentation() -> lv_model_description::Documentation {
    let intro = "<p>The guidance command of the closed loop: no inputs, outputs the commanded pitch angle \
        Θc(t) (<code>theta_c</code>) and its rate (<code>theta_c_dot</code>) at the FMU's simulation time \
        (written at initialization and at the end of each <code>fmi2DoStep</code>). Connect <code>theta_c</code> \
        to an autopilot's <code>theta_c</code> input. The Integer parameter <code>profile</code> selects the \
        command: 0 = constant (<code>theta_constant</code>), 1 = the case study's pitch program (default), \
        2 = a table of up to 8 points <code>(table_t_i, table_theta_i)</code>, i = 1..<code>table_n</code>, \
        times strictly increasing, interpolated linearly (<code>interpolation</code> = 0; the rate is the \
        segment's slope) or by the monotone cubic Hermite interpolant of Fritsch and Carlson \
        (<code>interpolation</code> = 1: C¹, no overshoot between points, slope 0 at the first and last \
        point). Outside the table or the blend the command is held and its rate is 0. The table is read from \
        parameters (set them in an SSP parameter set or as start values); there is no resource file. \
        Refused (fmi2Error, naming the variable): a value outside its <i>accepted</i> column below, \
        <code>t_end</code> ≤ <code>t_start</code>, table times not strictly increasing.</p>";
    let eqs = "<div class=\"eq\">profile 1: Θc(t) = Θa + (Θb − Θa) s² (3 − 2s), s = clamp((t − t_start)/(t_end − t_start), 0, 1); \
        dΘc/dt = 6 (Θb − Θa) s (1 − s)/(t_end − t_start)</div>\
        <div class=\"eq\">profile 2, cubic: Hermite on [t_i, t_i+1] with slopes d_i = (w1 + w2)/(w1/δ_i−1 + w2/δ_i), \
        w1 = 2h_i + h_i−1, w2 = h_i + 2h_i−1 (0 where δ_i−1 δ_i ≤ 0 and at the ends)</div>";
    lv_model_description::Documentation::new(intro, eqs)
}

/// The command selected by the parameters, checked.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    Constant(f64),
    /// The pitch program, starting at `t_start`.
    Blend {
        program: PitchProgram,
        t_start: f64,
    },
    Table {
        t: Vec<f64>,
        theta: Vec<f64>,
        interpolation: Interpolation,
    },
}

impl Profile {
    /// The profile of the parameters; `Err` names the variable and the allowed values.
    pub fn from_params(p: &Params) -> Result<Profile, ModelError> {
        match p.profile {
            PROFILE_CONSTANT => Ok(Profile::Constant(p.theta_constant)),
            PROFILE_BLEND => {
                if p.t_end <= p.t_start {
                    return Err(format!(
                        "parameter `t_end` = {} is not allowed: expected t_end > t_start = {}",
                        p.t_end, p.t_start
                    )
                    .into());
                }
                Ok(Profile::Blend {
                    program: PitchProgram {
                        theta_start: p.theta_start,
                        theta_end: p.theta_end,
                        t_end: p.t_end - p.t_start,
                    },
                    t_start: p.t_start,
                })
            }
            PROFILE_TABLE => {
                let ts = [
                    p.table_t_1,
                    p.table_t_2,
                    p.table_t_3,
                    p.table_t_4,
                    p.table_t_5,
                    p.table_t_6,
                    p.table_t_7,
                    p.table_t_8,
                ];
                let ths = [
                    p.table_theta_1,
                    p.table_theta_2,
                    p.table_theta_3,
                    p.table_theta_4,
                    p.table_theta_5,
                    p.table_theta_6,
                    p.table_theta_7,
                    p.table_theta_8,
                ];
                let n =
                    usize::try_from(p.table_n).ok().filter(|n| (2..=TABLE_POINTS).contains(n)).ok_or_else(|| {
                        ModelError::from(format!(
                            "parameter `table_n` = {} is not allowed: expected an integer in 2..=8",
                            p.table_n
                        ))
                    })?;
                let (t, theta) =
                    (ts.iter().take(n).copied().collect::<Vec<_>>(), ths.iter().take(n).copied().collect());
                for (i, w) in t.windows(2).enumerate() {
                    if let [a, b] = w {
                        if b <= a {
                            return Err(format!(
                                "parameter `table_t_{}` = {b} is not allowed: expected table_t_{} > table_t_{} = {a} \
                                 (table times strictly increasing over the table_n = {n} points)",
                                i + 2,
                                i + 2,
                                i + 1
                            )
                            .into());
                        }
                    }
                }
                let interpolation = match p.interpolation {
                    0 => Interpolation::Linear,
                    1 => Interpolation::Cubic,
                    other => {
                        return Err(format!(
                        "parameter `interpolation` = {other} is not allowed: expected 0 (linear) or 1 (monotone cubic)"
                    )
                        .into())
                    }
                };
                Ok(Profile::Table { t, theta, interpolation })
            }
            other => Err(format!(
                "parameter `profile` = {other} is not allowed: expected 0 (constant), 1 (cubic blend) or 2 (table)"
            )
            .into()),
        }
    }

    /// (θc(t), θ̇c(t)).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match self {
            Profile::Constant(c) => (*c, 0.0),
            Profile::Blend { program, t_start } => {
                let s = t - t_start;
                (program.theta_c(s), program.theta_c_dot(s))
            }
            Profile::Table { t: ts, theta, interpolation } => table::eval(ts, theta, *interpolation, t),
        }
    }
}

/// The guidance FMU's model (memory-less: the profile is built from the parameters at every
/// call, since the angles and times are tunable).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuidanceFmu;

fn write(profile: &Profile, v: &mut Values, t: f64) -> Result<(), ModelError> {
    let (theta_c, theta_c_dot) = profile.eval(t);
    if !(theta_c.is_finite() && theta_c_dot.is_finite()) {
        return Err(format!("theta_c = {theta_c}, theta_c_dot = {theta_c_dot} at t = {t} are not finite").into());
    }
    Outputs { theta_c, theta_c_dot }.write(v)
}

impl Model for GuidanceFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }
    fn new(_values: &Values) -> Self {
        GuidanceFmu
    }
    fn initialize(&mut self, v: &mut Values, start_time: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        write(&Profile::from_params(&Params::read(v)?)?, v, start_time)
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        write(&Profile::from_params(&Params::read(v)?)?, v, t + h)
    }
    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), ModelError> {
        // A tunable parameter set at a communication point takes effect at once.
        write(&Profile::from_params(&Params::read(v)?)?, v, t)
    }
}

/// The parameters that make this FMU output a case-study command (what the SSP writer and a
/// master set for a [`Command`]).
pub fn parameters_for(command: &Command) -> Vec<(&'static str, f64)> {
    match command {
        Command::Constant(c) => vec![(names::PROFILE, f64::from(PROFILE_CONSTANT)), (names::THETA_CONSTANT, *c)],
        Command::Program(p) => vec![
            (names::PROFILE, f64::from(PROFILE_BLEND)),
            (names::THETA_START, p.theta_start),
            (names::THETA_END, p.theta_end),
            (names::T_START, 0.0),
            (names::T_END, p.t_end),
        ],
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(GuidanceFmu);
#[cfg(feature = "export3")]
lv_fmi3::export_fmi3!(GuidanceFmu);

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Params {
        Params::read(&Values::start(model_info())).unwrap_or_else(|e| unreachable!("defaults are valid: {e}"))
    }

    #[test]
    fn defaults_are_the_case_study_program_bit_for_bit() {
        let p = Profile::from_params(&params()).map_err(|e| e.to_string());
        let reference = Command::Program(PitchProgram::default());
        let Ok(p) = p else { unreachable!("{p:?}") };
        for k in 0..=60_000 {
            let t = k as f64 * 0.01;
            assert_eq!(p.eval(t), (reference.theta_c(t), reference.theta_c_dot(t)), "t = {t}");
        }
    }

    #[test]
    fn parameters_for_a_command_reproduce_it() {
        for c in [Command::Constant(0.3), Command::Program(PitchProgram { t_end: 100.0, ..PitchProgram::default() })] {
            let mut v = Values::start(model_info());
            for (n, x) in parameters_for(&c) {
                let var = model_info().var_by_name(n).unwrap_or_else(|| unreachable!("{n}"));
                let r = if var.ty == lv_model_description::VarType::Integer {
                    v.set_integer(var.vr, x as i32)
                } else {
                    v.set_real(var.vr, x)
                };
                r.unwrap_or_else(|e| unreachable!("{e}"));
            }
            let p = Profile::from_params(&Params::read(&v).unwrap_or_else(|e| unreachable!("{e}")));
            let Ok(p) = p.map_err(|e| e.to_string()) else { unreachable!() };
            for k in 0..200 {
                let t = k as f64;
                assert_eq!(p.eval(t), (c.theta_c(t), c.theta_c_dot(t)));
            }
        }
    }

    #[test]
    fn refusals_name_the_variable() {
        let err = |f: fn(&mut Params)| {
            let mut p = params();
            f(&mut p);
            Profile::from_params(&p).map(|_| ()).map_err(|e| e.to_string())
        };
        assert_eq!(
            err(|p| p.t_end = 0.0),
            Err("parameter `t_end` = 0 is not allowed: expected t_end > t_start = 0".into())
        );
        assert_eq!(
            err(|p| {
                p.profile = 2;
                p.table_n = 3;
            }),
            Err(
                "parameter `table_t_3` = 0 is not allowed: expected table_t_3 > table_t_2 = 575 (table times strictly \
                 increasing over the table_n = 3 points)"
                    .into()
            )
        );
        assert!(err(|p| p.profile = 3).is_err_and(|e| e.contains("`profile` = 3")));
        let v = Values::start(model_info());
        let m = GuidanceFmu;
        assert!(m.check_set(vr::PROFILE, 5.0, &v).is_err());
        assert!(m.check_set(vr::TABLE_N, 9.0, &v).is_err());
        assert!(m.check_set(vr::INTERPOLATION, 1.0, &v).is_ok());
    }
}
