//! The plant's variables (Eqs 1-6, 56): declared here once, used by `lv_plant` and by the
//! closed loop `lv_pitch_loop` (same names, value references, units, ranges, rules; start
//! values from [`VehicleData::case_study`]). Where the closed loop's variable legitimately
//! differs (its actuator needs a lag, Δ̄ also bounds σ, its fifth state is w), the difference
//! is an argument: [`Actuator`], and the `role` / `note` / `description` texts.

use lv_fmu_core::variables::independent::{independent, Independent};
use lv_fmu_core::variables::locals::{derivative, Local};
use lv_fmu_core::variables::outputs::{output, Output};
use lv_fmu_core::variables::parameters::{fixed, Parameter};
use lv_fmu_core::variables::Shared;
use lv_reference::params::VehicleData;
use lv_reference::plant::{Plant, PlantState};
use std::f64::consts::FRAC_PI_2;

/// What an FMU allows for the actuator time constant `tau_a`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Actuator {
    /// τa ≥ 0, 0 = ideal actuator (Δ = Δc): `lv_plant`.
    IdealAllowed,
    /// τa > 0: `lv_pitch_loop` (the backstepping law is designed for the lag; τa = 0 has no w
    /// form).
    LagRequired,
}

pub fn time(name: &'static str, vr: u32) -> Shared<Independent> {
    Shared::new(independent(name, vr, "Simulation time t, s (Eq 56 is evaluated at it: t = 0 is ignition)").unit("s"))
}

// Outputs: the states and the diagnostics.

pub fn theta(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(
        output(name, vr, "Pitch angle Θ (Eq 4), measured from the local vertical")
            .unit("rad")
            .display("deg")
            .nominal(1.0),
    )
}

pub fn q(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(output(name, vr, "Pitch rate Q (Eq 3)").unit("rad/s").display("deg/s").nominal(0.1))
}

/// The engine deflection Δ; `description` says how the FMU computes it (the actuator state, or
/// w + v*(z)).
pub fn delta(name: &'static str, vr: u32, description: &'static str) -> Shared<Output> {
    Shared::new(output(name, vr, description).unit("rad").display("deg"))
}

pub fn u(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(output(name, vr, "Axial velocity U (Eq 1)").unit("m/s").nominal(100.0))
}

pub fn w(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(output(name, vr, "Normal velocity W (Eq 2)").unit("m/s").nominal(10.0))
}

pub fn delta_sat(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(
        output(name, vr, "Applied deflection sat(Δ) = clamp(Δ, −delta_max, delta_max) (Eq 5)")
            .unit("rad")
            .display("deg"),
    )
}

#[allow(non_snake_case)]
pub fn G(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(
        output(name, vr, "Control effectiveness G(t) = lc(t)·Tc/I(t) (Eq 7 with Eq 56): Q̇ = G·sin(sat Δ)").unit("1/s2"),
    )
}

pub fn mass(name: &'static str, vr: u32) -> Shared<Output> {
    Shared::new(output(name, vr, "Vehicle mass m(t) = m0 + m_rate·t (Eq 56)").unit("kg"))
}

// Locals: the derivatives of the rigid-body states (`state` = the vr of U, W, Q, Θ).

pub fn der_u(name: &'static str, vr: u32, state: u32) -> Shared<Local> {
    Shared::new(derivative(name, vr, state, "dU/dt (Eq 1)").unit("m/s2"))
}

pub fn der_w(name: &'static str, vr: u32, state: u32) -> Shared<Local> {
    Shared::new(derivative(name, vr, state, "dW/dt (Eq 2)").unit("m/s2"))
}

pub fn der_q(name: &'static str, vr: u32, state: u32) -> Shared<Local> {
    Shared::new(derivative(name, vr, state, "dQ/dt (Eq 3), rad/s2"))
}

pub fn der_theta(name: &'static str, vr: u32, state: u32) -> Shared<Local> {
    Shared::new(derivative(name, vr, state, "dΘ/dt = Q (Eq 4)").unit("rad/s"))
}

// Parameters: the vehicle (Eq 56), the actuator, the start state.

pub fn lc0(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(
            name,
            vr,
            v.lc0,
            format!(
                "lci: distance from the centre of mass to the engine hinge at t = 0 (Eq 56), > 0; section 5: {} \
                 (constant G: lc0 = 1, lc_rate = 0, I0 = thrust/G, I_rate = 0, m_rate = 0)",
                v.lc0
            ),
        )
        .unit("m")
        .check(|x| x > 0.0, "{name} > 0 m"),
    )
}

pub fn lc_rate(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(
            name,
            vr,
            v.lc_rate,
            format!("l̇c (Eq 56), finite; lc(t) must stay > 0 over the run; section 5: {}", v.lc_rate),
        )
        .unit("m/s"),
    )
}

#[allow(non_snake_case)]
pub fn I0(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(name, vr, v.i0, format!("Ii: pitch moment of inertia at t = 0 (Eq 56), > 0; section 5: {}", v.i0))
            .unit("kg.m2")
            .check(|x| x > 0.0, "{name} > 0 kg.m2"),
    )
}

#[allow(non_snake_case)]
pub fn I_rate(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(
            name,
            vr,
            v.i_rate,
            format!("İ (Eq 56), finite; I(t) must stay > 0 over the run; section 5: {}", v.i_rate),
        )
        .unit("kg.m2/s"),
    )
}

pub fn m0(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(name, vr, v.m0, format!("mi: mass at t = 0 (Eq 56), > 0; section 5: {}", v.m0))
            .unit("kg")
            .check(|x| x > 0.0, "{name} > 0 kg"),
    )
}

pub fn m_rate(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(
            name,
            vr,
            v.m_rate,
            format!("ṁ (Eq 56), finite; m(t) must stay > 0 over the run; section 5: {}", v.m_rate),
        )
        .unit("kg/s"),
    )
}

pub fn thrust(name: &'static str, vr: u32) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(
            name,
            vr,
            v.thrust_nominal,
            format!("Thrust Tc (constant during the flight), > 0; section 5 nominal: {}", v.thrust_nominal),
        )
        .min(0.0)
        .unit("N")
        .check(|x| x > 0.0, "{name} > 0 N"),
    )
}

/// The deflection limit Δ̄; `role` says what it bounds in the FMU ("of the saturation (Eq 5)"
/// in the plant; the closed loop and the autopilot add σ of Eq 35).
pub fn delta_max(name: &'static str, vr: u32, role: &str) -> Shared<Parameter> {
    let v = VehicleData::case_study();
    Shared::new(
        fixed(
            name,
            vr,
            v.delta_max,
            format!("Deflection limit Δ̄ {role}, 0 < delta_max < π/2 (both ends excluded); section 5: 10 deg"),
        )
        .range(0.0, FRAC_PI_2)
        .unit("rad")
        .display("deg")
        .check(|x| x > 0.0 && x < FRAC_PI_2, "0 < {name} < pi/2 rad (both ends excluded)"),
    )
}

pub fn tau_a(name: &'static str, vr: u32, actuator: Actuator) -> Shared<Parameter> {
    let tau = VehicleData::case_study().tau_nominal;
    let (allowed, ok, expected): (&str, fn(f64) -> bool, &'static str) = match actuator {
        Actuator::IdealAllowed => {
            ("≥ 0; 0 = ideal actuator (Δ = Δc)", |x| x >= 0.0, "{name} >= 0 s (0 = ideal actuator)")
        }
        Actuator::LagRequired => (
            "> 0 (the backstepping law is designed for the lag; lv_plant's ideal actuator τa = 0 has no w form)",
            |x| x > 0.0,
            "{name} > 0 s (the backstepping law needs an actuator lag)",
        ),
    };
    Shared::new(
        fixed(name, vr, tau, format!("Actuator time constant τa (Eq 6), {allowed}; section 5.2 nominal: {tau}"))
            .min(0.0)
            .unit("s")
            .check(ok, expected),
    )
}

pub fn g(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(
        fixed(
            name,
            vr,
            VehicleData::case_study().g,
            "Gravitational acceleration in Eqs 1-2 (standard gravity; it does not enter Eqs 3-4), ≥ 0",
        )
        .min(0.0)
        .unit("m/s2")
        .check(|x| x >= 0.0, "{name} >= 0 m/s2"),
    )
}

pub fn theta0(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(fixed(name, vr, 0.0, "Θ(start time)").unit("rad").display("deg"))
}

pub fn q0(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(fixed(name, vr, 0.0, "Q(start time)").unit("rad/s").display("deg/s"))
}

/// Δ0, the actuator state at the start time; `note` says how the FMU uses it.
pub fn delta0(name: &'static str, vr: u32, note: &str) -> Shared<Parameter> {
    Shared::new(fixed(name, vr, 0.0, format!("Δ(start time), the actuator state{note}")).unit("rad").display("deg"))
}

pub fn u0(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(fixed(name, vr, 0.0, "U(start time)").unit("m/s"))
}

pub fn w0(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(fixed(name, vr, 0.0, "W(start time)").unit("m/s"))
}

/// The values of the plant parameters of this module (by name: the functions' names) that make
/// an FMU the given reference plant and initial state (for constant-G plants, the lc0, lc_rate,
/// I0, I_rate, m_rate that `Plant::constant_g` set): what a master sets to co-simulate a
/// scenario run with `lv_plant` or `lv_pitch_loop`.
pub fn parameters_for(p: &Plant, x0: &PlantState) -> Vec<(&'static str, f64)> {
    let v = &p.vehicle;
    vec![
        ("lc0", v.lc0),
        ("lc_rate", v.lc_rate),
        ("I0", v.i0),
        ("I_rate", v.i_rate),
        ("m0", v.m0),
        ("m_rate", v.m_rate),
        ("thrust", p.thrust),
        ("delta_max", v.delta_max),
        ("tau_a", p.tau_a),
        ("g", v.g),
        ("theta0", x0.theta),
        ("q0", x0.q),
        ("delta0", x0.delta),
        ("u0", x0.u),
        ("w0", x0.w),
    ]
}
