"""Shared fixtures: the packaged FMUs (built by `lvfmu build` before pytest runs)."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = pathlib.Path(os.environ.get("LVFMU_FMU_DIR", ROOT / "target" / "fmu"))
FMU_IDS = ["lv_plant", "lv_pd", "lv_backstepping", "lv_adaptive_pd"]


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
