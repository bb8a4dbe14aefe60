"""Model Exchange through fmpy (CVode): every FMU has both interfaces, and the plant integrated
by fmpy's CVode agrees with (a) an independent quadrature of Eq 3 (ideal actuator), (b) the
reference crate's plant integrated by lv-reference's Dormand–Prince at rtol 1e-12 inside the
Co-Simulation doStep (actuator lag, a run through both saturation corners)."""
import math

import fmpy
import numpy as np
import pytest
from conftest import FMU_IDS, PLANT_ID, REPORT

# δc steps through the saturation (Δ̄ = 10 deg = 0.1745 rad) and back: time events for fmpy.
SIGNAL = np.array(
    [(0.0, 0.05), (2.0, 0.05), (2.0, 0.3), (5.0, 0.3), (5.0, -0.3), (8.0, -0.3), (8.0, 0.0), (10.0, 0.0)],
    dtype=[("time", np.float64), ("delta_c", np.float64)],
)


def _count_calls(counts):
    def log(s):
        name = s.split("(")[0]
        counts[name] = counts.get(name, 0) + 1

    return log


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_both_interfaces_in_one_fmu(fmu_paths, fmu_id):
    md = fmpy.read_model_description(str(fmu_paths[fmu_id]))
    assert md.coSimulation.modelIdentifier == fmu_id and md.modelExchange.modelIdentifier == fmu_id
    n_states = {"lv_plant": 5, "lv_adaptive_pd": 5, "lv_pitch_loop": 5}.get(fmu_id, 0)
    assert len(md.derivatives) == n_states
    for d in md.derivatives:
        assert d.variable.derivative is not None and d.variable.derivative.variability == "continuous"
    # lv_backstepping has no states but gives ∂(delta_c, y)/∂inputs (the coupled-ME master's Jacobian).
    dd = n_states > 0 or fmu_id == "lv_backstepping"
    assert md.modelExchange.providesDirectionalDerivative == dd


def _at(res, times):
    return res[[np.where(np.round(res["time"], 9) == t)[0][-1] for t in times]]


def test_plant_me_ideal_actuator_matches_eq3_quadrature(fmu_paths):
    """τa = 0: Θ̈ = G(t) sin(sat δc(t)) with Eq 56's G, integrated here by a cumulative trapezoid
    on 3 µs grids per segment of constant δc (independent of the FMU)."""
    counts = {}
    res = fmpy.simulate_fmu(
        str(fmu_paths[PLANT_ID]),
        fmi_type="ModelExchange",
        stop_time=10.0,
        output_interval=0.01,
        relative_tolerance=1e-10,
        start_values={"tau_a": 0.0},
        input=SIGNAL,
        output=["theta", "q", "delta"],
        fmi_call_logger=_count_calls(counts),
    )
    dm = math.radians(10.0)
    q = th = 0.0
    for (t0, t1, dc) in [(0.0, 2.0, 0.05), (2.0, 5.0, 0.3), (5.0, 8.0, -0.3), (8.0, 10.0, 0.0)]:
        # Each segment on its own grid (δc is smooth inside it): trapezoid error ~1e-13.
        t = np.linspace(t0, t1, 1_000_001)
        g = (1.0 + 8.70e-4 * t) * 1.15e4 / (9200.0 - 7.83 * t)
        qdot = g * math.sin(min(max(dc, -dm), dm))
        qs = q + np.concatenate([[0.0], np.cumsum(0.5 * (qdot[1:] + qdot[:-1]) * np.diff(t))])
        th = th + float(np.sum(0.5 * (qs[1:] + qs[:-1]) * np.diff(t)))
        q = float(qs[-1])
    err = abs(res["theta"][-1] - th)
    REPORT.append(f"plant ME (tau_a = 0, CVode rtol 1e-10) vs Eq 3 quadrature: |dTheta(10 s)| = {err:.2e} rad, "
                  f"{counts.get('fmi2GetDerivatives', 0)} derivative evaluations")
    assert err < 1e-7, (res["theta"][-1], th)
    assert abs(res["q"][-1] - q) < 1e-7


@pytest.mark.parametrize("rtol, bound", [(1e-6, 1e-4), (1e-8, 2e-6), (1e-10, 5e-8)])
def test_plant_me_matches_the_reference_integration(fmu_paths, rtol, bound):
    """τa = 0.5 s: Δ lags δc through both saturation corners. CVode (fmpy's defaults but the
    tolerance) against the Co-Simulation run of the same binary (lv-reference's plant and
    Dormand–Prince at rtol 1e-12, error per 10 ms step ≤ 8e-12 rad)."""
    kw = dict(input=SIGNAL, start_values={"tau_a": 0.5}, stop_time=10.0, output_interval=0.01,
              output=["theta", "q", "delta"])
    cs = fmpy.simulate_fmu(str(fmu_paths[PLANT_ID]), fmi_type="CoSimulation", **kw)
    counts = {}
    me = fmpy.simulate_fmu(str(fmu_paths[PLANT_ID]), fmi_type="ModelExchange", relative_tolerance=rtol,
                           fmi_call_logger=_count_calls(counts), **kw)
    assert np.max(np.abs(cs["delta"])) > math.radians(10.0) * 1.5, "the run must saturate"
    times = np.intersect1d(np.round(me["time"], 9), np.round(cs["time"], 9))
    assert len(times) >= 1000
    a, b = _at(me, times), _at(cs, times)
    err = float(np.max(np.abs(a["theta"] - b["theta"])))
    REPORT.append(f"plant ME (tau_a = 0.5 s, saturating) CVode rtol {rtol:g}: max |dTheta| = {err:.2e} rad vs the "
                  f"reference integration, {counts.get('fmi2GetDerivatives', 0)} derivative evaluations")
    assert err < bound
    assert float(np.max(np.abs(a["delta"] - b["delta"]))) < bound
