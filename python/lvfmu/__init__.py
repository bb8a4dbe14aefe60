"""lvfmu for Python users: the FMUs of the wheel, and the `lvfmu` command's design and certify.

The wheel installs the `lvfmu` command (the Rust CLI) on PATH, the portable FMUs (glibc 2.17) of
every FMU in FMI 2.0 and FMI 3.0 and the case study's SSP files under ``<prefix>/share/lvfmu/``,
and this module, which finds them:

>>> import lvfmu
>>> lvfmu.fmus()                                    # doctest: +SKIP
['lv_adaptive_pd', 'lv_backstepping', 'lv_guidance', 'lv_pd', 'lv_pitch_loop', 'lv_plant']
>>> lvfmu.fmu("lv_backstepping")                    # doctest: +SKIP
PosixPath('.../share/lvfmu/fmu/lv_backstepping.fmu')

`design` and `certify` run the command and return its JSON as a dict. Every error is an
`LvfmuError` (a `ValueError`) whose message names the value and what is allowed — for the
command's own refusals, the command's message.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

__all__ = [
    "LvfmuError",
    "certify",
    "design",
    "executable",
    "fmu",
    "fmus",
    "share_dir",
    "ssp",
    "ssps",
]

__version__ = "0.1.0"

#: The FMI versions every FMU comes in, and the folder of each under share/lvfmu.
_VERSION_DIRS = {2: "fmu", 3: "fmu3"}


class LvfmuError(ValueError):
    """A refused call: the message names the value and what is allowed (or is the command's)."""


def share_dir() -> Path:
    """``<prefix>/share/lvfmu``: where the wheel put the FMUs (fmu/, fmu3/) and SSP files (ssp/).

    ``LVFMU_SHARE_DIR`` overrides it (a directory with the same layout).
    """
    env = os.environ.get("LVFMU_SHARE_DIR")
    candidates = [Path(env)] if env else []
    candidates += [Path(sysconfig.get_path("data")) / "share" / "lvfmu", Path(sys.prefix) / "share" / "lvfmu"]
    for c in candidates:
        if (c / "fmu").is_dir():
            return c
    raise LvfmuError(
        "the wheel's data directory share/lvfmu (with fmu/, fmu3/, ssp/) was not found; looked in "
        + ", ".join(str(c) for c in candidates)
    )


def executable() -> Path:
    """The `lvfmu` command of this installation (``LVFMU`` overrides it)."""
    env = os.environ.get("LVFMU")
    if env:
        return Path(env)
    scripts = Path(sysconfig.get_path("scripts")) / "lvfmu"
    if scripts.is_file():
        return scripts
    found = shutil.which("lvfmu")
    if found:
        return Path(found)
    raise LvfmuError(f"the lvfmu command was not found (looked for {scripts} and on PATH)")


def fmus() -> List[str]:
    """The model identifiers of the FMUs shipped in the wheel, sorted."""
    return sorted(p.stem for p in (share_dir() / "fmu").glob("*.fmu"))


def fmu(id: str, fmi_version: int = 2) -> Path:
    """The path of FMU `id` (a model identifier, see `fmus()`) in FMI version 2 or 3."""
    if fmi_version not in _VERSION_DIRS:
        raise LvfmuError(f"fmi_version {fmi_version!r}: expected 2 or 3")
    known = fmus()
    if id not in known:
        raise LvfmuError(f"unknown FMU {id!r}: expected one of {', '.join(known)}")
    p = share_dir() / _VERSION_DIRS[fmi_version] / f"{id}.fmu"
    if not p.is_file():
        raise LvfmuError(f"{p}: missing from the installation (FMI {fmi_version}.0 of {id})")
    return p


def ssps() -> List[str]:
    """The names of the SSP files shipped in the wheel (the case study's loops), sorted."""
    return sorted(p.stem for p in (share_dir() / "ssp").glob("*.ssp"))


def ssp(name: str) -> Path:
    """The path of SSP file `name` (``pd``, ``backstepping``, ``adaptive_pd``: see `ssps()`)."""
    known = ssps()
    if name not in known:
        raise LvfmuError(f"unknown SSP {name!r}: expected one of {', '.join(known)}")
    return share_dir() / "ssp" / f"{name}.ssp"


def _number(name: str, x: Any) -> str:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise LvfmuError(f"{name} = {x!r}: expected a number")
    return repr(float(x))


def _box(box: Sequence[float]) -> str:
    names = ("G_min", "G_max", "tau_a_min", "tau_a_max")
    try:
        values = list(box)
    except TypeError:
        raise LvfmuError(f"box = {box!r}: expected (G_min, G_max, tau_a_min, tau_a_max)") from None
    if len(values) != 4:
        raise LvfmuError(f"box = {box!r}: expected four numbers (G_min, G_max, tau_a_min, tau_a_max), got {len(values)}")
    return ",".join(_number(n, x) for n, x in zip(names, values))


def _options(**options: Any) -> List[str]:
    """``--name value`` for every option given (None: left to the command's default)."""
    args: List[str] = []
    for name, value in options.items():
        if value is None:
            continue
        flag = "--" + name.replace("_", "-")
        args += [flag, value if isinstance(value, str) else _number(name, value)]
    return args


def _run(args: Sequence[str], ok: Tuple[int, ...] = (0,)) -> subprocess.CompletedProcess:
    p = subprocess.run([str(executable()), *args], capture_output=True, text=True)
    if p.returncode not in ok:
        lines = [l for l in p.stderr.strip().splitlines() if l.strip()]
        message = lines[-1] if lines else f"exit status {p.returncode}"
        if message.startswith("error: "):
            message = message[len("error: "):]
        raise LvfmuError(message)
    return p


def design(
    box: Optional[Sequence[float]] = None,
    step: Optional[float] = None,
    delta_max: Optional[float] = None,
    theta_err_max: Optional[float] = None,
    zeta_min: Optional[float] = None,
    omega_min: Optional[float] = None,
    variant: str = "paper",
) -> Dict[str, Any]:
    """`lvfmu design --json`: the PD gains (Eq 59), κ1..κ10 and the sampled-loop sets.

    box: (G_min, G_max, tau_a_min, tau_a_max) in s⁻², s⁻², s, s (None: the case study's);
    step: the communication step the sampled sets are designed for, s (needs a box);
    delta_max, theta_err_max (rad), zeta_min, omega_min (rad/s): the design options of a box.
    Returns the command's JSON ({"pd": ..., "backstepping": ..., "backstepping_sampled": ...,
    "backstepping_scheduled": ...}, with a box also "box" and "step").
    """
    args = ["design", "--json", "--variant", str(variant)]
    if box is not None:
        args += ["--box", _box(box)]
    args += _options(step=step, delta_max=delta_max, theta_err_max=theta_err_max, zeta_min=zeta_min,
                     omega_min=omega_min)
    return json.loads(_run(args).stdout)


def certify(
    box: Sequence[float],
    step: float,
    samples: int = 10_000,
    seed: int = 1,
    autopilot: str = "backstepping",
    gain_set: Optional[str] = None,
    delta_max: Optional[float] = None,
    theta_err_max: Optional[float] = None,
    kappa_1: Optional[float] = None,
    search_starts: Optional[int] = None,
    search_evals: Optional[int] = None,
    threads: Optional[int] = None,
    out: Optional[str] = None,
    overshoot_max: Optional[float] = None,
    settling_max: Optional[float] = None,
    activity_max: Optional[float] = None,
    activity_settled_max: Optional[float] = None,
    reversals_max: Optional[int] = None,
    reversals_settled_max: Optional[int] = None,
    gain_margin_min: Optional[float] = None,
    phase_margin_min: Optional[float] = None,
    delay_margin_min: Optional[float] = None,
) -> Dict[str, Any]:
    """`lvfmu certify` on the wheel's FMUs: certificate.json as a dict.

    box: (G_min, G_max, tau_a_min, tau_a_max), s⁻², s⁻², s, s; step: the communication step, s;
    samples: Monte Carlo samples per command (constant command 60 s, pitch program 575 s);
    autopilot: "backstepping" or "pd"; gain_set: "sampled", "scheduled" or "braking" (None: braking,
    lv_backstepping's default);
    delta_max, theta_err_max: rad; kappa_1: manual κ1 (experts); search_starts, search_evals: the
    worst-case search per metric (None: the command's 2 starts of 40 evaluations); threads: None
    for every core. The certificate's ``passed`` says whether every requirement holds (R1 max |Δ|
    ≤ Δ̄, R2 every run converged, R3 the worst-case search found no violation, R4 FMU and
    reference agree, R5 overshoot beyond s0 ≤ overshoot_max deg (5), R6 the last exit from the
    0.5 deg band ≤ settling_max s (20), R7 the total variation of clip(Δc) ≤ activity_max·Δ̄ (8)
    and after settling ≤ activity_settled_max·Δ̄ (1), reversals ≤ reversals_max (4) and after
    settling ≤ reversals_settled_max (2) beyond the linear tail's, R8 gain margin ≥
    gain_margin_min dB (6), phase margin ≥ phase_margin_min deg (30), delay margin ≥
    delay_margin_min steps (1), R9 the corners with Δc one step late); None leaves a bound at the
    command's default. A violated requirement is a result, not an error. out: the directory of
    runs.csv, certificate.json, certificate.md and the figures (default: a temporary directory,
    removed).
    """
    counts = {"samples": (samples, 1), "seed": (seed, 0), "search_starts": (search_starts, 1),
              "search_evals": (search_evals, 1), "threads": (threads, 1),
              "reversals_max": (reversals_max, 0), "reversals_settled_max": (reversals_settled_max, 0)}
    for name, (value, least) in counts.items():
        if value is None and name not in ("samples", "seed"):
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise LvfmuError(f"{name} = {value!r}: expected an integer >= {least}")
    tmp = None if out is not None else tempfile.TemporaryDirectory(prefix="lvfmu-certify-")
    try:
        directory = out if out is not None else tmp.name  # type: ignore[union-attr]
        args = ["certify", "--box", _box(box), "--step", _number("step", step), "--samples", str(samples),
                "--seed", str(seed), "--autopilot", str(autopilot), "--out", str(directory),
                "--fmu-dir", str(share_dir() / "fmu")]
        if gain_set is not None:
            args += ["--gain-set", str(gain_set)]
        for name in ("search_starts", "search_evals", "threads", "reversals_max", "reversals_settled_max"):
            if counts[name][0] is not None:
                args += ["--" + name.replace("_", "-"), str(counts[name][0])]
        args += _options(delta_max=delta_max, theta_err_max=theta_err_max, kappa_1=kappa_1,
                         overshoot_max=overshoot_max, settling_max=settling_max, activity_max=activity_max,
                         activity_settled_max=activity_settled_max, gain_margin_min=gain_margin_min,
                         phase_margin_min=phase_margin_min, delay_margin_min=delay_margin_min)
        _run(args, ok=(0, 3))
        return json.loads(Path(directory, "certificate.json").read_text())
    finally:
        if tmp is not None:
            tmp.cleanup()
