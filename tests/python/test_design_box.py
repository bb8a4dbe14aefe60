"""Issue 9: the autopilot FMUs design their gains for the user's vehicle (fmpy).

- A third-party plant (the pythonfmu model of test_third_party.py) with G = 2.67 s⁻², τa = 0.1 s,
  Δ̄ = 10 deg, from Θ = 120 deg, paired with `lv_backstepping` whose box is set to that vehicle
  (G_min = G_max = 2.67, tau_a_min = tau_a_max = 0.1), h = 10 ms, 60 s. Measured: with the box
  alone the design is safe from 180 deg (κ1 = 0.8·coth(h/(2τa))/B̄ = 0.13) — no NaN, |Δ| ≤ Δ̄
  after 1 s — but too slow to converge within 60 s; with `theta_err_max` = 120 deg (the largest
  attitude error this run needs) κ1 = 0.50 and it converges. Both are tested as measured.
  With the scheduled sampled set (`gain_set` = 2: Δc = −κ1·(Δ − v*(z)), safe from any attitude
  error with κ1 = 0.8·coth(h/(2τa)) = 16.0) the box alone converges within 60 s (the issue's
  Must show).
- The design is logged in category `logInfo` and readable as calculatedParameters.
- Bad boxes are refused with messages naming the parameter.
"""
import ctypes
import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

import cosim
import test_third_party
from conftest import AUTOPILOT_FMU, REPORT

LOGGER6 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                           ctypes.c_char_p)

G, TAU, DMAX = 2.67, 0.1, math.radians(10.0)
VEHICLE_BOX = {"G_min": G, "G_max": G, "tau_a_min": TAU, "tau_a_max": TAU, "delta_max": DMAX}


@pytest.fixture(scope="module")
def vehicle_fmu(tmp_path_factory):
    d = tmp_path_factory.mktemp("pythonfmu-vehicle")
    src = d / "third_party_pitch.py"
    src.write_text(test_third_party.MODEL)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(src), "-d", str(d)],
                   check=True, capture_output=True, cwd=d)
    fmus = list(d.glob("*.fmu"))
    assert len(fmus) == 1, fmus
    return fmus[0]


def fly(vehicle_fmu, ap_params):
    plant = {"G": G, "tau_a": TAU, "delta_max": DMAX, "theta0": math.radians(120.0), "q0": 0.0}
    c = cosim.Case("vehicle-backstepping", "backstepping", plant, program=False, t_end=60.0,
                   ap_params=ap_params)
    p, a = cosim.make_pair(c, plant_path=vehicle_fmu, validate=False)
    r = cosim.closed_loop(c, p, a)
    k1, h_design, rho = a.get(["kappa_sampled_1", "h_design", "rho_sampled"])
    p.free()
    a.free()
    return c, r, k1, h_design, rho


def _summary(c, r, k1, rho, label):
    ok, err, _ = cosim.converged(c, r)
    after = r.t >= 1.0
    dmax = float(np.max(np.abs(r.delta[after])))
    REPORT.append(f"vehicle G = {G}, tau_a = {TAU} s from 120 deg, lv_backstepping {label}: kappa_sampled_1 = "
                  f"{k1:.4f}, rho = {rho:.6f}; converged within 60 s: {ok}; |theta(60 s)| = "
                  f"{math.degrees(abs(r.theta[-1])):.3g} deg; max|delta| after 1 s {math.degrees(dmax):.2f} deg")
    return ok, dmax


def test_memoryless_set_on_the_vehicle_box_is_refused_at_10_ms_naming_the_step():
    """Measured before the step rule (issue 18): the memory-less set designed safe from 180 deg
    (κ1 = 0.8·coth(h/(2τa))/B̄ = 0.13) never diverged but did not converge within 60 s. Now the FMU
    refuses the step it cannot certify, naming the step, the box and the longest certified one."""
    f = Logged(AUTOPILOT_FMU["backstepping"])
    f.set(VEHICLE_BOX | {"gain_set": 0, "theta_err_max": math.pi})
    f.fmu.enterInitializationMode()
    f.fmu.exitInitializationMode()
    # κ1 = 0.8·coth(h/(2τa))/B̄, B̄ = (1 + π² + 0.5²)², designed at the first step
    with pytest.raises(Exception):
        f.fmu.doStep(0.0, cosim.H)
    errors = f.errors()
    for needle in ["communication step h = 0.01 s is not certified for gain_set = 0", f"G in [{G}, {G}]",
                   f"tau_a in [{TAU}, {TAU}]", "theta_err_max = 3.14159"]:
        assert needle in errors, errors
    assert "the longest step certified there is" in errors or "no step in [0.0001, 0.01] s" in errors, errors
    REPORT.append(f"vehicle box, memory-less set at 10 ms: {errors}")
    f.fmu.freeInstance()


def test_vehicle_box_defaults_converge_within_60_s_with_the_bound(vehicle_fmu):
    """The defaults (gain_set = 3, the lag-aware braking set) on the vehicle box alone: its inner
    gain κ1 = min(10, 0.25/(1 − e^(−h/τa)))."""
    c, r, k1, h_design, rho = fly(vehicle_fmu, VEHICLE_BOX)
    assert r.failed_at is None, r.reason
    assert k1 == pytest.approx(min(10.0, 0.25 / -math.expm1(-cosim.H / TAU)), rel=1e-12)
    ok, _ = _summary(c, r, k1, rho, "defaults, box only")
    assert ok
    assert float(np.max(np.abs(r.delta))) <= DMAX


def test_vehicle_box_with_theta_err_max_120_deg_converges_within_60_s(vehicle_fmu):
    c, r, k1, h_design, rho = fly(vehicle_fmu, VEHICLE_BOX | {"gain_set": 0, "theta_err_max": math.radians(120.0)})
    assert r.failed_at is None, r.reason
    b = (1 + (2 * math.pi / 3) ** 2 + 0.25) ** 2
    assert k1 == pytest.approx(0.8 / math.tanh(cosim.H / (2 * TAU)) / b, rel=1e-12)
    ok, dmax = _summary(c, r, k1, rho, "theta_err_max = 120 deg")
    assert ok
    assert dmax <= DMAX


def test_vehicle_box_alone_with_the_scheduled_set_converges_within_60_s(vehicle_fmu):
    c, r, k1, h_design, rho = fly(vehicle_fmu, VEHICLE_BOX | {"gain_set": 2})
    assert r.failed_at is None, r.reason
    assert h_design == cosim.H
    # the inner multiplier a − (1 − a)·κ1 no longer depends on z: κ1 = 0.8·coth(h/(2τa)) (B̄ = 1)
    assert k1 == pytest.approx(0.8 / math.tanh(cosim.H / (2 * TAU)), rel=1e-12)
    ok, dmax = _summary(c, r, k1, rho, "gain_set = 2 (scheduled set), box only")
    assert np.all(np.isfinite(r.theta)) and np.all(np.isfinite(r.delta))
    assert ok
    assert dmax <= DMAX


class Logged:
    """An FMU2Slave with a logger that records (status, category, message)."""

    def __init__(self, fmu_id):
        self.messages = []
        self.md, d = cosim.unpack(cosim.fmu_path(fmu_id))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        # Our FMUs call logger(env, name, status, category, "%s", message): a fixed-arity function
        # with the message as a sixth argument receives it (System V x86-64 passes the variadic
        # pointer like a named one). fmpy's addLoggerProxy is not used: it keeps the Python
        # callback in a process-wide C global, which outlives this object.
        self._logger6 = LOGGER6(self._log)
        cb = fmi2CallbackFunctions()
        cb.logger = ctypes.cast(self._logger6, fmi2CallbackLoggerTYPE)
        cb.allocateMemory = defaultCallbacks.allocateMemory
        cb.freeMemory = defaultCallbacks.freeMemory
        self.cb = cb
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=d,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="logged")
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)

    def _log(self, env, name, status, category, fmt, message):
        assert fmt == b"%s"
        self.messages.append((status, category.decode(), message.decode()))

    def set(self, values):
        for n, x in values.items():
            if self.types[n] == "Integer":
                self.fmu.setInteger([self.vr[n]], [int(x)])
            else:
                self.fmu.setReal([self.vr[n]], [float(x)])

    def get(self, n):
        return self.fmu.getReal([self.vr[n]])[0]

    def errors(self):
        return " | ".join(m for s, _, m in self.messages if s >= 3)

    def info(self):
        return [m for _, c, m in self.messages if c == "logInfo"]


def test_design_is_logged_and_readable():
    f = Logged(AUTOPILOT_FMU["backstepping"])
    f.set(VEHICLE_BOX)
    f.fmu.enterInitializationMode()
    f.fmu.exitInitializationMode()
    assert f.get("kp") == pytest.approx(0.7 ** 2 / G, rel=1e-15)
    assert f.get("kd") == pytest.approx(2 * 0.8 * 0.7 / G, rel=1e-15)
    f.fmu.doStep(0.0, 0.001)
    assert f.get("h_design") == 0.001
    info = f.info()
    assert len(info) == 5, info
    assert "gain set in effect: lag-aware braking set (gain_set = 3)" in info[2] and "the default is" in info[2]
    # the braking set's corners run in step and one step late: 24
    assert "certified at h = 0.001 s" in info[3] and "24 of 24 corners pass" in info[3], info
    assert "Eq 59" in info[0] and "variant paper" in info[0]
    last = info[-1]
    assert "first fmi2DoStep" in last and f"kappa_sampled_1 = {f.get('kappa_sampled_1'):.6f}" in last, last
    assert "worst spectral radius" in last
    REPORT.append(f"lv_backstepping logInfo at the first step: {last}")
    f.fmu.terminate()
    f.fmu.freeInstance()


BAD = [
    ("backstepping", {"G_min": 0.0}, "exit", "G_min"),
    ("backstepping", {"G_min": 3.0, "G_max": 2.0}, "exit", "G_min ≤ G_max"),
    ("backstepping", {"tau_a_min": 0.5, "tau_a_max": 0.2}, "exit", "tau_a_min ≤ tau_a_max"),
    ("backstepping", {"tau_a_max": 10.0}, "exit", "tau_a_max"),
    ("backstepping", {"delta_max": 0.0}, "set", "delta_max"),
    ("backstepping", {"delta_max": 2.0}, "set", "delta_max"),
    ("backstepping", {}, "step", "communication step h = 0.1"),
    ("pd", {"G_min": 3.0, "G_max": 2.0}, "exit", "G_min <= G_max"),
    ("pd", {"G_min": -1.0}, "set", "G_min"),
]


@pytest.mark.parametrize("ap,values,where,needle", BAD, ids=[f"{b[0]}-{b[2]}-{i}" for i, b in enumerate(BAD)])
def test_bad_boxes_are_refused_naming_the_parameter(ap, values, where, needle):
    f = Logged(AUTOPILOT_FMU[ap])
    with pytest.raises(Exception):
        f.set(values)
        f.fmu.enterInitializationMode()
        f.fmu.exitInitializationMode()
        f.fmu.doStep(0.0, 0.1)
    errors = f.errors()
    assert needle in errors, errors
    if where == "set":
        assert "fmi2Set" in errors, errors
    elif where == "exit":
        assert "fmi2ExitInitializationMode" in errors, errors
    else:
        assert "fmi2DoStep" in errors, errors
    f.fmu.freeInstance()


def test_i4_corner_with_the_fmu_defaults_keeps_the_deflection_bound_and_converges():
    """Issue 18: the I4 corner Θ0 = −180 deg, Q0 = −0.1 rad/s, Tc = 10 400 N, τa = 2.25 s with the
    pitch program, lv_backstepping with every parameter at its default (gain_set = 3, the paper's
    box), h = 10 ms, through fmpy: measured 17.75 deg with the old defaults."""
    plant = {"thrust": 10400.0, "tau_a": 2.25, "theta0": -math.pi, "q0": -0.1}
    c = cosim.Case("i4-corner", "backstepping", plant, True, cosim.T_FINAL)
    p, a = cosim.make_pair(c)
    r = cosim.closed_loop(c, p, a)
    gain_set, = a.fmu.getInteger([a.vr["gain_set"]])
    p.free()
    a.free()
    assert r.failed_at is None, r.reason
    ok, err, _ = cosim.converged(c, r)
    dmax = float(np.max(np.abs(r.delta)))
    REPORT.append(f"I4 corner, lv_backstepping defaults (gain_set {gain_set}): max |delta| over every communication "
                  f"point {math.degrees(dmax):.3f} deg (bound 10), converged {ok}, final window error "
                  f"{math.degrees(err):.3g} deg")
    assert dmax <= DMAX
    assert ok
