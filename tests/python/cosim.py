"""A small co-simulation master on fmpy, shared by the fmpy-driven tests.

- `unpack(path)`: reads and extracts an FMU once per session (the pytest process).
- `Slave`: one FMU2Slave instance with name-based get/set, instantiated and initialized.
- `closed_loop(...)`: plant + autopilot with Gauss-Seidel coupling at each communication point
  t_k (read plant outputs, set autopilot inputs and θc(t_k), read the autopilot's delta_c, set
  the plant's delta_c, doStep both over [t_k, t_k+1]) — the same coupling as the reference
  crate's sampled loop (`lv_reference::sim::simulate_sampled`).
- `Case` / `case(...)`: the parameters of one run of the paper's scenarios, taken from the
  reference crate itself (`lvfmu case-study` report.json gives each sample's exact values).
- `reference(...)`: the reference crate's own sampled-loop simulation of the same run.
"""
from __future__ import annotations

import atexit
import functools
import json
import math
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2True, fmi2ValueReference

from conftest import AUTOPILOT_FMU, FMU_DIR, LVFMU, PLANT_ID, ROOT

H = 0.01
"""Communication step of every closed-loop run, s (the sampled gain set is designed for it)."""
SEED = 1
SAMPLES = 3
"""Size of the sample sets drawn (the same set for `lvfmu case-study` and `lvfmu simulate`)."""
T_FINAL = 575.0
THRUST_NOMINAL = 1.15e4

_UNPACKED: dict = {}


def fmu_path(fmu_id: str) -> str:
    return str(FMU_DIR / f"{fmu_id}.fmu")


def unpack(path, validate: bool = True):
    """(model description, unzip directory) of an FMU, extracted once per process."""
    key = str(path)
    if key not in _UNPACKED:
        md = read_model_description(key, validate=validate)
        d = extract(key)
        atexit.register(shutil.rmtree, d, True)
        _UNPACKED[key] = (md, d)
    return _UNPACKED[key]


class Slave:
    """One Co-Simulation instance: instantiate, setupExperiment, parameters, initialization.

    `start_values` are set after instantiation (parameters and inputs), `inputs` again in
    initialization mode (the adaptive PD starts its reference model at the inputs seen at
    fmi2ExitInitializationMode)."""

    def __init__(self, path, start_values=None, inputs=None, start_time=0.0, stop_time=None,
                 instance_name=None, validate=True):
        self.md, self.dir = unpack(path, validate)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name or self.md.coSimulation.modelIdentifier)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.set(start_values or {})
        self.fmu.enterInitializationMode()
        self.set(inputs or {})
        self.fmu.exitInitializationMode()

    def set(self, values: dict):
        for name, value in values.items():
            t = self.vars[name].type
            if t == "Real":
                self.fmu.setReal([self.vr[name]], [float(value)])
            elif t in ("Integer", "Enumeration"):
                self.fmu.setInteger([self.vr[name]], [int(value)])
            elif t == "Boolean":
                self.fmu.setBoolean([self.vr[name]], [bool(value)])
            else:
                raise TypeError(f"{name}: {t}")

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def real_port(self, names):
        return RealPort(self, names)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


class Clock:
    """Accumulates the wall time spent inside the FMUs' C functions, per function."""

    def __init__(self):
        self.seconds = 0.0
        self.calls = 0
        self.by_function: dict = {}

    def add(self, name, dt):
        self.seconds += dt
        self.calls += 1
        s, n = self.by_function.get(name, (0.0, 0))
        self.by_function[name] = (s + dt, n + 1)


class RealPort:
    """A fixed list of Real variables with prebuilt ctypes arrays, called through the
    FMU2Slave's own ctypes function pointers (`fmu._functions`), status checked. Much cheaper
    per call than FMU2Slave.getReal/setReal, which build the arrays at every call. With a
    `Clock`, the time inside each C call is added to it."""

    def __init__(self, slave: Slave, names):
        self.n = len(names)
        self.vrs = (fmi2ValueReference * self.n)(*[slave.vr[x] for x in names])
        self.buf = (fmi2Real * self.n)()
        self.comp = slave.fmu.component
        self.label = slave.md.coSimulation.modelIdentifier
        f = slave.fmu._functions
        self._get, self._set, self._step = f["fmi2GetReal"], f["fmi2SetReal"], f["fmi2DoStep"]

    def get(self, clock: Clock | None = None):
        if clock is None:
            s = self._get(self.comp, self.vrs, self.n, self.buf)
        else:
            t0 = time.perf_counter()
            s = self._get(self.comp, self.vrs, self.n, self.buf)
            clock.add(self.label + ".fmi2GetReal", time.perf_counter() - t0)
        if s > 1:
            raise FmiError(f"fmi2GetReal returned status {s}")
        return self.buf

    def set(self, values, clock: Clock | None = None):
        buf = self.buf
        for i, v in enumerate(values):
            buf[i] = v
        if clock is None:
            s = self._set(self.comp, self.vrs, self.n, buf)
        else:
            t0 = time.perf_counter()
            s = self._set(self.comp, self.vrs, self.n, buf)
            clock.add(self.label + ".fmi2SetReal", time.perf_counter() - t0)
        if s > 1:
            raise FmiError(f"fmi2SetReal of {list(values)} returned status {s}")

    def step(self, t, h, clock: Clock | None = None):
        if clock is None:
            s = self._step(self.comp, t, h, fmi2True)
        else:
            t0 = time.perf_counter()
            s = self._step(self.comp, t, h, fmi2True)
            clock.add(self.label + ".fmi2DoStep", time.perf_counter() - t0)
        if s > 1:
            raise FmiError(f"fmi2DoStep at t = {t} returned status {s}")


class FmiError(RuntimeError):
    """An FMI call returned fmi2Error or worse."""


# ---------------------------------------------------------------------------------------------
# Guidance (reference/src/guidance.rs)

THETA_A = math.radians(10.0)
THETA_B = math.radians(40.0)


def pitch_program(t: float) -> float:
    """Θc(t): 10 → 40 deg, C¹ cubic blend over 575 s (as `PitchProgram::theta_c`)."""
    s = min(max(t / T_FINAL, 0.0), 1.0)
    return THETA_A + (THETA_B - THETA_A) * s * s * (3.0 - 2.0 * s)


def pitch_program_rate(t: float) -> float:
    s = t / T_FINAL
    if not 0.0 <= s <= 1.0:
        return 0.0
    return (THETA_B - THETA_A) * 6.0 * s * (1.0 - s) / T_FINAL


# ---------------------------------------------------------------------------------------------
# Scenarios (reference/src/scenario.rs)

@dataclass
class Case:
    """One run: plant start values, autopilot, command, length and convergence criterion."""
    id: str
    autopilot: str
    plant: dict
    program: bool
    t_end: float
    ap_params: dict = field(default_factory=dict)

    def theta_c(self, t):
        return pitch_program(t) if self.program else 0.0

    def theta_c_rate(self, t):
        return pitch_program_rate(t) if self.program else 0.0

    @property
    def criterion(self):
        """(window s, |Θ−Θc| bound rad, |Q−Θ̇c| bound rad/s) of lv_reference::sim::Convergence."""
        if self.program:
            return 57.5, math.radians(0.5), math.radians(0.05)
        return 10.0, 1e-3, 1e-3


@functools.lru_cache(maxsize=None)
def case_study_samples():
    """Each run's sample (exact values, serde_json prints them round-trip) from the reference
    crate's case study with the same seed and set size as the tests' `lvfmu simulate` calls."""
    out = pathlib_tmp("case-study")
    subprocess.run([str(LVFMU), "case-study", "--engine", "reference", "--samples", str(SAMPLES),
                    "--seed", str(SEED), "--out", out], check=True, capture_output=True)
    with open(f"{out}/report.json") as f:
        report = json.load(f)
    samples = {}
    for fig, entry in report.items():
        if not fig.startswith("fig") or not isinstance(entry, dict):
            continue
        groups = [entry] + [v for v in entry.values() if isinstance(v, dict)]
        for g in groups:
            for r in g.get("runs", []):
                samples[r["id"]] = r["sample"]
    return samples


def pathlib_tmp(prefix):
    d = tempfile.mkdtemp(prefix=f"lvfmu-{prefix}-")
    atexit.register(shutil.rmtree, d, True)
    return d


def constant_g_plant(g, tau_a):
    """Plant::constant_g: lc = 1 m, Tc = Tc0, I = lc·Tc/G, m constant."""
    return {"lc0": 1.0, "lc_rate": 0.0, "I0": 1.0 * THRUST_NOMINAL / g, "I_rate": 0.0,
            "m_rate": 0.0, "thrust": THRUST_NOMINAL, "tau_a": tau_a}


CASE_STUDY_GAINS = {"pd": {"gains": 1}, "backstepping": {"gains": 1, "gain_set": 0}}
"""Autopilot parameters of the case study's runs: the paper's gains (`gains` = 1: the manual
gains, whose defaults are the case study's kp = 0.43, kd = 0.99, κ and sampled κ1) with the
memory-less sampled set (`gain_set` = 0, command limit on), as the reference engine's sampled loop
and `lvfmu case-study` fly them; by default the FMUs design their own (gain_set = 3, the braking set)."""


def case(fig: str, autopilot: str | None = None, sample: int = 0, t_end: float | None = None) -> Case:
    """The run `lvfmu simulate --scenario fig --sample K --samples 3 --seed 1` picks."""
    c = _case(fig, autopilot, sample, t_end)
    c.ap_params = dict(CASE_STUDY_GAINS.get(c.autopilot, {}))
    return c


def _case(fig: str, autopilot: str | None, sample: int, t_end: float | None) -> Case:
    s = case_study_samples()
    if fig in ("fig3", "fig6"):
        rid = f"{fig}-s{sample:02d}"
        p = s[rid]
        tau = p.get("tau_a", 0.0)
        plant = constant_g_plant(p["G"], tau) | {"theta0": p["theta0"], "q0": p["q0"]}
        ap = "pd" if fig == "fig3" else "backstepping"
        return Case(rid, ap, plant, False, t_end or 60.0)
    if fig in ("fig4", "fig7"):
        rid = f"{fig}-s{sample:02d}"
        p = s[rid]
        plant = {"thrust": p["thrust"], "tau_a": p.get("tau_a", 0.0), "theta0": p["theta0"], "q0": p["q0"]}
        ap = "pd" if fig == "fig4" else "backstepping"
        return Case(rid, ap, plant, True, t_end or T_FINAL)
    # single runs: Θ0 = Q0 = 0, Tc = Tc0, Eq 56
    rid = f"{fig}-{autopilot}"
    p = s[rid]
    plant = {"thrust": THRUST_NOMINAL, "tau_a": p["tau_a"], "theta0": 0.0, "q0": 0.0}
    return Case(rid, autopilot, plant, True, t_end or T_FINAL)


# ---------------------------------------------------------------------------------------------
# The master

PLANT_OUT = ["theta", "q", "delta"]
AP_IN = {"pd": ["theta", "q", "theta_c"], "adaptive-pd": ["theta", "q", "theta_c"],
         "backstepping": ["theta", "q", "delta", "theta_c"]}


@dataclass
class Result:
    t: np.ndarray
    theta: np.ndarray
    q: np.ndarray
    delta: np.ndarray
    delta_c: np.ndarray
    theta_c: np.ndarray
    failed_at: float | None = None
    reason: str | None = None
    wall: float = 0.0
    in_fmus: float = 0.0
    calls: int = 0


def make_pair(c: Case, plant_path=None, ap_path=None, validate=True):
    plant = Slave(plant_path or fmu_path(PLANT_ID), start_values=c.plant, stop_time=c.t_end,
                  validate=validate)
    th, q, d = plant.get(PLANT_OUT)
    m = {"theta": th, "q": q, "delta": d, "theta_c": c.theta_c(0.0)}
    names = AP_IN[c.autopilot]
    inputs = {n: m[n] for n in names}
    ap = Slave(ap_path or fmu_path(AUTOPILOT_FMU[c.autopilot]), start_values=c.ap_params | inputs,
               inputs=inputs, stop_time=c.t_end, validate=validate)
    return plant, ap


def closed_loop(c: Case, plant: Slave | None = None, ap: Slave | None = None, k0: int = 0,
                k_end: int | None = None, clock: Clock | None = None) -> Result:
    """Gauss-Seidel co-simulation from t_{k0} to t_{k_end} (t_k = k·h, the last = t_end), one
    row per communication point (Θ, Q, Δ read from the plant, Δc from the autopilot at t_k,
    and the plant's state at the end). A failing call (status > warning: a doStep, or the plant
    refusing an out-of-range delta_c) ends the run and is recorded in `failed_at`/`reason`."""
    if plant is None:
        plant, ap = make_pair(c)
    steps = round(c.t_end / H)
    k_end = steps if k_end is None else k_end
    po = plant.real_port(PLANT_OUT)
    pi = plant.real_port(["delta_c"])
    ai = ap.real_port(AP_IN[c.autopilot])
    ao = ap.real_port(["delta_c"])
    with_delta = c.autopilot == "backstepping"
    n = k_end - k0 + 1
    rows = np.full((n, 6), np.nan)
    failed, reason = None, None
    theta_c = c.theta_c
    t0 = time.perf_counter()
    j = 0
    for k in range(k0, k_end):
        t = k * H
        t_next = c.t_end if k + 1 == steps else (k + 1) * H
        th, q, d = po.get(clock)
        tc = theta_c(t)
        try:
            ai.set((th, q, d, tc) if with_delta else (th, q, tc), clock)
            dc = ao.get(clock)[0]
            rows[j] = (t, th, q, d, dc, tc)
            j += 1
            pi.set((dc,), clock)
            po.step(t, t_next - t, clock)
            ao.step(t, t_next - t, clock)
        except FmiError as e:
            failed, reason = t, str(e)
            break
    if failed is None:
        t = c.t_end if k_end == steps else k_end * H
        th, q, d = po.get(clock)
        rows[j] = (t, th, q, d, np.nan, theta_c(t))
        j += 1
    wall = time.perf_counter() - t0
    rows = rows[:j]
    return Result(*rows.T, failed_at=failed, reason=reason, wall=wall,
                  in_fmus=clock.seconds if clock else 0.0, calls=clock.calls if clock else 0)


def converged(c: Case, r: Result) -> tuple[bool, float, float]:
    """lv_reference::sim::summarize: (converged, max |Θ−Θc|, max |Q−Θ̇c|) over the window."""
    window, th_tol, q_tol = c.criterion
    complete = r.failed_at is None and abs(r.t[-1] - c.t_end) < 1e-9 and np.all(np.isfinite(r.theta)) \
        and np.all(np.isfinite(r.q))
    if not complete:
        return False, math.inf, math.inf
    sel = r.t >= c.t_end - window - 1e-9
    e = np.max(np.abs(r.theta[sel] - r.theta_c[sel]))
    rate = np.array([c.theta_c_rate(t) for t in r.t[sel]])
    eq = np.max(np.abs(r.q[sel] - rate))
    return bool(e <= th_tol and eq <= q_tol), float(e), float(eq)


# ---------------------------------------------------------------------------------------------
# The reference crate's own sampled loop

def reference(fig: str, autopilot: str, sample: int = 0) -> dict:
    """`lvfmu simulate --engine reference --sampled --step 0.01` of the same run, as columns."""
    out = pathlib_tmp("ref") + "/ref.csv"
    # CASE_STUDY_GAINS's memory-less set (without --gain-set the sampled loop flies the FMU's
    # default, the braking set).
    subprocess.run([str(LVFMU), "simulate", "--engine", "reference", "--sampled", "--step", str(H),
                    "--scenario", fig, "--sample", str(sample), "--samples", str(SAMPLES),
                    "--seed", str(SEED), "--autopilot", autopilot, "--gain-set", "sampled", "--out", out],
                   check=True, capture_output=True)
    with open(out) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
