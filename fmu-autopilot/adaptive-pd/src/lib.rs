//! # lv_adaptive_pd — the adaptive PD (MRAC) autopilot as an FMI 2.0 Co-Simulation and Model Exchange FMU
//!
//! The reference law ([`lv_reference::autopilot::AdaptivePd`]: Eqs 60-62 and the reference
//! model) plus one variable table ([`model_info`]). `delta_c` = −Ka·x + La·θc (Eq 61) is a direct
//! feedthrough of θ, q, θc. The internal states Ka = [Ka_theta, Ka_q], La and the reference model
//! xm = [theta_m, q_m] are integrated inside `fmi2DoStep` with the inputs held
//! ([`lv_reference::sim::HeldAutopilot`]) by Dormand–Prince 5(4) (rtol 1e-12, atol 1e-14); the
//! integrator is created anew at every step with the previous step's proposed step size as its
//! first step, and that step size is part of the FMU state, so save → restore → continue
//! reproduces the uninterrupted run bit for bit.
//!
//! The reference model starts at the first measured x = [θ, q]: the inputs at
//! fmi2ExitInitializationMode, or, if the master sets the inputs only after initialization, the
//! inputs present at the start time before the first step.
//!
//! **Model Exchange** (the same binary): the five continuous states are the outputs `Ka_theta`,
//! `Ka_q`, `La`, `theta_m`, `q_m` (derivatives `der_*`, Eq 62 and the reference model), analytic
//! directional derivatives ([`AdaptivePd::jacobian`]), no event indicators. The reference model
//! follows the inputs until the first fmi2SetContinuousStates.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_core::{Jacobian, Model, ModelError, ParamCache, Values};
use lv_model_description::{units, ModelInfo, UnitDef};
use lv_reference::autopilot::{AdaptivePd, AdaptivePdDesign, Autopilot, Measurement};
use lv_reference::integrate::{Dopri5, Integrator, Tolerances};
use lv_reference::sim::HeldAutopilot;
use nalgebra::Matrix2;
use std::sync::OnceLock;

/// Integrator tolerances used inside `fmi2DoStep`.
pub const RTOL: f64 = 1e-12;
pub const ATOL: f64 = 1e-14;

/// Bound on the integrator steps inside one fmi2DoStep (about 0.4 s of work): a step the
/// integrator cannot finish within it fails quickly (fmi2Error, state error) instead of
/// blocking the importer for seconds (a normal 10 ms step takes a handful).
pub const MAX_STEPS_PER_DO_STEP: usize = 200_000;

static UNITS: [UnitDef; 4] = [units::RAD, units::RAD_PER_S, units::S, units::PER_S2];

/// Section 5.3's design (computed once).
pub fn design() -> &'static AdaptivePdDesign {
    static D: OnceLock<AdaptivePdDesign> = OnceLock::new();
    D.get_or_init(AdaptivePdDesign::case_study)
}

lv_fmu_core::variables! {
    /// The adaptive PD autopilot's variables (defaults from [`AdaptivePdDesign::case_study`]).
    fn variables() {
        let d = design();
        let gk = d.gamma_k[(0, 0)];
    }
    independent {
        time: f64 = 0 => independent("Simulation time").unit("s"),
    }
    inputs Inputs {
        theta: f64 = 1 => input(0.0, "Measured pitch angle Θ (x1 of Eq 60)").unit("rad").display("deg"),
        q: f64 = 2 => input(0.0, "Measured pitch rate Q (x2 of Eq 60)").unit("rad/s").display("deg/s"),
        theta_c: f64 = 3 => input(0.0, "Commanded pitch angle Θc").unit("rad").display("deg"),
    }
    outputs Outputs {
        delta_c: f64 = 10 => output(
            "Commanded deflection Δc = −Ka·x + La·Θc (Eq 61), x = [Θ, Q]; direct feedthrough of theta, q, theta_c",
        )
        .unit("rad")
        .display("deg"),
        Ka_theta: f64 = 11 => output("Adaptive gain Ka,1 (state of Eq 62)"),
        Ka_q: f64 = 12 => output("Adaptive gain Ka,2 (state of Eq 62)").unit("s"),
        La: f64 = 13 => output("Adaptive feedforward gain La (state of Eq 62)"),
        theta_m: f64 = 14 => output(
            "Reference-model pitch angle xm,1 (ẋm = Am xm + Bm Θc); starts at the first measured Θ",
        )
        .unit("rad")
        .display("deg"),
        q_m: f64 = 15 => output("Reference-model pitch rate xm,2; starts at the first measured Q")
            .unit("rad/s")
            .display("deg/s"),
    }
    locals Locals {
        der_Ka_theta: f64 = 40 => derivative(vr::KA_THETA, "dKa,1/dt (Eq 62)"),
        der_Ka_q: f64 = 41 => derivative(vr::KA_Q, "dKa,2/dt (Eq 62)"),
        der_La: f64 = 42 => derivative(vr::LA, "dLa/dt (Eq 62)"),
        der_theta_m: f64 = 43 => derivative(vr::THETA_M, "dxm,1/dt (reference model)").unit("rad/s"),
        der_q_m: f64 = 44 => derivative(vr::Q_M, "dxm,2/dt (reference model), rad/s2"),
    }
    parameters Params {
        zeta_m: f64 = 20 => fixed(
            d.zeta_m,
            format!("Damping ratio ζm of the reference model, > 0; section 5.3: {}", d.zeta_m),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0"),
        omega_m: f64 = 21 => fixed(
            d.omega_m,
            format!("Natural frequency ωm of the reference model, > 0; section 5.3: {} rad/s", d.omega_m),
        )
        .min(0.0)
        .unit("rad/s")
        .display("deg/s")
        .check(|x| x > 0.0, "{name} > 0"),
        gamma_k: f64 = 22 => fixed(gk, format!("Adaptation gain: ΓK = gamma_k·I (Eq 62), > 0; section 5.3: {gk}"))
            .min(0.0)
            .check(|x| x > 0.0, "{name} > 0"),
        gamma_l: f64 = 23 => fixed(
            d.gamma_l,
            format!("Adaptation gain ΓL (Eq 62), > 0; section 5.3: {}", d.gamma_l),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0"),
        g0: f64 = 24 => fixed(
            d.g0,
            format!(
                "G0 used for the initial gains Ka(0) = [ωm²/G0, 2ζmωm/G0], La(0) = ωm²/G0, > 0; \
                 section 5.3: lci·Tc0/Ii = {}",
                d.g0
            ),
        )
        .min(0.0)
        .unit("1/s2")
        .check(|x| x > 0.0, "{name} > 0"),
    }
    calculated Calculated {
        Ka_theta_0: f64 = 30 => calculated("Ka,1(0) = ωm²/g0 (computed at initialization)"),
        Ka_q_0: f64 = 31 => calculated("Ka,2(0) = 2ζmωm/g0 (computed at initialization)").unit("s"),
        La_0: f64 = 32 => calculated("La(0) = ωm²/g0 (computed at initialization)"),
    }
}

static DEPS: [(u32, &[u32]); 6] = [
    (vr::DELTA_C, &[vr::THETA, vr::Q, vr::THETA_C, vr::KA_THETA, vr::KA_Q, vr::LA]),
    (vr::KA_THETA, &[vr::KA_THETA]),
    (vr::KA_Q, &[vr::KA_Q]),
    (vr::LA, &[vr::LA]),
    (vr::THETA_M, &[vr::THETA_M]),
    (vr::Q_M, &[vr::Q_M]),
];

/// Eq 62 and the reference model: which knowns each state derivative depends on.
static DERIVATIVE_DEPS: [(u32, &[u32]); 5] = [
    (vr::DER_KA_THETA, &[vr::THETA, vr::Q, vr::THETA_M, vr::Q_M]),
    (vr::DER_KA_Q, &[vr::THETA, vr::Q, vr::THETA_M, vr::Q_M]),
    (vr::DER_LA, &[vr::THETA, vr::Q, vr::THETA_C, vr::THETA_M, vr::Q_M]),
    (vr::DER_THETA_M, &[vr::Q_M]),
    (vr::DER_Q_M, &[vr::THETA_C, vr::THETA_M, vr::Q_M]),
];

/// The states [Ka1, Ka2, La, xm1, xm2] and their derivatives, by value reference.
const STATE_VRS: [u32; 5] = [vr::KA_THETA, vr::KA_Q, vr::LA, vr::THETA_M, vr::Q_M];
const DERIVATIVE_VRS: [u32; 5] = [vr::DER_KA_THETA, vr::DER_KA_Q, vr::DER_LA, vr::DER_THETA_M, vr::DER_Q_M];

/// The variable table of the adaptive PD FMU (built once; defaults from
/// [`AdaptivePdDesign::case_study`]).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_adaptive_pd",
        model_identifier: "lv_adaptive_pd",
        description:
            "Adaptive PD (MRAC) pitch autopilot: Δc = −Ka x + La Θc (Eqs 60-62) with a second-order reference model",
        author: "lvfmu",
        variables: variables(),
        outputs_depend_on: &DEPS,
        model_exchange: true,
        derivatives_depend_on: &DERIVATIVE_DEPS,
        provides_directional_derivative: true,
        units: &UNITS,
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
    let intro = "<p>The adaptive PD autopilot the paper compares with (section 5.3): a model-reference adaptive \
        controller whose gains Ka, La adapt so that x = [Θ, Q] follows a second-order reference model. Δc \
        is a direct feedthrough of Θ, Q, Θc; the five internal states (Ka,1, Ka,2, La, xm,1, xm,2) are \
        integrated inside each communication step with the inputs held (Dormand–Prince 5(4), rtol 1e-12, \
        atol 1e-14) and are exposed as outputs. They are part of the FMU state (get/set/serialize), with \
        the integrator's step size, so a restored state continues bit for bit.</p>\
        <p>The reference model starts at the first measured x: the inputs at fmi2ExitInitializationMode, or \
        those present at the start time before the first fmi2DoStep if the master sets them later. \
        The Lyapunov weight is Q = I (section 5.3).</p>\
        <p>Refused (fmi2Error, naming the variable): a value outside its <i>accepted</i> column in the \
        variable table below; non-finite values; a state that becomes non-finite (the step fails).</p>";
    let eqs = "<div class=\"eq\">(60) x = [Θ, Q]ᵀ,  ẋ = Ap x + Bp Δ,  Bp = [0, G]ᵀ</div>\
        <div class=\"eq\">(61) Δc = −Ka(t) x + La(t) Θc</div>\
        <div class=\"eq\">reference model: ẋm = Am xm + Bm Θc,  Am = [[0, 1], [−ωm², −2ζmωm]],  Bm = [0, ωm²]ᵀ</div>\
        <div class=\"eq\">(62) K̇a = (eᵀ P Bm) xᵀ ΓK,  L̇a = −ΓL Θc Bmᵀ P e,  e = x − xm,  P Am + Amᵀ P = −I</div>\
        <div class=\"eq\">Ka(0) = [ωm²/G0, 2ζmωm/G0],  La(0) = ωm²/G0 (the loop equals the reference \
        model at t = 0 when G = G0)</div>";
    lv_model_description::Documentation::new(intro, eqs)
}

/// The design given by the current parameters, after checking them.
fn design_from(v: &Values) -> Result<AdaptivePdDesign, ModelError> {
    let p = Params::read(v)?;
    Ok(AdaptivePdDesign {
        zeta_m: p.zeta_m,
        omega_m: p.omega_m,
        q_lyap: Matrix2::identity(),
        gamma_k: Matrix2::identity() * p.gamma_k,
        gamma_l: p.gamma_l,
        g0: p.g0,
    })
}

fn measurement(v: &Values, t: f64) -> Result<Measurement, ModelError> {
    let Inputs { theta, q, theta_c } = Inputs::read(v)?;
    Ok(Measurement { t, theta, q, delta: 0.0, theta_c })
}

/// The adaptive PD FMU's model.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptivePdFmu {
    /// [Ka1, Ka2, La, xm1, xm2].
    xs: [f64; 5],
    /// Step size Dormand–Prince will try first in the next `do_step` (0 = choose).
    h_next: f64,
    /// A step was taken (until then the reference model follows the inputs, see the crate doc).
    stepped: bool,
    /// The checked design and its law (P from the Lyapunov equation) for the current parameter
    /// generation (rebuilt, so checked again, after any change of a parameter, fmi2Reset and a
    /// restored or deserialized FMU state); not part of the state.
    law: ParamCache<(AdaptivePdDesign, AdaptivePd)>,
    /// The integrator's buffers, reused from step to step.
    integ: Workspace,
}

/// The Dormand–Prince object of `do_step`, kept only for its buffers: each step resets it to
/// what `Dopri5::new` gives, so a step computes exactly what a fresh integrator would. Not part
/// of the state: two workspaces compare equal, a clone is a new empty workspace.
#[derive(Debug)]
struct Workspace(Dopri5);

impl Workspace {
    fn new() -> Self {
        Workspace(Dopri5::new(Tolerances::default()))
    }

    /// The integrator as `Dopri5::new(tol)` would be, with the buffers kept.
    fn fresh(&mut self, tol: Tolerances) -> &mut Dopri5 {
        self.0.tol = tol;
        self.0.reset();
        &mut self.0
    }
}

impl Clone for Workspace {
    fn clone(&self) -> Self {
        Workspace::new()
    }
}

impl PartialEq for Workspace {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The names of the internal states [Ka1, Ka2, La, xm1, xm2] (exposed as outputs).
const STATE_NAMES: [&str; 5] = [names::KA_THETA, names::KA_Q, names::LA, names::THETA_M, names::Q_M];

impl AdaptivePdFmu {
    /// [`design_from`] and its law, cached per parameter generation.
    fn law(&self, v: &Values) -> Result<(AdaptivePdDesign, AdaptivePd), ModelError> {
        self.law.get(v, |v| design_from(v).map(|d| (d, AdaptivePd::new(d))))
    }

    /// The internal states [Ka1, Ka2, La, xm1, xm2].
    pub fn states(&self) -> [f64; 5] {
        self.xs
    }

    /// The states as the law sees them: until the first step (or fmi2SetContinuousStates) the
    /// reference model follows the measured x (see the crate doc).
    fn current_states(&self, m: &Measurement) -> [f64; 5] {
        let mut xs = self.xs;
        if !self.stepped {
            xs[3] = m.theta;
            xs[4] = m.q;
        }
        xs
    }

    fn write_outputs(&self, v: &mut Values, ap: &AdaptivePd, m: &Measurement) -> Result<(), ModelError> {
        let dc = ap.command(m, &self.xs);
        if !dc.is_finite() {
            return Err(format!(
                "delta_c = {dc} is not finite (Ka = [{}, {}], La = {})",
                self.xs[0], self.xs[1], self.xs[2]
            )
            .into());
        }
        if let Some(k) = self.xs.iter().position(|x| !x.is_finite()) {
            return Err(format!("state `{}` is not finite", STATE_NAMES.get(k).unwrap_or(&"?")).into());
        }
        let x = &self.xs;
        Outputs { delta_c: dc, Ka_theta: x[0], Ka_q: x[1], La: x[2], theta_m: x[3], q_m: x[4] }.write(v)
    }
}

impl Model for AdaptivePdFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }

    fn new(_values: &Values) -> Self {
        AdaptivePdFmu { xs: [0.0; 5], h_next: 0.0, stepped: false, law: ParamCache::new(), integ: Workspace::new() }
    }

    fn initialize(&mut self, v: &mut Values, start_time: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        let (d, ap) = self.law(v)?;
        let m = measurement(v, start_time)?;
        let mut xs = [0.0; 5];
        ap.init_states(&m, &mut xs);
        self.xs = xs;
        self.h_next = 0.0;
        self.stepped = false;
        let (ka, la) = d.initial_gains();
        // Check before writing anything: values written here stay readable if this fails.
        if !(ka[0].is_finite() && ka[1].is_finite() && la.is_finite()) {
            return Err(format!(
                "parameters `{}` = {}, `{}` = {}, `{}` = {} give non-finite initial gains Ka(0) = [{}, {}], \
                 La(0) = {}: expected omega_m^2/g0 finite",
                names::OMEGA_M,
                d.omega_m,
                names::ZETA_M,
                d.zeta_m,
                names::G0,
                d.g0,
                ka[0],
                ka[1],
                la
            )
            .into());
        }
        Calculated { Ka_theta_0: ka[0], Ka_q_0: ka[1], La_0: la }.write(v)?;
        self.write_outputs(v, &ap, &m)
    }

    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        let (_, ap) = self.law(v)?;
        let m = measurement(v, t)?;
        if !self.stepped {
            // The reference model starts at the first measured x (see the crate doc).
            self.xs[3] = m.theta;
            self.xs[4] = m.q;
        }
        let held = HeldAutopilot { autopilot: &ap, measurement: m };
        let tol =
            Tolerances { rtol: RTOL, atol: ATOL, h_max: 0.0, h_init: self.h_next, max_steps: MAX_STEPS_PER_DO_STEP };
        let integ = self.integ.fresh(tol);
        let mut xs = self.xs;
        let mut tt = t;
        integ
            .advance(&held, &mut tt, &mut xs, t + h)
            .map_err(|e| format!("integration of the adaptive states failed: {e}"))?;
        if let Some(k) = xs.iter().position(|x| !x.is_finite()) {
            let name = STATE_NAMES.get(k).unwrap_or(&"?");
            return Err(format!("state `{name}` became non-finite at t = {} s", t + h).into());
        }
        self.xs = xs;
        self.h_next = integ.step_size();
        self.stepped = true;
        // Outputs at t + h with the inputs still held (the master sets new ones next).
        self.write_outputs(v, &ap, &m)
    }

    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), ModelError> {
        let (_, ap) = self.law(v)?;
        let m = measurement(v, t)?;
        if !self.stepped {
            self.xs[3] = m.theta;
            self.xs[4] = m.q;
        }
        self.write_outputs(v, &ap, &m)
    }

    fn continuous_states(&self, x: &mut [f64]) {
        for (o, v) in x.iter_mut().zip(&self.xs) {
            *o = *v;
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        match x {
            [k1, k2, l, m1, m2] => {
                self.xs = [*k1, *k2, *l, *m1, *m2];
                // From now on the reference model is a state of its own (see the crate doc).
                self.stepped = true;
                Ok(())
            }
            _ => Err(format!("expected 5 states (Ka_theta, Ka_q, La, theta_m, q_m), got {}", x.len()).into()),
        }
    }

    fn derivatives(&self, v: &Values, t: f64, dx: &mut [f64]) -> Result<(), ModelError> {
        let (_, ap) = self.law(v)?;
        let m = measurement(v, t)?;
        if dx.len() != 5 {
            return Err(format!("expected 5 derivatives, got room for {}", dx.len()).into());
        }
        ap.state_derivatives(&m, &self.current_states(&m), dx);
        Ok(())
    }

    fn jacobian(&self, v: &Values, t: f64) -> Result<Option<Jacobian>, ModelError> {
        let (_, ap) = self.law(v)?;
        let m = measurement(v, t)?;
        let xs = self.current_states(&m);
        let (jx, ju, cx, cu) = ap.jacobian(&m, &xs);
        let inputs = [vr::THETA, vr::Q, vr::THETA_C];
        let unknowns = [&DERIVATIVE_VRS[..], &[vr::DELTA_C], &STATE_VRS[..]].concat();
        let mut j = Jacobian::new(unknowns, [&STATE_VRS[..], &inputs[..]].concat());
        for (i, d) in DERIVATIVE_VRS.iter().enumerate() {
            for (k, s) in STATE_VRS.iter().enumerate() {
                j.set(*d, *s, jx[i][k]);
            }
            for (k, u) in inputs.iter().enumerate() {
                j.set(*d, *u, ju[i][k]);
            }
        }
        for (k, s) in STATE_VRS.iter().enumerate() {
            j.set(vr::DELTA_C, *s, cx[k]);
            j.set(*s, *s, 1.0);
        }
        for (k, u) in inputs.iter().enumerate() {
            j.set(vr::DELTA_C, *u, cu[k]);
        }
        Ok(Some(j))
    }

    fn state(&self) -> Vec<f64> {
        let mut s = self.xs.to_vec();
        s.push(self.h_next);
        s.push(if self.stepped { 1.0 } else { 0.0 });
        s
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        let finite = s.iter().all(|x| x.is_finite());
        match s {
            [k1, k2, l, m1, m2, h, st] if finite && *h >= 0.0 && (*st == 0.0 || *st == 1.0) => {
                self.xs = [*k1, *k2, *l, *m1, *m2];
                self.h_next = *h;
                self.stepped = *st == 1.0;
                Ok(())
            }
            _ => Err(format!(
                "expected 7 finite numbers (Ka_theta, Ka_q, La, theta_m, q_m, next step size >= 0, stepped 0/1), \
                 got {s:?}"
            )
            .into()),
        }
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(AdaptivePdFmu);
#[cfg(feature = "export3")]
lv_fmi3::export_fmi3!(AdaptivePdFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_and_refusals() {
        let io = [vr::TIME, vr::THETA, vr::Q, vr::THETA_C, vr::DELTA_C, vr::KA_THETA, vr::KA_Q, vr::LA, vr::THETA_M];
        assert_eq!(io, [0, 1, 2, 3, 10, 11, 12, 13, 14]);
        let p = [vr::Q_M, vr::ZETA_M, vr::OMEGA_M, vr::GAMMA_K, vr::GAMMA_L, vr::G0, vr::KA_THETA_0, vr::KA_Q_0];
        assert_eq!((p, vr::LA_0), ([15, 20, 21, 22, 23, 24, 30, 31], 32));
        assert_eq!(STATE_NAMES, ["Ka_theta", "Ka_q", "La", "theta_m", "q_m"]);
        let v = Values::start(model_info());
        let m = AdaptivePdFmu::new(&v);
        let e = m.check_set(vr::G0, -2.0, &v).map_err(|e| e.to_string());
        assert_eq!(e, Err("parameter `g0` = -2 is not allowed: expected g0 > 0".to_string()));
        assert_eq!(design_from(&v).map(|d| d.g0), Ok(design().g0));
    }
}
