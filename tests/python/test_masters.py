"""The closed loop (plant + PD, plant + backstepping FMUs) under two more FMI 2.0 masters,
libcosim (libcosimpy 0.0.6, FMI Library inside) and Ecos (ecospy 0.7.2, fmi4c inside), each
compared with the same loop run step by step through fmpy's FMU2Slave.

Loop: plant theta -> autopilot theta, plant q -> autopilot q, plant delta -> backstepping delta,
autopilot delta_c -> plant delta_c; theta_c is not connected, it is the autopilot's input held at
the value set before initialization (0.5 rad, a step command: neither master has a
Python-driven input signal); theta0 = 0, thrust 1.15e4 N, communication step h = 10 ms.

Coupling scheme of both masters (read from their C++ sources, confirmed bit for bit below):
**Jacobi**. At every communication point t_k, every FMU gets the inputs transferred at the end
of the previous step, all FMUs run doStep(t_k, h) (in parallel), and only then are all outputs
read and copied to the connected inputs.
- libcosim `fixed_step_algorithm::do_step`: each simulator does set_variables / fmi2DoStep /
  get_variables in a thread pool, then `calculate_and_transfer()` after all have finished.
- Ecos `fixed_step_algorithm::step`: each instance does apply_sets / fmi2DoStep / apply_gets
  (std::execution::par), then `simulation::step` runs `transferData()` on every connection.
  (Ecos then sets the new inputs and re-reads the outputs once more, which refreshes the value
  `get_real` reports for a direct-feedthrough output such as pd::delta_c, but the next step's
  doStep overwrites that before anything is transferred: the plant still sees the value read
  after the autopilot's doStep.)
Because the autopilots' delta_c is a direct feedthrough of their inputs, and an autopilot's
inputs during [t_k, t_k+1] are the plant outputs at t_k, the value read after its doStep is
delta_c(plant outputs at t_k), and the plant applies it over [t_k+1, t_k+2]: the command is one
communication step late. Initialization is the same in both: in initialization mode the FMUs
exchange values N = 2 times (set inputs, get outputs, transfer), then exitInitializationMode,
get outputs, transfer; so the plant's first two steps both use delta_c(theta0, q0, delta0).

`_fmpy_loop(..., "jacobi", clock)` below replays exactly that sequence of FMI calls, and with
the master's own clock, i.e. the same double arguments of fmi2DoStep: libcosim keeps time as
int64 nanoseconds and hands over t_k = (k*10^7 ns)/1e9 with step size t_k+1 - t_k (so h varies in
the last bit); Ecos hands over a running double sum t_k+1 = t_k + h. Same FMU binaries, same
calls, same arguments: the same arithmetic, and the traces come out bit-identical (measured max
|dtheta| = 0 for every case, both masters). TOL_AGREE = 1e-12 rad (2e-12 of the 0.5 rad step)
only leaves room for last-bit effects: with the plain clock t_k = k*h instead of the master's,
the difference is already 1e-16..1e-14 rad over 120 s, because time enters the plant through
G(t) = lc(t)*Tc/I(t) and the step size through the integrator. A coupling-scheme mismatch is 9
orders of magnitude larger: the Gauss-Seidel loop (no delay) differs from both masters by
1.3e-3..2.1e-3 rad, and the test checks that it stays far outside TOL_AGREE.
"""
import math
import shutil
import time

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from conftest import AUTOPILOT_FMU, PLANT_ID, REPORT

try:
    import ecospy
except OSError as e:  # libecosc.so links libtbb.so.12
    raise ImportError(f"ecospy cannot load its C library ({e}); install it with: apt-get install libtbb12") from e

H = 0.01  # communication step, s
THETA_C = 0.5  # rad
TOL_CONVERGED = 1e-3  # |theta(T) - theta_c|, rad
TOL_AGREE = 1e-12  # max |theta_master - theta_fmpy| over the run, rad (module docstring)


def _clock_libcosim(n):
    """(t_k, h_k), k = 0..n-1, as libcosim passes them: int64 ns converted to s, h = difference."""
    ns = int(round(H * 1e9))
    t = [(k * ns) / 1e9 for k in range(n + 1)]
    return [(t[k], t[k + 1] - t[k]) for k in range(n)]


def _clock_ecos(n):
    """(t_k, h_k) as Ecos passes them: a running double sum of h."""
    out, t = [], 0.0
    for _ in range(n):
        out.append((t, H))
        t += H
    return out


def _clock_plain(n):
    return [(k * H, H) for k in range(n)]


CLOCKS = {"libcosim": _clock_libcosim, "ecos": _clock_ecos, "plain": _clock_plain}

def _plant_start(tau_a):
    return {"tau_a": tau_a, "theta0": 0.0, "thrust": 1.15e4}


# name -> (autopilot FMU id, plant start values, stop time, autopilot inputs fed by the plant,
# autopilot start values)
CASES = {
    # τa = 0: ideal actuator; 0.3 s: within the PD's stability bound τa < kd/kp = 2.3 s
    "pd-tau0": (AUTOPILOT_FMU["pd"], _plant_start(0.0), 60.0, ["theta", "q"], {"theta_c": THETA_C}),
    "pd-tau0.3": (AUTOPILOT_FMU["pd"], _plant_start(0.3), 60.0, ["theta", "q"], {"theta_c": THETA_C}),
    # the sampled gain set (gain_set = 0) is slow: 120 s
    "backstepping-tau2.5": (AUTOPILOT_FMU["backstepping"], _plant_start(2.5), 120.0, ["theta", "q", "delta"],
                            {"theta_c": THETA_C, "gain_set": 0}),
}

# lv_backstepping with every default (no gain_set, no gains, theta_c = 0: the lag-aware braking
# set designed by the FMU for the first step's h) turning the stage from -180 deg, -0.1 rad/s
# with the slowest actuator of the paper's box (tau_a 2.25 s) and thrust 10 400 N.
DEFAULT_CASES = {
    "backstepping-defaults-180deg": (AUTOPILOT_FMU["backstepping"],
                                     {"tau_a": 2.25, "theta0": -math.pi, "q0": -0.1, "thrust": 10400.0}, 60.0,
                                     ["theta", "q", "delta"], {}),
}
ALL_CASES = {**CASES, **DEFAULT_CASES}
DEFAULT_TOL_END = math.radians(0.5)  # |theta(T) - theta_c| of the default cases, rad
# Total variation of delta_c over the run, deg: certify's argued bound (R7), two full turns' worth
# of swings 8*delta_max (one turn that brakes in time needs about 4*delta_max).
DEFAULT_TV_MAX = 8 * 10.0
DELTA_MAX = math.radians(10.0)  # the plant's (and the autopilot's) default delta_max


def _connections(case):
    """(source instance, source variable, sink instance, sink variable)."""
    _, _, _, fed, _ = ALL_CASES[case]
    return [("plant", v, "ap", v) for v in fed] + [("ap", "delta_c", "plant", "delta_c")]


def _start_values(case):
    _, plant, _, _, ap = ALL_CASES[case]
    return {"plant": plant, "ap": ap}


def _steps(case):
    return int(round(ALL_CASES[case][2] / H))


# ---------------------------------------------------------------- fmpy reference

def _fmpy_loop(fmu_paths, case, scheme, clock="plain"):
    """The loop through fmpy's FMU2Slave; returns theta at t_k = k*h, k = 1..N. `clock` names
    the (t_k, h_k) sequence handed to fmi2DoStep (CLOCKS).

    scheme "jacobi": the masters' sequence (module docstring). "gauss-seidel": at t_k the
    autopilot gets the plant outputs at t_k and its delta_c is applied by the plant over
    [t_k, t_k+1] (no delay); only used to show that TOL_AGREE tells the schemes apart."""
    ap_id = CASES[case][0]
    ids = {"plant": PLANT_ID, "ap": ap_id}
    conns = _connections(case)
    start = _start_values(case)
    fmus, vrs, types, dirs = {}, {}, {}, []
    for inst, fmu_id in ids.items():
        md = read_model_description(str(fmu_paths[fmu_id]))
        vrs[inst] = {v.name: v.valueReference for v in md.modelVariables}
        types[inst] = {v.name: v.type for v in md.modelVariables}
        dirs.append(extract(str(fmu_paths[fmu_id])))
        f = FMU2Slave(guid=md.guid, unzipDirectory=dirs[-1],
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=inst)
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        for name, value in start[inst].items():
            if types[inst][name] == "Integer":
                f.setInteger([vrs[inst][name]], [int(value)])
            else:
                f.setReal([vrs[inst][name]], [float(value)])
        fmus[inst] = f

    def get(inst, name):
        return fmus[inst].getReal([vrs[inst][name]])[0]

    def put(inst, name, value):
        fmus[inst].setReal([vrs[inst][name]], [value])

    n = _steps(case)
    times = CLOCKS[clock](n)
    theta = np.empty(n)
    try:
        if scheme == "jacobi":
            inputs = {(si, sv): None for (_, _, si, sv) in conns}

            def set_inputs():
                for (si, sv), value in inputs.items():
                    if value is not None:
                        put(si, sv, value)

            def get_and_transfer():
                outs = {(so, sv): get(so, sv) for (so, sv, _, _) in conns}
                for so, sv, si, svi in conns:
                    inputs[(si, svi)] = outs[(so, sv)]

            for f in fmus.values():
                f.enterInitializationMode()
            for _ in range(len(fmus)):
                set_inputs()
                get_and_transfer()
            for f in fmus.values():
                f.exitInitializationMode()
            get_and_transfer()
            for k in range(n):
                set_inputs()
                t, h = times[k]
                for f in fmus.values():
                    f.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                get_and_transfer()
                theta[k] = get("plant", "theta")
        elif scheme == "gauss-seidel":
            for f in fmus.values():
                f.enterInitializationMode()
            for f in fmus.values():
                f.exitInitializationMode()
            for k in range(n):
                for so, sv, si, svi in conns:
                    if so == "plant":
                        put(si, svi, get(so, sv))
                put("plant", "delta_c", get("ap", "delta_c"))
                t, h = times[k]
                for f in fmus.values():
                    f.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                theta[k] = get("plant", "theta")
        else:
            raise ValueError(scheme)
        for f in fmus.values():
            f.terminate()
    finally:
        for f in fmus.values():
            f.freeInstance()
        for d in dirs:
            shutil.rmtree(d, ignore_errors=True)
    return theta


_reference_cache = {}


def _reference(fmu_paths, case, scheme, clock):
    key = (case, scheme, clock)
    if key not in _reference_cache:
        _reference_cache[key] = _fmpy_loop(fmu_paths, case, scheme, clock)
    return _reference_cache[key]


# ---------------------------------------------------------------- the masters

RECORD = (("plant", "theta"),)  # what the masters record by default: "inst::var" -> values


def _libcosim_loop(fmu_paths, case, record=RECORD):
    """libcosim's fixed-step algorithm (h as int64 ns); the `record` variables (theta by default)
    at t_k, k = 1..N, from buffered time-series observers, as {"inst::var": array}."""
    # FMI Library logs "Start attribute is required ..." for the independent variable `time`
    # (an FMIL parser bug: modelon-community/fmi-library#21, fixed by PR #129; the FMI 2.0 spec
    # forbids a start there); only fatal messages are printed.
    log_output_level(CosimLogLevel.FATAL)
    ap_id = ALL_CASES[case][0]
    ex = CosimExecution.from_step_size(int(round(H * 1e9)))
    idx = {"plant": ex.add_local_slave(CosimLocalSlave(str(fmu_paths[PLANT_ID]), "plant")),
           "ap": ex.add_local_slave(CosimLocalSlave(str(fmu_paths[ap_id]), "ap"))}
    assert min(idx.values()) >= 0, "libcosim could not load the FMUs"
    vars_ = {inst: {v.name.decode(): v for v in ex.slave_variables(i)} for inst, i in idx.items()}
    for inst, values in _start_values(case).items():
        for name, value in values.items():
            v = vars_[inst][name]
            if CosimVariableType(v.type) == CosimVariableType.INTEGER:
                ok = ex.integer_initial_value(idx[inst], v.reference, int(value))
            else:
                ok = ex.real_initial_value(idx[inst], v.reference, float(value))
            assert ok, (inst, name)
    for so, sv, si, svi in _connections(case):
        rc = ex.connect_real_variables(idx[so], vars_[so][sv].reference, idx[si], vars_[si][svi].reference)
        assert rc == 0, (so, sv, si, svi)
    obs = CosimObserver.create_time_series(buffer_size=_steps(case) + 10)
    assert ex.add_observer(obs)
    for inst, name in record:
        assert obs.start_time_series(idx[inst], vars_[inst][name].reference, CosimVariableType.REAL)
    n = _steps(case)
    assert ex.simulate_until(int(round(ALL_CASES[case][2] * 1e9))), ex.status()
    out = {}
    for inst, name in record:
        # from step 1: libcosimpy trims the sample arrays at step number 0
        tp, steps, values = obs.time_series_real_samples(idx[inst], vars_[inst][name].reference, from_step=1,
                                                         sample_count=n)
        assert list(steps) == list(range(1, n + 1))
        assert tp[-1] == n * int(round(H * 1e9))
        out[f"{inst}::{name}"] = np.array(values)
    return out


def _ecos_loop(fmu_paths, case, record=RECORD):
    """Ecos's fixed_step_algorithm, stepped one communication step at a time from Python; the
    `record` variables (theta by default) at t_k, k = 1..N, as {"inst::var": array}."""
    ecospy.EcosLib.set_log_level("warn")
    ap_id = ALL_CASES[case][0]
    n = _steps(case)
    out = {f"{inst}::{name}": np.empty(n) for inst, name in record}
    with ecospy.EcosSimulationStructure() as ss:
        ss.add_model("plant", str(fmu_paths[PLANT_ID]))
        ss.add_model("ap", str(fmu_paths[ap_id]))
        for so, sv, si, svi in _connections(case):
            ss.make_real_connection(f"{so}::{sv}", f"{si}::{svi}")
        params = {f"{inst}::{name}": value for inst, values in _start_values(case).items()
                  for name, value in values.items()}
        assert ss.add_parameter_set("initial", params)
        with ecospy.EcosSimulation(structure=ss, step_size=H) as sim:
            assert sim.init(parameter_set="initial"), ecospy.EcosLib.get_last_error()
            for inst, values in _start_values(case).items():  # the parameter set did apply
                for name, value in values.items():
                    got = sim.get_integer(f"{inst}::{name}") if isinstance(value, int) else sim.get_real(f"{inst}::{name}")
                    assert got == value, (inst, name, got, value)
            for k in range(n):
                sim.step()
                for key, values in out.items():
                    values[k] = sim.get_real(key)
            assert math.isclose(sim.get_time(), n * H, rel_tol=1e-12), sim.get_time()
            sim.terminate()
    return out


MASTERS = {"libcosim": _libcosim_loop, "ecos": _ecos_loop}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("master", MASTERS)
def test_master_closed_loop_converges_and_agrees_with_fmpy(fmu_paths, master, case):
    theta = MASTERS[master](fmu_paths, case)["plant::theta"]
    assert theta.shape == (_steps(case),) and np.all(np.isfinite(theta)), master
    err_end = abs(theta[-1] - THETA_C)
    assert err_end < TOL_CONVERGED, f"{master} {case}: |theta(T) - theta_c| = {err_end:.3e} rad"

    ref = _reference(fmu_paths, case, "jacobi", master)
    d = float(np.max(np.abs(theta - ref)))
    d_plain = float(np.max(np.abs(theta - _reference(fmu_paths, case, "jacobi", "plain"))))
    print(f"{master} {case}: theta(T) = {theta[-1]:.15f}, max|dtheta| vs fmpy Jacobi = {d:.3e} rad "
          f"({d_plain:.3e} rad with the plain clock t_k = k*h)")
    assert d < TOL_AGREE, f"{master} {case}: max|theta - theta_fmpy_jacobi| = {d:.3e} rad > {TOL_AGREE:g}"

    # the tolerance separates the coupling schemes: Gauss-Seidel (no delay) is far off
    gs = _reference(fmu_paths, case, "gauss-seidel", "plain")
    d_gs = float(np.max(np.abs(theta - gs)))
    print(f"{master} {case}: max|dtheta| vs fmpy Gauss-Seidel = {d_gs:.3e} rad")
    assert d_gs > 1e3 * TOL_AGREE, f"{master} {case}: Gauss-Seidel within {d_gs:.3e} rad, the check is blind"


@pytest.mark.parametrize("case", DEFAULT_CASES)
@pytest.mark.parametrize("master", MASTERS)
def test_backstepping_defaults_turn_smoothly_one_step_late(fmu_paths, master, case):
    """lv_backstepping with every default (the lag-aware braking set, gain_set = 3) under the
    Jacobi masters, where delta_c reaches the plant one step late: the 180 deg turn converges,
    |delta| <= delta_max throughout, and delta_c is smooth — its total variation over the run is
    below DEFAULT_TV_MAX (the scheduled set, the previous default, banged +-delta_max at every step
    one step late: 28 749 deg in libcosim, 28 755 deg in Ecos, 79 deg past theta_c; the braking
    set measured 30.6 deg in both, 0.08 deg past theta_c, max|delta| 7.90 deg)."""
    rec = MASTERS[master](fmu_paths, case, record=(("plant", "theta"), ("plant", "delta"), ("ap", "delta_c")))
    theta, delta, dc = rec["plant::theta"], rec["plant::delta"], rec["ap::delta_c"]
    assert all(np.all(np.isfinite(x)) for x in (theta, delta, dc)), master
    theta_c = ALL_CASES[case][4].get("theta_c", 0.0)
    err_end = abs(theta[-1] - theta_c)
    max_delta = float(np.max(np.abs(delta)))
    max_dc = float(np.max(np.abs(dc)))
    tv = math.degrees(float(np.sum(np.abs(np.diff(dc)))))
    overshoot = math.degrees(max(0.0, float(np.max(theta - theta_c))))
    line = (f"{master} {case}: |theta(T) - theta_c| = {math.degrees(err_end):.3e} deg, max|delta| = "
            f"{math.degrees(max_delta):.4f} deg, max|delta_c| = {math.degrees(max_dc):.4f} deg, TV(delta_c) = "
            f"{tv:.2f} deg, overshoot past theta_c {overshoot:.2f} deg")
    print(line)
    REPORT.append(line)
    assert err_end < DEFAULT_TOL_END, line
    assert max_delta <= DELTA_MAX * (1 + 1e-12) and max_dc <= DELTA_MAX * (1 + 1e-12), line
    assert tv < DEFAULT_TV_MAX, line
    # From -180 deg with Q0 pointing away from theta_c nothing is unavoidable (s0 = 0).
    assert overshoot <= 5.0, line


# ---------------------------------------------------------------- the 16 corners of I3 and I4

import corners  # noqa: E402  (after the masters' imports: ecospy's load error is reported above)

CORNER_OVERSHOOT_MAX = math.radians(5.0)  # beyond s0
CORNER_SETTLING_MAX = 20.0  # s, the last time |theta - theta_c| > 0.5 deg
CORNER_TV_MAX = DEFAULT_TV_MAX  # deg, total variation of clip(delta_c, +-delta_max)


def test_s0_is_the_full_braking_excursion():
    """corners.s0 on known cases: 0 when Q0 points away or the turn is far (the +-180 deg
    corners), the same excursion wherever it starts (translation in theta~), odd in (theta~, Q)."""
    for th in (-math.pi, math.pi):
        for q in (-0.1, 0.1):
            assert corners.s0(th, q) == 0.0
    e0 = corners.s0(0.0, 0.1)
    assert math.radians(5.0) < e0 < math.radians(9.0), math.degrees(e0)
    assert corners.s0(0.0, -0.1) == e0
    assert corners.s0(0.02, 0.1) == 0.0  # Q0 points away
    assert math.isclose(corners.s0(0.02, -0.1), e0 - 0.02, abs_tol=1e-6)
    assert math.isclose(corners.s0(-0.02, 0.1), e0 - 0.02, abs_tol=1e-6)
    assert corners.s0(-1.0, 0.1) == 0.0  # stops short of theta_c


@pytest.mark.parametrize("box", ["I3", "I4"])
@pytest.mark.parametrize("master", list(corners.MASTERS))
def test_backstepping_defaults_at_the_16_corners(fmu_paths, master, box):
    """lv_backstepping with every default (the braking set, gain_set 3; nothing set on it but
    what the connection needs) at the 16 corners of I3 (theta~0 = +-180 deg, Q0 = +-0.1 rad/s,
    G in {1.1304, 4.0532}, tau_a in {2.25, 2.75} s, constant G, theta_c = 0, 60 s) and of I4
    (theta0 = +-180 deg, Q0 = +-0.1 rad/s, Tc in {10 400, 12 700} N, tau_a in {2.25, 2.75} s, the
    time-varying plant and the pitch program, 575 s), h = 10 ms, through fmpy (Gauss-Seidel),
    libcosim and Ecos (Jacobi: delta_c one step late); corners.py has the set-up and the figures.
    Every corner, every master: converged (|theta - theta_c| < 0.5 deg at the end),
    |delta| <= delta_max, overshoot past theta_c at most CORNER_OVERSHOOT_MAX beyond s0 (the full
    braking excursion from the initial state at G 1.1304, tau_a 2.75 s, computed in Python; 0 at
    these corners), settled (|theta - theta_c| <= 0.5 deg from then on) by CORNER_SETTLING_MAX,
    and TV(clip(delta_c)) < CORNER_TV_MAX. All 16 I4 corners in fmpy too: its loop costs about
    0.6 s per 575 s run (57 500 steps), the whole set well under a minute."""
    rows, bad = [], []
    t0 = time.perf_counter()
    for c in corners.corners(box):
        m = corners.fly(fmu_paths, master, c)
        line = (f"{master} {c.id}: err_end {math.degrees(m['err_end']):.4f} deg, max|delta| "
                f"{math.degrees(m['max_delta']):.3f} deg, overshoot {math.degrees(m['overshoot']):.3f} deg "
                f"(s0 {math.degrees(m['s0']):.3f}), settling {m['settling']:.2f} s, TV {m['tv']:.2f} deg, "
                f"{m['wall']:.2f} s wall")
        print(line)
        rows.append(m)
        if not (m["finite"] and m["converged"] and m["max_delta"] <= corners.DELTA_MAX * (1 + 1e-12)
                and m["overshoot"] - m["s0"] <= CORNER_OVERSHOOT_MAX and m["settling"] <= CORNER_SETTLING_MAX
                and m["tv"] < CORNER_TV_MAX):
            bad.append(line)
    wall = time.perf_counter() - t0
    summary = (f"{master} {box} 16 corners: converged {sum(m['converged'] for m in rows)}/16, worst overshoot "
               f"beyond s0 {math.degrees(max(m['overshoot'] - m['s0'] for m in rows)):.3f} deg, worst settling "
               f"{max(m['settling'] for m in rows):.2f} s, worst TV {max(m['tv'] for m in rows):.2f} deg, max|delta| "
               f"{math.degrees(max(m['max_delta'] for m in rows)):.3f} deg, worst err_end "
               f"{math.degrees(max(m['err_end'] for m in rows)):.2e} deg ({wall:.1f} s)")
    print(summary)
    REPORT.append(summary)
    assert not bad, "\n".join(bad)
