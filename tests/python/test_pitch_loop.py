"""lv_pitch_loop (plant + actuator + backstepping with the paper's κ in one FMU, w form) through
fmpy, as an importer runs it: `simulate_fmu(..., fmi_type='ModelExchange')` with fmpy's default
CVode settings (nothing but the FMU's DefaultExperiment) and `fmi_type='CoSimulation'`
(Radau IIA inside doStep, fmpy's default communication step):

(a) the stiff corner Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13 s⁻² (constant: lc0 = 1, lc_rate = 0,
    I0 = Tc/G, I_rate = 0, m_rate = 0, as `Plant::constant_g`), τa = 2.75 s, 60 s:
    |Θ̃(60 s)| < 1e-9 rad;
(b) 20 samples of I3 (the case study's fig6 runs, seed 1): Θ(t) within 1e-8 rad of the
    reference engine's continuous loop (`lvfmu simulate --engine reference`, Δ form, Radau IIA),
    the sample parameters from `lvfmu monte-carlo --set I3` (runs.csv, round-trip numbers).

CVode's statistics are read from its own counters (CVodeGetNumSteps, CVodeGetNumRhsEvals
through fmpy's bundled SUNDIALS, observed after each of fmpy's solver steps; no setting is
changed) and reported in the terminal summary with the wall times."""
import csv
import ctypes
import math
import time

import fmpy
import fmpy.sundials
import numpy as np
import pytest
from fmpy.sundials.libraries import sundials_cvode

import ssp_util
from conftest import REPORT

FMU_ID = "lv_pitch_loop"
THRUST = 11500.0  # section 5's nominal thrust (the FMU's default `thrust`)
REF_DT = 0.02  # reference output grid; fmpy's ME (0.1 s) and CS (0.08 s) grids are on it

_steps = sundials_cvode.CVodeGetNumSteps
_steps.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]
_rhs = sundials_cvode.CVodeGetNumRhsEvals
_rhs.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]


@pytest.fixture
def cvode_stats(monkeypatch):
    """fmpy's CVodeSolver, observed: its counters after every step (settings untouched)."""
    stats = {}

    class Observed(fmpy.sundials.CVodeSolver):
        def step(self, t, t_next):
            r = super().step(t, t_next)
            n = ctypes.c_long()
            _steps(self.cvode_mem, ctypes.byref(n))
            stats["steps"] = n.value
            _rhs(self.cvode_mem, ctypes.byref(n))
            stats["rhs"] = n.value
            return r

    monkeypatch.setattr(fmpy.sundials, "CVodeSolver", Observed)
    return stats


def constant_g(g, tau_a, theta0, q0):
    """Start values of a constant-G run (lv-reference `Plant::constant_g`)."""
    return {"lc0": 1.0, "lc_rate": 0.0, "I0": 1.0 * THRUST / g, "I_rate": 0.0, "m_rate": 0.0,
            "tau_a": tau_a, "theta0": theta0, "q0": q0}


def simulate(fmu_paths, fmi_type, start_values):
    t0 = time.perf_counter()
    res = fmpy.simulate_fmu(str(fmu_paths[FMU_ID]), fmi_type=fmi_type, start_values=start_values,
                            output=["theta", "q", "delta", "delta_c", "y"])
    return res, time.perf_counter() - t0


def test_default_experiment_is_what_fmpy_uses(fmu_paths):
    md = fmpy.read_model_description(str(fmu_paths[FMU_ID]))
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.tolerance)) == (0.0, 60.0, 1e-10)
    assert len(md.derivatives) == 5 and md.modelExchange.providesDirectionalDerivative
    nominal = {d.variable.derivative.name: float(d.variable.derivative.nominal or 1.0) for d in md.derivatives}
    assert nominal["delta_dev"] == 1e-8


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_stiff_corner_converges(fmu_paths, cvode_stats, fmi_type):
    res, wall = simulate(fmu_paths, fmi_type, constant_g(1.13, 2.75, math.pi, 0.1))
    assert res["time"][-1] == pytest.approx(60.0, abs=1e-9)
    err = abs(res["theta"][-1])  # Θc = 0
    assert np.all(np.isfinite(res["theta"])) and np.max(np.abs(res["delta"])) < math.radians(10.0)
    assert err < 1e-9, f"{fmi_type}: |theta_err(60 s)| = {err:.3e}"
    solver = (f"CVode {cvode_stats['steps']} steps, {cvode_stats['rhs']} derivative evaluations"
              if fmi_type == "ModelExchange" else f"Radau IIA in doStep, {len(res) - 1} communication steps")
    REPORT.append(f"lv_pitch_loop stiff corner, fmpy {fmi_type}: |theta_err(60 s)| = {err:.2e} rad, "
                  f"max |delta| {math.degrees(np.max(np.abs(res['delta']))):.3f} deg, {solver}, {wall:.3f} s wall")


@pytest.fixture(scope="module")
def i3_samples(tmp_path_factory):
    """The 20 fig6 samples (seed 1): parameters from `lvfmu monte-carlo` (runs.csv), the
    reference engine's Θ(t) from `lvfmu simulate --engine reference`."""
    out = tmp_path_factory.mktemp("i3")
    ssp_util.lvfmu("monte-carlo", "--set", "I3", "--samples", 20, "--seed", 1, "--threads", 1, "--no-plots",
                   "--out", out / "mc")
    with open(out / "mc" / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 20
    samples = []
    for r in rows:
        k = int(r["index"])
        path = out / f"ref-{k}.csv"
        ssp_util.lvfmu("simulate", "--scenario", "fig6", "--engine", "reference", "--samples", 20, "--seed", 1,
                       "--sample", k, "--output-step", REF_DT, "--out", path)
        ref = np.genfromtxt(path, delimiter=",", names=True)
        p = {n: float(r[n]) for n in ("theta0", "q0", "G", "tau_a")}
        # The CSV starts at the sample's state (a check that both commands mean the same sample).
        assert abs(ref["theta"][0] - p["theta0"]) < 1e-11 and abs(ref["G"][0] - p["G"]) < 1e-11
        samples.append((r["id"], p, ref))
    return samples


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_i3_samples_agree_with_the_reference_engine(fmu_paths, i3_samples, cvode_stats, fmi_type):
    worst, walls, steps = 0.0, [], []
    for sid, p, ref in i3_samples:
        res, wall = simulate(fmu_paths, fmi_type, constant_g(p["G"], p["tau_a"], p["theta0"], p["q0"]))
        walls.append(wall)
        steps.append(cvode_stats.get("steps", 0))
        idx = np.round(res["time"] / REF_DT).astype(int)
        assert np.allclose(idx * REF_DT, res["time"], rtol=0, atol=1e-9) and idx[-1] == len(ref) - 1
        d = float(np.max(np.abs(res["theta"] - ref["theta"][idx])))
        assert d < 1e-8, f"{sid} ({fmi_type}): max |theta_fmu - theta_reference| = {d:.3e} rad"
        assert abs(res["theta"][-1]) < 1e-9, f"{sid}: final error {res['theta'][-1]:.3e}"
        worst = max(worst, d)
    solver = (f"CVode {min(steps)}-{max(steps)} steps per run" if fmi_type == "ModelExchange"
              else "Radau IIA in doStep")
    REPORT.append(f"lv_pitch_loop, 20 samples of I3, fmpy {fmi_type} vs the reference engine's continuous loop: "
                  f"max |dtheta| = {worst:.2e} rad, {solver}, wall {min(walls):.3f}-{max(walls):.3f} s per run")
