"""The wheel as a Python user gets it: `pip install lvfmu-*.whl[dask] fmpy` in a fresh venv with no
cargo or rustc on PATH (tests/run-all.sh builds the wheel with `lvfmu wheel`, makes the venv and
runs this file there, PATH = the venv's bin, /usr/bin, /bin).

From the test command: LVFMU_PLAIN_FMU_DIR (the checkout's target/fmu, the plain build),
LVFMU_WORKSPACE_BIN (the checkout's target/release/lvfmu), LVFMU_EXPECTED_IDS (the registry's
model identifiers, `lvfmu list` of the checkout), LVFMU_EXAMPLES (the checkout's examples/).
"""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import lvfmu

PLAIN = Path(os.environ["LVFMU_PLAIN_FMU_DIR"])
WORKSPACE_BIN = os.environ["LVFMU_WORKSPACE_BIN"]
EXPECTED_IDS = sorted(os.environ["LVFMU_EXPECTED_IDS"].split())
EXAMPLES = Path(os.environ["LVFMU_EXAMPLES"])
PAPER_BOX = (1.13, 4.05, 2.25, 2.75)


def run(*args, ok=(0,)):
    p = subprocess.run([str(lvfmu.executable()), *args], capture_output=True, text=True)
    assert p.returncode in ok, f"lvfmu {' '.join(args)}: exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p


def test_no_cargo_or_rustc_and_the_installed_command():
    assert shutil.which("cargo") is None and shutil.which("rustc") is None, os.environ["PATH"]
    exe = lvfmu.executable()
    assert Path(sys.prefix) in exe.resolve().parents, f"{exe} is not this venv's"
    assert Path(sys.prefix) in lvfmu.share_dir().resolve().parents


def test_the_fmus_and_ssps_of_the_wheel():
    assert lvfmu.fmus() == EXPECTED_IDS
    for i in EXPECTED_IDS:
        for v, folder in ((2, "binaries/linux64/"), (3, "binaries/x86_64-linux/")):
            p = lvfmu.fmu(i, fmi_version=v)
            assert p.is_file() and p.name == f"{i}.fmu"
            md = read_model_description(str(p), validate=False)
            assert md.fmiVersion == f"{v}.0"
    assert lvfmu.ssps() == ["adaptive_pd", "backstepping", "pd"]
    assert lvfmu.ssp("pd").is_file()
    listed = json.loads(run("list", "--json").stdout)
    assert sorted(f["id"] for f in listed) == EXPECTED_IDS


def test_the_installed_command_validates_its_fmus_at_glibc_2_17():
    paths = [str(lvfmu.fmu(i, v)) for i in EXPECTED_IDS for v in (2, 3)]
    p = run("validate", "--max-glibc", "2.17", *paths)
    assert p.stdout.count("0 errors") == len(paths), p.stdout


def test_case_study_two_samples_on_the_installed_fmus(tmp_path):
    p = run("case-study", "--samples", "2", "--out", str(tmp_path / "cs"))
    assert "installed FMUs" in p.stderr, p.stderr
    report = json.loads((tmp_path / "cs" / "report.json").read_text())
    assert Path(report["meta"]["fmu_dir"]).resolve() == (lvfmu.share_dir() / "fmu").resolve()
    assert (tmp_path / "cs" / "figures" / "fig7.png").is_file()
    assert (tmp_path / "cs" / "report.md").read_text().startswith("#")


def test_build_says_it_needs_a_checkout(tmp_path):
    p = run("build", "--out", str(tmp_path / "b"), ok=(1,))
    assert "installed" in p.stderr and "checkout" in p.stderr, p.stderr
    assert not (tmp_path / "b").exists()


def example(script, *args):
    p = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True)
    assert p.returncode == 0, f"{script}: {p.stdout}\n{p.stderr}"
    return p.stdout.strip()


def test_the_examples_take_the_wheels_fmus():
    wheel = example("closed_loop_fmpy.py", "--autopilot", "lv_backstepping", "--tau-a", "2.5")
    plain = example("closed_loop_fmpy.py", "--autopilot", "lv_backstepping", "--tau-a", "2.5", "--fmu-dir", str(PLAIN))
    assert wheel == plain and wheel.startswith("lv_backstepping: theta(60 s)"), (wheel, plain)
    out = example("simulate_ssp_fmpy.py")
    assert re.search(r"backstepping\.ssp: \d+ steps, theta\(60 s\)", out), out
    # lv_plant as "your own plant", the wheel's lv_pd as the autopilot (the script's default).
    out = example("own_plant_fmpy.py", str(lvfmu.fmu("lv_plant")), "--param", "theta0=0.5", "--param", "tau_a=0.05")
    m = re.search(r"theta\(60 s\) = (\S+) rad", out)
    assert m and abs(float(m.group(1))) < 1e-6, out


class Slave:
    def __init__(self, path, name):
        md = read_model_description(str(path), validate=False)
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.f = FMU2Slave(guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName=name)
        self.f.instantiate()
        self.f.setupExperiment(startTime=0.0)

    def set(self, name, x):
        self.f.setReal([self.vr[name]], [x])

    def get(self, name):
        return self.f.getReal([self.vr[name]])[0]

    def close(self):
        self.f.terminate()
        self.f.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def closed_loop(path_of, autopilot, tau_a, steps=6000, h=0.01):
    """guidance → autopilot → plant, Gauss-Seidel, every step's (theta, q, delta, delta_c)."""
    g, a, p = Slave(path_of("lv_guidance"), "g"), Slave(path_of(autopilot), "a"), Slave(path_of("lv_plant"), "p")
    for s in (g, a, p):
        s.f.enterInitializationMode()
    p.set("tau_a", tau_a)
    p.set("theta0", 0.3)
    for s in (g, a, p):
        s.f.exitInitializationMode()
    feeds = [("theta", p), ("q", p), ("theta_c", g)] + ([("delta", p)] if "delta" in a.vr else [])
    rows = []
    for k in range(steps):
        t = k * h
        for name, src in feeds:
            a.set(name, src.get(name))
        dc = a.get("delta_c")
        p.set("delta_c", dc)
        rows.append((p.get("theta"), p.get("q"), p.get("delta"), dc))
        for s in (g, a, p):
            s.f.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * h - t)
    for s in (g, a, p):
        s.close()
    return rows


@pytest.mark.parametrize("autopilot,tau_a", [("lv_backstepping", 2.5), ("lv_pd", 0.0), ("lv_adaptive_pd", 0.0)])
def test_an_fmpy_loop_on_the_wheel_equals_the_checkouts_bit_for_bit(autopilot, tau_a):
    wheel = closed_loop(lvfmu.fmu, autopilot, tau_a)
    plain = closed_loop(lambda i: PLAIN / f"{i}.fmu", autopilot, tau_a)
    assert len(wheel) == 6000
    assert wheel == plain, next(k for k, (x, y) in enumerate(zip(wheel, plain)) if x != y)
    print(f"wheel {autopilot}: 6000 steps, theta(60 s) = {wheel[-1][0]:.12f} rad, bit for bit with {PLAIN}")


def test_design_is_the_checkouts():
    box, step = (1.5, 3.5, 0.05, 0.15), 0.01
    d = lvfmu.design(box=box, step=step)
    ws = subprocess.run([WORKSPACE_BIN, "design", "--json", "--box", ",".join(map(str, box)), "--step", str(step)],
                        capture_output=True, text=True, check=True)
    assert d == json.loads(ws.stdout)
    assert d["pd"]["kp"] > 0 and len(d["backstepping"]["kappa"]) == 10
    assert lvfmu.design()["pd"]["kp"] == pytest.approx(0.43)


def test_certify_returns_the_certificate(tmp_path):
    c = lvfmu.certify(box=PAPER_BOX, step=0.01, samples=2, search_starts=1, search_evals=5, out=str(tmp_path))
    assert isinstance(c["passed"], bool) and c["runs"] > 0
    assert (tmp_path / "certificate.md").is_file()
    assert json.loads((tmp_path / "certificate.json").read_text()) == c


@pytest.mark.parametrize(
    "call,words",
    [
        (lambda: lvfmu.fmu("nope"), ["'nope'", "lv_plant", "lv_backstepping"]),
        (lambda: lvfmu.fmu("lv_pd", fmi_version=4), ["fmi_version 4", "2 or 3"]),
        (lambda: lvfmu.ssp("rocket"), ["'rocket'", "backstepping"]),
        (lambda: lvfmu.design(box=(1.5, 3.5, 0.05)), ["four numbers", "G_min"]),
        (lambda: lvfmu.design(box=(1.5, "x", 0.05, 0.15)), ["G_max", "'x'"]),
        (lambda: lvfmu.design(box=(3.5, 1.5, 0.05, 0.15)), ["G"]),
        (lambda: lvfmu.design(box=(1.5, 3.5, 0.05, 0.15), step=-1.0), ["-1"]),
        (lambda: lvfmu.certify(box=PAPER_BOX, step=0.01, samples=0), ["samples = 0", ">= 1"]),
        (lambda: lvfmu.certify(box=PAPER_BOX, step=0.7, samples=2), ["0.7"]),
    ],
)
def test_bad_calls_raise_naming_the_value(call, words):
    with pytest.raises(lvfmu.LvfmuError) as e:
        call()
    msg = str(e.value)
    assert all(w in msg for w in words), msg
    print(f"refused: {msg}")


def test_the_dask_extra():
    import lvfmu.dask

    assert callable(lvfmu.dask.run) and callable(lvfmu.dask.merge_rows)


def test_the_readmes_python_snippet_runs():
    readme = (EXAMPLES.parent / "README.md").read_text()
    section = readme[readme.index("## For Python users"):]
    code = section[section.index("```python\n") + len("```python\n"):]
    code = code[:code.index("```")]
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    inputs = [v.name for v in scope["md"].modelVariables if v.causality == "input"]
    assert inputs == ["theta", "q", "delta", "theta_c"], inputs
    assert scope["gains"]["box"] is not None
