"""fmpy's own validation of every packaged FMU (XSD + semantic checks), fmutool's check
(fmu-manipulation-toolbox) and a plant-alone run."""
import math
import pathlib
import subprocess
import sys

import fmpy
import numpy as np
from fmpy.validation import validate_fmu
import pytest
from conftest import FMU_IDS, PLANT_ID


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_fmpy_validate_reports_no_problem(fmu_paths, fmu_id):
    problems = validate_fmu(str(fmu_paths[fmu_id]))
    assert problems == [], problems


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_fmutool_check_reports_no_problem(fmu_paths, fmu_id):
    """`fmutool -input X.fmu -check` (fmu-manipulation-toolbox 2.0): generic conformity and
    semantic checks of the modelDescription, both interfaces."""
    fmutool = pathlib.Path(sys.executable).with_name("fmutool")
    out = subprocess.run([str(fmutool), "-input", str(fmu_paths[fmu_id]), "-check"], capture_output=True,
                         text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "This FMU seems to be compliant with FMI-2.0." in text, text
    assert "No semantic error against the FMI-2 standard." in text, text
    assert "ERROR" not in text and "WARNING" not in text, text


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_model_description_is_cosimulation_with_units(fmu_paths, fmu_id):
    md = fmpy.read_model_description(str(fmu_paths[fmu_id]))
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == fmu_id
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    units = {u.name: u for u in md.unitDefinitions}
    assert "rad" in units and any(d.name == "deg" for d in units["rad"].displayUnits)
    for v in md.modelVariables:
        if v.name in ("theta", "q", "delta", "delta_c", "theta_c"):
            assert v.unit in ("rad", "rad/s"), (v.name, v.unit)


def test_plant_alone_holds_a_constant_deflection(fmu_paths):
    """Plant with an ideal actuator and a constant deflection δ: Eq 3 gives
    Q(t) = sin δ · Tc ∫0^t lc(s)/I(s) ds with Eq 56's lc, I, and Θ(t) = ∫0^t Q; the integrals are
    evaluated here independently of the FMU (cumulative trapezoid, 2001 points)."""
    delta = math.radians(2.0)
    signal = np.array([(0.0, delta), (1.0, delta)], dtype=[("time", np.float64), ("delta_c", np.float64)])
    res = fmpy.simulate_fmu(
        str(fmu_paths[PLANT_ID]),
        start_time=0.0,
        stop_time=1.0,
        output_interval=0.01,
        start_values={"tau_a": 0.0},
        input=signal,
        output=["theta", "q"],
    )
    t = np.linspace(0.0, 1.0, 2001)
    g = (1.0 + 8.70e-4 * t) * 1.15e4 / (9200.0 - 7.83 * t)
    qdot = g * math.sin(delta)
    # cumulative trapezoid on a fine grid is exact to ~1e-9 here
    q = np.concatenate([[0.0], np.cumsum(0.5 * (qdot[1:] + qdot[:-1]) * np.diff(t))])
    th = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(t))])
    assert abs(res["q"][-1] - q[-1]) < 1e-8, (res["q"][-1], q[-1])
    assert abs(res["theta"][-1] - th[-1]) < 1e-8, (res["theta"][-1], th[-1])
