"""The 16 corners of the initial-condition boxes I3 and I4 (issue 26), flown with lv_backstepping's
every default through three masters, and the figures measured on each run.

- I3: Θ̃0 = ±180 deg, Q0 = ±0.1 rad/s, G ∈ {G̲, Ḡ} (the exact range, `UncertaintyBox::g_exact`:
  1.0·10 400/9200 = 1.1304 and 1.5·12 700/4700 = 4.0532 s⁻²), τa ∈ {2.25, 2.75} s; constant G
  (`Plant::constant_g`: lc = 1 m, I = lc·Tc/G, no rates), Θc = 0, 60 s.
- I4: Θ0 = ±180 deg, Q0 = ±0.1 rad/s, Tc ∈ {10 400, 12 700} N, τa ∈ {2.25, 2.75} s; the
  time-varying plant (lv_plant's defaults) and the pitch program Θc(t) (10 → 40 deg, lv_guidance's
  default profile 1), 575 s. Θ̃0 = Θ0 − Θc(0) = 170 or −190 deg.

Masters (h = 10 ms):
- fmpy, Gauss-Seidel (`cosim.closed_loop`): the autopilot sees this step's plant outputs and
  Θc(t_k) (Python's `pitch_program`, the same cubic blend), the plant gets this step's Δc.
- libcosim and Ecos, Jacobi (test_masters.py's docstring): Δc reaches the plant one step late;
  for I4 lv_guidance is a third FMU, guidance::theta_c → ap::theta_c.

The autopilot gets no start value except the inputs the connection sets (fmpy: its inputs
before initialization, as `cosim.make_pair` does; the masters: none).

Figures per run (`metrics`), from the values at every communication point:
- err_end: |Θ − Θc| at the end (converged: < 0.5 deg);
- max_delta: max |Δ| (≤ Δ̄ = 10 deg);
- overshoot: max over the run of −sgn(Θ̃0)·Θ̃(t), 0 if Θ never passes Θc, against s0 (`s0`);
- settling: the last time |Θ − Θc| > 0.5 deg (0 if never);
- tv: the total variation of clip(Δc, ±Δ̄), deg.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

import cosim
from conftest import AUTOPILOT_FMU, FMUS, PLANT_ID

H = 0.01
DELTA_MAX = math.radians(10.0)
G_LO = 1.0 * 1.04e4 / 9200.0  # G̲ = lc_min·Tc_min/I_max
G_HI = 1.5 * 1.27e4 / 4700.0  # Ḡ = lc_max·Tc_max/I_min
TAU_A = (2.25, 2.75)
THRUST = (1.04e4, 1.27e4)
Q0 = 0.1
THETA0 = math.pi
BAND = math.radians(0.5)  # converged / settled band on |Θ − Θc|
GUIDANCE_ID = next(f["id"] for f in FMUS if f["role"] == "guidance")
BACKSTEPPING_ID = AUTOPILOT_FMU["backstepping"]


@dataclass(frozen=True)
class Corner:
    box: str  # "I3" or "I4"
    id: str
    plant: dict  # lv_plant start values
    program: bool  # Θc(t) = the pitch program (I4) or 0 (I3)
    t_end: float

    @property
    def theta_err0(self):
        return self.plant["theta0"] - (cosim.pitch_program(0.0) if self.program else 0.0)

    @property
    def q0(self):
        return self.plant["q0"]

    @property
    def steps(self):
        return int(round(self.t_end / H))


def _sgn(x) -> int:
    x = float(x)
    return (x > 0.0) - (x < 0.0)


def corners(box: str) -> list[Corner]:
    out = []
    for th in (-THETA0, THETA0):
        for q in (-Q0, Q0):
            for tau in TAU_A:
                if box == "I3":
                    for g in (G_LO, G_HI):
                        plant = cosim.constant_g_plant(g, tau) | {"theta0": th, "q0": q}
                        cid = f"I3 th{math.degrees(th):+.0f} q{q:+.1f} G{g:.4f} tau{tau}"
                        out.append(Corner("I3", cid, plant, False, 60.0))
                else:
                    for tc in THRUST:
                        plant = {"thrust": tc, "tau_a": tau, "theta0": th, "q0": q}
                        cid = f"I4 th{math.degrees(th):+.0f} q{q:+.1f} Tc{tc:.0f} tau{tau}"
                        out.append(Corner("I4", cid, plant, True, cosim.T_FINAL))
    return out


def towards(c: Corner) -> bool:
    """Q0 points towards Θc (reduces |Θ̃|)."""
    return _sgn(c.q0) == -_sgn(c.theta_err0)


# ------------------------------------------------------------------------- s0, independently

def s0(theta_err0: float, q0: float, g: float = G_LO, tau_a: float = TAU_A[1], delta_max: float = DELTA_MAX,
       dt: float = 1e-3) -> float:
    """The excursion past Θc that no law can avoid: full braking Δc = −Δ̄·sgn(Q0) from (Θ̃0, Q0,
    Δ0 = 0) with the weakest G and the slowest actuator, Θ̇ = Q, Q̇ = G sin Δ, τa Δ̇ = Δc − Δ,
    RK4 at `dt` until Q changes sign; the largest excursion past 0 on the side opposite to Θ̃0
    (for Θ̃0 = 0: on the side Q0 points to), rad; 0 when Q0 is 0 or points away from Θc."""
    sq = _sgn(q0)
    side = -_sgn(theta_err0) if theta_err0 != 0 else sq  # the side that counts as "past"
    if sq == 0 or (theta_err0 != 0 and sq != side):
        return 0.0
    dc = -delta_max * sq

    def f(th, q, d):
        return q, g * math.sin(d), (dc - d) / tau_a

    th, q, d = theta_err0, q0, 0.0
    worst = side * th
    for _ in range(int(600.0 / dt)):
        a1, b1, c1 = f(th, q, d)
        a2, b2, c2 = f(th + 0.5 * dt * a1, q + 0.5 * dt * b1, d + 0.5 * dt * c1)
        a3, b3, c3 = f(th + 0.5 * dt * a2, q + 0.5 * dt * b2, d + 0.5 * dt * c2)
        a4, b4, c4 = f(th + dt * a3, q + dt * b3, d + dt * c3)
        th += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        q += dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        d += dt / 6.0 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
        worst = max(worst, side * th)
        if _sgn(q) != sq:
            return max(0.0, worst)
    raise RuntimeError("full braking did not stop Q in 600 s")


# ------------------------------------------------------------------------- figures

def metrics(c: Corner, t, theta, theta_c, delta, delta_c) -> dict:
    e = theta - theta_c
    side = -_sgn(c.theta_err0)
    over = max(0.0, float(np.max(side * e)))
    outside = np.nonzero(np.abs(e) > BAND)[0]
    settling = float(t[outside[-1]]) if outside.size else 0.0
    dc = np.clip(delta_c, -DELTA_MAX, DELTA_MAX)
    return {
        "err_end": abs(float(e[-1])),
        "converged": bool(abs(e[-1]) < BAND),
        "max_delta": float(np.max(np.abs(delta))),
        "max_delta_c": float(np.max(np.abs(delta_c))),
        "overshoot": over,
        "s0": s0(c.theta_err0, c.q0),
        "settling": settling,
        "tv": math.degrees(float(np.sum(np.abs(np.diff(dc))))),
        "finite": bool(all(np.all(np.isfinite(x)) for x in (theta, delta, delta_c))),
    }


# ------------------------------------------------------------------------- the three masters

def run_fmpy(fmu_paths, c: Corner) -> dict:
    """Gauss-Seidel through fmpy (cosim.closed_loop), rows at t_k, k = 0..N (Δc up to N−1)."""
    case = cosim.Case(c.id, "backstepping", dict(c.plant), c.program, c.t_end)
    plant, ap = cosim.make_pair(case, plant_path=str(fmu_paths[PLANT_ID]), ap_path=str(fmu_paths[BACKSTEPPING_ID]))
    try:
        r = cosim.closed_loop(case, plant, ap)
    finally:
        plant.free()
        ap.free()
    assert r.failed_at is None, (c.id, r.failed_at, r.reason)
    return {"t": r.t, "theta": r.theta, "theta_c": r.theta_c, "delta": r.delta, "delta_c": r.delta_c[:-1]}


def _models(c: Corner):
    m = {"plant": PLANT_ID, "ap": BACKSTEPPING_ID}
    if c.program:
        m["guidance"] = GUIDANCE_ID
    return m


def _connections(c: Corner):
    conns = [("plant", v, "ap", v) for v in ("theta", "q", "delta")] + [("ap", "delta_c", "plant", "delta_c")]
    if c.program:
        conns.append(("guidance", "theta_c", "ap", "theta_c"))
    return conns


RECORD = (("plant", "theta"), ("plant", "delta"), ("ap", "delta_c"))


def _columns(c: Corner, rec: dict) -> dict:
    n = c.steps
    t = np.arange(1, n + 1) * H
    theta_c = rec["guidance::theta_c"] if c.program else np.zeros(n)
    return {"t": t, "theta": rec["plant::theta"], "theta_c": theta_c, "delta": rec["plant::delta"],
            "delta_c": rec["ap::delta_c"]}


def _record(c: Corner):
    return RECORD + ((("guidance", "theta_c"),) if c.program else ())


def run_libcosim(fmu_paths, c: Corner) -> dict:
    """libcosim's fixed-step (Jacobi) algorithm; the recorded values at t_k, k = 1..N."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.FATAL)
    n = c.steps
    ex = CosimExecution.from_step_size(int(round(H * 1e9)))
    idx = {inst: ex.add_local_slave(CosimLocalSlave(str(fmu_paths[fid]), inst)) for inst, fid in _models(c).items()}
    assert min(idx.values()) >= 0, "libcosim could not load the FMUs"
    vars_ = {inst: {v.name.decode(): v for v in ex.slave_variables(i)} for inst, i in idx.items()}
    for name, value in c.plant.items():
        assert ex.real_initial_value(idx["plant"], vars_["plant"][name].reference, float(value)), name
    for so, sv, si, svi in _connections(c):
        rc = ex.connect_real_variables(idx[so], vars_[so][sv].reference, idx[si], vars_[si][svi].reference)
        assert rc == 0, (so, sv, si, svi)
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    assert ex.add_observer(obs)
    rec = _record(c)
    for inst, name in rec:
        assert obs.start_time_series(idx[inst], vars_[inst][name].reference, CosimVariableType.REAL)
    assert ex.simulate_until(int(round(c.t_end * 1e9))), ex.status()
    out = {}
    for inst, name in rec:
        tp, steps, values = obs.time_series_real_samples(idx[inst], vars_[inst][name].reference, from_step=1,
                                                         sample_count=n)
        assert list(steps) == list(range(1, n + 1)), (inst, name)
        out[f"{inst}::{name}"] = np.array(values)
    return _columns(c, out)


def run_ecos(fmu_paths, c: Corner) -> dict:
    """Ecos's fixed_step_algorithm (Jacobi), stepped from Python; the values at t_k, k = 1..N."""
    import ecospy

    ecospy.EcosLib.set_log_level("warn")
    n = c.steps
    rec = [f"{inst}::{name}" for inst, name in _record(c)]
    out = {key: np.empty(n) for key in rec}
    with ecospy.EcosSimulationStructure() as ss:
        for inst, fid in _models(c).items():
            ss.add_model(inst, str(fmu_paths[fid]))
        for so, sv, si, svi in _connections(c):
            ss.make_real_connection(f"{so}::{sv}", f"{si}::{svi}")
        params = {f"plant::{name}": float(value) for name, value in c.plant.items()}
        assert ss.add_parameter_set("initial", params)
        with ecospy.EcosSimulation(structure=ss, step_size=H) as sim:
            assert sim.init(parameter_set="initial"), ecospy.EcosLib.get_last_error()
            for key, value in params.items():
                assert sim.get_real(key) == value, key
            get = sim.get_real
            step = sim.step
            cols = [(get, key, out[key]) for key in rec]
            for k in range(n):
                step()
                for g, key, values in cols:
                    values[k] = g(key)
            assert math.isclose(sim.get_time(), n * H, rel_tol=1e-12), sim.get_time()
            sim.terminate()
    return _columns(c, out)


MASTERS = {"fmpy": run_fmpy, "libcosim": run_libcosim, "ecos": run_ecos}


def fly(fmu_paths, master: str, c: Corner) -> dict:
    t0 = time.perf_counter()
    cols = MASTERS[master](fmu_paths, c)
    m = metrics(c, cols["t"], cols["theta"], cols["theta_c"], cols["delta"], cols["delta_c"])
    m["wall"] = time.perf_counter() - t0
    return m
