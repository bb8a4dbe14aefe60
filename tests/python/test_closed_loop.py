"""Closed loops of the paper's scenarios co-simulated through fmpy (plant FMU + autopilot FMU,
Gauss-Seidel coupling at h = 10 ms, see cosim.py) against the reference crate's own sampled loop
of the same run (`lvfmu simulate --engine reference --sampled --step 0.01`).

Agreement tolerance, 1e-9 rad on Θ at every communication point. Both sides hold Δc over each
step and integrate the same right-hand side (lv_reference::plant::Plant::derivatives) with the
same Dormand–Prince 5(4) at rtol 1e-12, atol 1e-14 — the FMUs run the reference crate's code, and
the reference loop restarts its integrator at every communication step exactly as each doStep
starts a fresh one seeded with the last proposed step size (`Integrator::restart`). What remains
is the CSV's 13 significant digits (≤ 5e-13 rad). 1e-9 is ~1000× that and well below the
smallest coupling or parameter error (measured on Fig 4/7 sample 0: θc one step late 1.4e-5 rad,
κ1 off by 0.1 % 1.2e-4 rad, τa off by 1e-6 relative 1.0e-7 rad).

Unstable runs amplify the CSV's rounding exponentially, so they are compared with the same
tolerance only while the vehicle is under control: until |Θ − Θc| first exceeds 1 rad (Fig 5's
PD, Fig 10's adaptive PD). Over the whole of these runs both engines must give the same verdict
(converges or not). Fig 9's adaptive PD (a burst of growing oscillation around t ≈ 300-400 s,
then recovery) is compared over the whole run.

The backstepping autopilot runs with the case study's memory-less sampled set (`gain_set` = 0:
κ(y) = κ1·y with the case study's κ1 for 10 ms and the command limit |Δc| ≤ Δ̄, as the reference's
sampled loop; the FMU's default is gain_set = 2), which converges slower than the paper's κ:
the constant-command runs of Fig 6 are therefore run for 120 s here (the paper's and the
reference's 60 s runs are compared over their 60 s) and the criterion's last 10 s are
[110, 120] s.
"""
import math

import numpy as np
import pytest

import cosim
from conftest import PLANT_ID, REPORT

TOL_THETA = 1e-9
"""rad; see the module docstring."""
LOST_CONTROL = 1.0
"""rad of |Θ − Θc| beyond which an unstable run is no longer compared point by point."""

# (figure, autopilot, sample, expected to converge)
RUNS = (
    [("fig3", "pd", k, True) for k in range(3)]
    + [("fig4", "pd", k, True) for k in range(3)]
    + [("fig5", "pd", 0, False)]
    + [("fig6", "backstepping", k, True) for k in range(3)]
    + [("fig7", "backstepping", k, True) for k in range(3)]
    + [("fig9", "pd", 0, True), ("fig9", "adaptive-pd", 0, True)]
    + [("fig10", "adaptive-pd", 0, False), ("fig10", "backstepping", 0, True)]
)
COMPARE_UNTIL: dict = {}


def _id(run):
    fig, ap, k, _ = run
    return f"{fig}-{ap}-s{k}"


@pytest.mark.parametrize("run", RUNS, ids=_id)
def test_closed_loop_matches_reference(run):
    fig, ap, k, expect = run
    c = cosim.case(fig, ap, k, t_end=120.0 if fig == "fig6" else None)
    r = cosim.closed_loop(c)
    ref = cosim.reference(fig, ap, k)

    # The run is the reference's run: same initial state and (via G, mass) the same plant.
    assert abs(r.theta[0] - ref["theta"][0]) <= 1e-12 * max(1.0, abs(ref["theta"][0]))
    assert abs(r.q[0] - ref["q"][0]) <= 1e-12

    # Convergence (lv_reference::sim::Convergence) on the FMU run, and the same verdict as the
    # reference crate's sampled loop.
    ok, err, rate = cosim.converged(c, r)
    assert ok == expect, (c.id, ok, err, rate, r.reason)
    if fig != "fig6":  # the reference's Fig 6 runs last 60 s; ours 120 s (see the docstring)
        rc = cosim.Result(ref["time"], ref["theta"], ref["q"], ref["delta"], ref["delta_c"], ref["theta_c"])
        assert cosim.converged(c, rc)[0] == expect

    # Point-by-point agreement on Θ (rows are the same communication points t_k).
    n = min(len(r.t), len(ref["time"]))
    assert np.max(np.abs(r.t[:n] - ref["time"][:n])) < 1e-9
    assert np.max(np.abs(r.theta_c[:n] - ref["theta_c"][:n])) < 1e-12
    d = np.abs(r.theta[:n] - ref["theta"][:n])
    upto = n
    if not expect or (fig, ap) in COMPARE_UNTIL:
        lost = np.abs(ref["theta"][:n] - ref["theta_c"][:n]) > LOST_CONTROL
        upto = int(np.argmax(lost)) if lost.any() else n
        if (fig, ap) in COMPARE_UNTIL:
            upto = min(upto, int(np.searchsorted(r.t[:n], COMPARE_UNTIL[(fig, ap)])))
    compared = float(np.max(d[:upto]))
    whole = float(np.nanmax(d)) if np.isfinite(d).any() else math.nan
    note = f"max|dTheta| {compared:.2e} rad on [0, {r.t[upto - 1]:.2f}] s"
    if upto < n:
        note += f", {whole:.2e} over the common {r.t[n - 1]:.1f} s"
    if r.failed_at is not None:
        note += f"; FMU run stopped at t = {r.failed_at:.2f} s: {r.reason}"
    REPORT.append(f"closed loop {c.id} ({ap}): converged={ok} err={math.degrees(err):.3g} deg; {note}; "
                  f"fmpy {r.wall:.2f} s")
    assert compared < TOL_THETA, note


# ---------------------------------------------------------------------------------------------
# The plant alone: fmpy.simulate_fmu with a time-varying input table.

STEPS = [(0.0, 0.30), (1.5, -0.05), (3.0, 0.12)]
"""δc(t) in rad: a step sequence (t_start, value); the first and last steps drive the actuator
beyond Δmax = 10 deg = 0.1745 rad, so the saturation of Eq 5 is entered and left."""
T_OPEN = 4.5


def _delta_pieces(tau, delta_max):
    """The exact Δ(t) of Eq 6 for the step sequence: per step (a, b, c, Δ(a)), with Δ(t) =
    c + (Δ(a) − c)·exp(−(t − a)/τ) (τ > 0) or Δ = c (ideal actuator), and the times where Δ
    crosses ±Δmax (kinks of sat(Δ))."""
    pieces, kinks, d = [], [], 0.0
    ends = [s[0] for s in STEPS[1:]] + [T_OPEN]
    for (a, c), b in zip(STEPS, ends):
        if tau == 0.0:
            d = c
        pieces.append((a, b, c, d))
        kinks.append(a)
        if tau > 0.0:
            for bound in (delta_max, -delta_max):
                ratio = (bound - c) / (d - c) if d != c else -1.0
                if 0.0 < ratio < 1.0:
                    s = a - tau * math.log(ratio)
                    if a < s < b:
                        kinks.append(s)
            d = c + (d - c) * math.exp(-(b - a) / tau)
    return pieces, kinks


def _analytic(times, tau, md):
    """Θ and Q of Eqs 3-4 by quadrature: Q(t) = Q0 + ∫ G sin(sat Δ), Θ(t) = Θ0 + ∫ Q, with the
    exact Δ(t), G(t) = lc(t)·Tc/I(t) of Eq 56, and 12-point Gauss-Legendre on every interval
    between output times and kinks (the integrand is smooth on each: exact to rounding)."""
    p = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    pieces, kinks = _delta_pieces(tau, p["delta_max"])

    def f(s, a, c, da):
        """G(s)·sin(sat Δ(s)) on the step starting at a (value c, Δ(a) = da)."""
        d = np.full(s.shape, c) if tau == 0.0 else c + (da - c) * np.exp(-(s - a) / tau)
        g = (p["lc0"] + p["lc_rate"] * s) * p["thrust"] / (p["I0"] + p["I_rate"] * s)
        return g * np.sin(np.clip(d, -p["delta_max"], p["delta_max"]))

    bp = np.unique(np.concatenate([times, kinks]))
    x, w = np.polynomial.legendre.leggauss(12)
    u, v = bp[:-1], bp[1:]
    half = 0.5 * (v - u)
    mid = 0.5 * (u + v)
    s = mid[:, None] + half[:, None] * x[None, :]
    fs = np.empty_like(s)
    for a, b, c, da in pieces:  # each interval lies inside one step (step times are breakpoints)
        m = (mid >= a) & (mid < b)
        fs[m] = f(s[m], a, c, da)
    i1 = np.sum(w * fs, axis=1) * half
    i2 = np.sum(w * (v[:, None] - s) * fs, axis=1) * half
    q = p["q0"] + np.concatenate([[0.0], np.cumsum(i1)])
    theta = p["theta0"] + np.concatenate([[0.0], np.cumsum((v - u) * q[:-1] + i2)])
    idx = np.searchsorted(bp, times)
    return theta[idx], q[idx]


@pytest.mark.parametrize("tau", [0.0, 0.4])
def test_plant_alone_follows_a_step_sequence(fmu_paths, tau):
    """fmpy.simulate_fmu of the plant FMU with an input table of steps in δc (at communication
    points, where fmpy's CS master switches them: it holds each input over a step, so a step
    table is represented exactly, a ramp would not be), ideal and τa = 0.4 s actuators, Θ0 =
    0.2 rad, Q0 = −0.05 rad/s, Eq 56's time-varying G: Θ and Q against the quadrature of
    `_analytic`, which shares no code with the FMU. Tolerance 1e-9: the FMU integrates at rtol
    1e-12 (global error ≲ 1e-11 over the 450 steps), the quadrature is exact to rounding."""
    import fmpy

    start = {"tau_a": tau, "theta0": 0.2, "q0": -0.05}
    rows = []
    for (a, c), b in zip(STEPS, [s[0] for s in STEPS[1:]] + [T_OPEN]):
        rows += [(a, c), (b, c)]
    signal = np.array(rows, dtype=[("time", np.float64), ("delta_c", np.float64)])
    res = fmpy.simulate_fmu(fmu_paths[PLANT_ID], start_time=0.0, stop_time=T_OPEN, output_interval=0.01,
                            start_values=start, input=signal, output=["theta", "q", "delta", "delta_sat"])
    md = fmpy.read_model_description(str(fmu_paths[PLANT_ID]))
    for v in md.modelVariables:
        if v.name in start:
            v.start = str(start[v.name])
    theta, q = _analytic(res["time"], tau, md)
    assert res["time"][-1] == pytest.approx(T_OPEN)
    if tau > 0:
        assert np.max(np.abs(res["delta"])) > math.radians(10.0), "the saturation was not entered"
    eth = float(np.max(np.abs(res["theta"] - theta)))
    eq = float(np.max(np.abs(res["q"] - q)))
    REPORT.append(f"plant alone, step sequence, tau_a = {tau}: max|dTheta| {eth:.2e} rad, max|dQ| {eq:.2e} rad/s")
    assert eth < 1e-9 and eq < 1e-9, (eth, eq)


# ---------------------------------------------------------------------------------------------
# Timing (printed in the terminal summary, never asserted: speed targets belong in benchmarks)

def test_time_of_an_fmpy_closed_loop_and_the_share_inside_the_fmus():
    """Fig 4 sample 0 (plant + PD, 575 s at h = 10 ms, 57 500 communication steps), three ways:
    through FMU2Slave's public getReal/setReal/doStep (which build ctypes arrays at every
    call), through cosim's prebuilt ctypes arrays on the same function pointers, and the latter
    with every C call timed (doStep/getReal/setReal of both FMUs) — the time inside our FMUs.
    The reference crate's own sampled loop (`lvfmu simulate`, whole process) for scale."""
    import time

    c = cosim.case("fig4", "pd", 0)
    plant, ap = cosim.make_pair(c)
    pf, af = plant.fmu, ap.fmu
    p_out = [plant.vr[n] for n in cosim.PLANT_OUT]
    p_in, a_in, a_out = [plant.vr["delta_c"]], [ap.vr[n] for n in ("theta", "q", "theta_c")], [ap.vr["delta_c"]]
    steps = round(c.t_end / cosim.H)
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * cosim.H
        t_next = c.t_end if k + 1 == steps else (k + 1) * cosim.H
        th, q, _ = pf.getReal(p_out)
        af.setReal(a_in, [th, q, cosim.pitch_program(t)])
        pf.setReal(p_in, af.getReal(a_out))
        pf.doStep(t, t_next - t)
        af.doStep(t, t_next - t)
    public = time.perf_counter() - t0
    theta_public = pf.getReal(p_out)[0]
    plant.free()
    ap.free()

    fast = cosim.closed_loop(c)
    clock = cosim.Clock()
    timed = cosim.closed_loop(c, clock=clock)
    assert theta_public == fast.theta[-1] == timed.theta[-1]
    t0 = time.perf_counter()
    cosim.reference("fig4", "pd", 0)
    rust = time.perf_counter() - t0

    per = ", ".join(f"{name} {s:.3f} s/{n} calls ({1e6 * s / n:.1f} us)" for name, (s, n) in sorted(clock.by_function.items()))
    REPORT.append(f"timing fig4-s00 plant+PD, 575 s at h = 10 ms ({steps} steps): fmpy FMU2Slave public API "
                  f"{public:.2f} s; prebuilt ctypes arrays {fast.wall:.2f} s; with the C calls timed {timed.wall:.2f} s "
                  f"of which inside the FMUs {clock.seconds:.2f} s ({100 * clock.seconds / timed.wall:.0f} %, "
                  f"{clock.calls} calls); reference sampled loop (lvfmu simulate, process + CSV) {rust:.2f} s")
    REPORT.append(f"timing per C function: {per}")
