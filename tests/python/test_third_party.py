"""Our autopilot FMUs close the loop on a third-party plant FMU: a pitch-plane vehicle written
here in Python (Eqs 3, 4, 6 with constant G: Θ̇ = Q, Q̇ = G sin(sat(Δ, ±Δmax)), Δ̇ = (Δc − Δ)/τa)
and packaged as a Co-Simulation FMU by pythonfmu 0.7.0 in a temporary directory, with other
parameters than the case study's: G = 2.0 s⁻², Δmax = 10 deg, τa = 0.05 s for the PD and τa =
2.4 s for the backstepping autopilot (its sampled gain set, the FMU's default), Θ0 = 1 rad.

pythonfmu's FMUs run Python inside the host process (and their modelDescription fails fmpy's
InitialUnknowns check), so they are loaded here with fmpy's FMU2Slave, validate=False, in this
same Python process. The build needs no network.
"""
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import cosim
from conftest import PLANT_ID, REPORT

MODEL = textwrap.dedent('''
    """A third-party pitch-plane plant: Eqs 3, 4, 6 with constant G (classic RK4 substeps)."""
    import math

    from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


    class ThirdPartyPitch(Fmi2Slave):
        author = "lvfmu tests"
        description = "pitch plane: theta' = q, q' = G sin(sat(delta)), delta' = (delta_c - delta)/tau_a"

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.G = 2.0
            self.tau_a = 0.05
            self.delta_max = math.radians(10.0)
            self.theta0 = 1.0
            self.q0 = 0.0
            self.substeps = 20
            self.delta_c = 0.0
            self.theta = self.theta0
            self.q = self.q0
            self.delta = 0.0
            par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            for name in ("G", "tau_a", "delta_max", "theta0", "q0"):
                self.register_variable(Real(name, **par))
            self.register_variable(Real("delta_c", causality=Fmi2Causality.input))
            for name in ("theta", "q", "delta"):
                self.register_variable(Real(name, causality=Fmi2Causality.output))

        def exit_initialization_mode(self):
            self.theta, self.q, self.delta = self.theta0, self.q0, 0.0

        def _rhs(self, x):
            theta, q, d = x
            s = math.sin(min(max(d, -self.delta_max), self.delta_max))
            return (q, self.G * s, (self.delta_c - d) / self.tau_a)

        def do_step(self, current_time, step_size):
            x = (self.theta, self.q, self.delta)
            h = step_size / self.substeps
            for _ in range(self.substeps):
                k1 = self._rhs(x)
                k2 = self._rhs(tuple(a + 0.5 * h * b for a, b in zip(x, k1)))
                k3 = self._rhs(tuple(a + 0.5 * h * b for a, b in zip(x, k2)))
                k4 = self._rhs(tuple(a + h * b for a, b in zip(x, k3)))
                x = tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
            self.theta, self.q, self.delta = x
            return True
''')

PAIRINGS = [("pd", 0.05, 60.0), ("backstepping", 2.4, 120.0)]
"""(autopilot, τa s, run length s): the sampled backstepping gain set converges slower, so its
constant-command run lasts 120 s (the convergence window is the last 10 s in both)."""


@pytest.fixture(scope="module")
def third_party_fmu(tmp_path_factory):
    d = tmp_path_factory.mktemp("pythonfmu")
    src = d / "third_party_pitch.py"
    src.write_text(MODEL)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(src), "-d", str(d)],
                   check=True, capture_output=True, cwd=d)
    fmus = list(d.glob("*.fmu"))
    assert len(fmus) == 1, fmus
    return fmus[0]


@pytest.mark.parametrize("ap,tau,t_end", PAIRINGS, ids=[p[0] for p in PAIRINGS])
def test_our_autopilots_stabilise_a_third_party_plant(third_party_fmu, ap, tau, t_end):
    params = {"G": 2.0, "tau_a": tau, "delta_max": math.radians(10.0), "theta0": 1.0, "q0": 0.0}
    c = cosim.Case(f"third-party-{ap}", ap, params, program=False, t_end=t_end)
    plant, auto = cosim.make_pair(c, plant_path=third_party_fmu, validate=False)
    r = cosim.closed_loop(c, plant, auto)
    ok, err, rate = cosim.converged(c, r)
    assert r.failed_at is None, r.reason
    max_delta = float(np.max(np.abs(r.delta)))

    # The same vehicle on our plant FMU (constant-G mode, G = lc·Tc/I = 2.0): the two plants
    # integrate the same equations (RK4 at 0.5 ms vs Dormand–Prince at rtol 1e-12), so the loops
    # agree to the RK4's error, ≲ 1e-6 rad (h⁴ ≈ 6e-14 on smooth arcs; O(h²·|Δ̇|) at each entry
    # into or exit from the saturation).
    ours = cosim.Case(f"{PLANT_ID}-{ap}", ap, cosim.constant_g_plant(2.0, tau) | {"theta0": 1.0, "q0": 0.0},
                      program=False, t_end=t_end)
    r2 = cosim.closed_loop(ours)
    diff = float(np.max(np.abs(r.theta - r2.theta)))
    REPORT.append(f"third-party plant (pythonfmu) + {ap} (tau_a = {tau} s): converged={ok}, "
                  f"|theta| in the last 10 s <= {err:.2e} rad, max|delta| {math.degrees(max_delta):.2f} deg, "
                  f"max|theta - theta({PLANT_ID})| {diff:.2e} rad, fmpy {r.wall:.2f} s")
    assert ok, (err, rate)
    assert r.theta[0] == 1.0
    assert diff < 1e-6
    plant.free()
    auto.free()
