"""Shared fixtures: the packaged FMUs (built by `lvfmu build` before pytest runs) and the
registry of FMUs (`lvfmu list --json`: identifier, package, role, autopilot kind)."""
import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = pathlib.Path(os.environ.get("LVFMU_FMU_DIR", ROOT / "target" / "fmu"))
LVFMU = pathlib.Path(os.environ.get("LVFMU", ROOT / "target" / "release" / "lvfmu"))


def _registry() -> list[dict]:
    """`lvfmu list --json` (the lv-fmus registry), with the built binary or through cargo."""
    cmd = [str(LVFMU)] if LVFMU.exists() else ["cargo", "run", "--release", "-q", "-p", "lvfmu", "--"]
    out = subprocess.run(cmd + ["list", "--json"], cwd=ROOT, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


FMUS = _registry()
FMU_IDS = [f["id"] for f in FMUS]
PLANT_ID = next(f["id"] for f in FMUS if f["role"] == "plant")
AUTOPILOT_FMU = {f["autopilot"]: f["id"] for f in FMUS if f["role"] == "autopilot"}
"""Autopilot kind (`pd`, `backstepping`, `adaptive-pd`) → the identifier of its FMU."""


@pytest.fixture(scope="session")
def fmu_paths():
    paths = {i: FMU_DIR / f"{i}.fmu" for i in FMU_IDS}
    missing = [str(p) for p in paths.values() if not p.exists()]
    if missing:
        pytest.fail("FMUs not built (run `lvfmu build`): " + ", ".join(missing))
    return paths


# Measured figures (agreement, timing) that tests record for the terminal summary; printed
# whether or not pytest captures output (-s not needed).
REPORT: list[str] = []


def pytest_terminal_summary(terminalreporter):
    if REPORT:
        terminalreporter.section("lvfmu measurements")
        for line in REPORT:
            terminalreporter.write_line(line)
