"""The scripts of examples/ run as a user runs them (a subprocess, from the repository root),
with the packaged FMUs, and print a converged loop."""
import math
import re
import subprocess
import sys

import pytest

import ssp_util
from conftest import FMU_DIR, REPORT, ROOT
from test_third_party import third_party_fmu  # noqa: F401  (the pythonfmu plant fixture)

EXAMPLES = ROOT / "examples"


def _run(script, *args):
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{script} failed:\n{r.stdout}\n{r.stderr}"
    REPORT.append(f"examples/{script}: {r.stdout.strip()}")
    return r.stdout


def _tracking_deg(out):
    m = re.search(r"theta - theta_c = ([-+0-9.e]+) deg", out)
    assert m, out
    return float(m.group(1))


@pytest.mark.parametrize("autopilot,tau", [("lv_pd", 0.0), ("lv_backstepping", 2.5), ("lv_adaptive_pd", 0.0)])
def test_closed_loop_fmpy(fmu_paths, autopilot, tau):
    out = _run("closed_loop_fmpy.py", "--fmu-dir", FMU_DIR, "--autopilot", autopilot, "--tau-a", tau)
    assert abs(_tracking_deg(out)) < 0.5


def test_simulate_ssp_fmpy(fmu_paths, tmp_path):
    ssps = ssp_util.write_ssps(tmp_path)
    for name in ("pd", "backstepping"):
        out = _run("simulate_ssp_fmpy.py", ssps[name])
        assert abs(_tracking_deg(out)) < 0.5


def test_own_plant_fmpy(fmu_paths, third_party_fmu):
    out = _run("own_plant_fmpy.py", third_party_fmu, "--autopilot", fmu_paths["lv_pd"],
               "--param", "G=2.0", "--param", "tau_a=0.05", "--param", f"delta_max={math.radians(10)}",
               "--param", "theta0=1.0")
    m = re.search(r"theta\(0\) = ([0-9.]+) rad.*last 10 s = ([0-9.e+-]+) rad", out)
    assert m, out
    assert float(m.group(1)) == 1.0 and float(m.group(2)) < 1e-3
