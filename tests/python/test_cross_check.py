"""`lvfmu cross-check --out DIR`: the FMI cross-check layout (fmus/2.0/cs/linux64/lvfmu/<version>/
<model>/: .fmu, _in.csv, _ref.csv, _ref.opt, ReadMe.txt) for every FMU of the registry,
validated by fmpy's own cross-check tooling (`validate_vendor_repo.validate_repo`: no problem),
and each FMU re-simulated by fmpy (`simulate_fmu` with the _in.csv inputs and the _ref.opt
settings) against its _ref.csv, which the reference crate computed (not the FMU):

- fmpy's `validate_result` (the cross-check's acceptance band) finds no problem;
- max |result − reference| ≤ TOL for the plant and the guidance (same held inputs, same
  equations, rtol 1e-12 integrators);
- an autopilot's delta_c is a direct feedthrough, and fmpy records outputs after doStep(t_k, h)
  with the inputs of t_k still set: its value at t_k+1 is the law at the inputs of t_k. The bound
  is then the reference's largest change over one step (+ TOL), measured, not assumed.
"""
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check import validate_result
from fmpy.cross_check.validate_vendor_repo import read_csv, validate_repo
from fmpy.util import read_ref_opt_file

import ssp_util
from conftest import FMU_DIR, FMU_IDS, FMUS, REPORT

TOL = 1e-9
ROLE = {f["id"]: f["role"] for f in FMUS}
# Autopilots without internal state (their delta_c is the law at the current inputs).
MEMORYLESS = {f["id"] for f in FMUS if f["autopilot"] in ("pd", "backstepping")}


@pytest.fixture(scope="module")
def bundle(tmp_path_factory, fmu_paths):
    out = tmp_path_factory.mktemp("cross-check")
    ssp_util.lvfmu("cross-check", "--out", out, "--fmu-dir", FMU_DIR)
    return out


def _model_dir(bundle, fmu_id):
    (version,) = [p.name for p in (bundle / "fmus/2.0/cs/linux64/lvfmu").iterdir()]
    return bundle / "fmus/2.0/cs/linux64/lvfmu" / version / fmu_id


def test_bundle_validates_with_fmpy_cross_check_tooling(bundle):
    fmu_count, result_count, problems = validate_repo(str(bundle))
    REPORT.append(f"cross-check bundle: validate_repo: {fmu_count} FMUs, {len(problems)} problems")
    assert problems == []
    assert fmu_count == len(FMU_IDS)
    for i in FMU_IDS:
        d = _model_dir(bundle, i)
        for suffix in (".fmu", "_ref.csv", "_ref.opt"):
            assert (d / f"{i}{suffix}").is_file(), (i, suffix)
        assert (d / "ReadMe.txt").read_text().startswith(i)
        assert (d / f"{i}_in.csv").is_file() == (ROLE[i] != "guidance")


@pytest.mark.parametrize("fmu_id", FMU_IDS)
def test_fmpy_resimulation_matches_the_reference(bundle, fmu_id):
    d = _model_dir(bundle, fmu_id)
    opt = read_ref_opt_file(str(d / f"{fmu_id}_ref.opt"))
    ref = read_csv(str(d / f"{fmu_id}_ref.csv"))
    in_csv = d / f"{fmu_id}_in.csv"
    inputs = read_csv(str(in_csv)) if in_csv.exists() else None
    outputs = list(ref.dtype.names[1:])
    res = simulate_fmu(str(d / f"{fmu_id}.fmu"), start_time=opt["StartTime"], stop_time=opt["StopTime"],
                       step_size=opt["StepSize"], output_interval=opt["StepSize"], input=inputs, output=outputs)
    assert validate_result(res, ref, opt["StartTime"], opt["StopTime"]) is None
    assert len(res) == len(ref)
    assert np.allclose(res["time"], ref["time"], rtol=0, atol=1e-9)
    worst = []
    for name in outputs:
        d_max = float(np.max(np.abs(res[name] - ref[name])))
        bound = TOL
        if ROLE[fmu_id] == "autopilot":
            bound += float(np.max(np.abs(np.diff(ref[name]))))
        worst.append(f"{name} {d_max:.1e} (bound {bound:.1e})")
        assert d_max <= bound, f"{fmu_id}.{name}: max|fmpy - reference| = {d_max:.3e} > {bound:.3e}"
        if fmu_id in MEMORYLESS:
            # The lag exactly: fmpy's value at t_k+1 is the law at the inputs of t_k.
            d_shift = float(np.max(np.abs(res[name][1:] - ref[name][:-1])))
            worst.append(f"one step late: {d_shift:.1e}")
            assert d_shift <= TOL, f"{fmu_id}.{name}: shifted by one step, max diff {d_shift:.3e}"
    REPORT.append(f"cross-check {fmu_id}: fmpy vs reference crate: " + ", ".join(worst))
