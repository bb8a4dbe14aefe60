"""Helpers of the SSP tests and examples: `lvfmu ssp` / `lvfmu simulate --ssp` from Python, the
CSV they write, and the parameter set of an .ssd's component bindings as fmpy's
`simulate_ssp` wants it (names `<component>.<variable>`)."""
import csv
import subprocess

import numpy as np
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

from conftest import FMU_DIR, LVFMU, ROOT


def lvfmu(*args):
    """Runs the lvfmu binary; returns its stderr (the summary line)."""
    cmd = [str(LVFMU)] if LVFMU.exists() else ["cargo", "run", "--release", "-q", "-p", "lvfmu", "--"]
    r = subprocess.run(cmd + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, f"lvfmu {' '.join(map(str, args))} failed:\n{r.stderr}"
    return r.stderr


def write_ssps(out_dir):
    lvfmu("ssp", "--out", out_dir, "--fmu-dir", FMU_DIR)
    return {name: out_dir / f"{name}.ssp" for name in ("pd", "backstepping", "adaptive_pd")}


def read_csv(path):
    """{column: np.array} of a CSV in fmpy's layout (exact: lvfmu writes shortest round-trip
    decimals)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    return {h: data[:, i] for i, h in enumerate(head)}


def simulate_ssp_lvfmu(ssp, out_csv, step, stop_time, scheme="gauss-seidel", clock="product", init_exchange=None):
    """`lvfmu simulate --ssp`: (columns, summary line)."""
    args = ["simulate", "--ssp", ssp, "--step", step, "--stop-time", stop_time, "--scheme", scheme,
            "--clock", clock, "--out", out_csv]
    if init_exchange is not None:
        args += ["--init-exchange", init_exchange]
    line = lvfmu(*args)
    return read_csv(out_csv), line.strip()


def component_parameter_set(ssp):
    """The parameters bound in the .ssd — on the system (names `<component>.<variable>` already)
    and on each component — as one fmpy ParameterSet with names `<component>.<variable>`
    (fmpy's `simulate_ssp` applies only the set it is given)."""
    ps = ParameterSet(name="case_study")
    system = read_ssd(str(ssp)).system
    for b in system.parameterBindings:
        for values in b.parameterValues:
            ps.parameters.extend(values.parameters)
    for c in system.elements:
        for b in c.parameterBindings:
            for values in b.parameterValues:
                for p in values.parameters:
                    q = Parameter(name=f"{c.name}.{p.name}")
                    q.type, q.value = p.type, p.value
                    ps.parameters.append(q)
    return ps
