"""FMU state through fmpy: fmi2GetFMUstate/SetFMUstate roll back exactly, and a serialized state
continues bit for bit in a fresh instance (and in a fresh process).

The loop is Fig 9's adaptive-PD run (τa = 0.3 s: the plant has an actuator state; the adaptive
PD has internal states Ka, La, xm) and Fig 7's backstepping run; "bit for bit" compares the
IEEE-754 bytes of every output (np.ndarray.tobytes), so −0.0 vs 0.0 or a 1-ulp difference fail.
"""
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

import cosim
from conftest import AUTOPILOT_FMU, PLANT_ID, REPORT

CASES = [("fig9", "adaptive-pd", 0), ("fig7", "backstepping", 0)]


def _outputs(s: cosim.Slave):
    names = [v.name for v in s.md.modelVariables if v.causality == "output"]
    return np.array(s.get(names))


def _bits(*arrays):
    return b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes() for a in arrays)


def _rows(r: cosim.Result):
    return np.stack([r.t, r.theta, r.q, r.delta, r.delta_c, r.theta_c])


@pytest.mark.parametrize("fig,ap,k", CASES)
def test_rollback_of_one_step_and_of_many_reproduces_them_bit_for_bit(fig, ap, k):
    c = cosim.case(fig, ap, k)
    plant, auto = cosim.make_pair(c)
    k1 = 300
    cosim.closed_loop(c, plant, auto, 0, k1)  # to t = 3 s, in the capture transient
    before = _bits(_outputs(plant), _outputs(auto))
    sp, sa = plant.fmu.getFMUstate(), auto.fmu.getFMUstate()

    one = cosim.closed_loop(c, plant, auto, k1, k1 + 1)
    after_one = _bits(_outputs(plant), _outputs(auto))
    assert after_one != before
    plant.fmu.setFMUstate(sp)
    auto.fmu.setFMUstate(sa)
    assert _bits(_outputs(plant), _outputs(auto)) == before, "setFMUstate did not restore the outputs"
    again = cosim.closed_loop(c, plant, auto, k1, k1 + 1)
    assert _bits(_rows(again)) == _bits(_rows(one))
    assert _bits(_outputs(plant), _outputs(auto)) == after_one

    # Many steps: the integrator's carried step size is part of the state too.
    plant.fmu.setFMUstate(sp)
    auto.fmu.setFMUstate(sa)
    a = cosim.closed_loop(c, plant, auto, k1, k1 + 500)
    end_a = _bits(_outputs(plant), _outputs(auto))
    plant.fmu.setFMUstate(sp)
    auto.fmu.setFMUstate(sa)
    b = cosim.closed_loop(c, plant, auto, k1, k1 + 500)
    assert _bits(_rows(a)) == _bits(_rows(b))
    assert _bits(_outputs(plant), _outputs(auto)) == end_a
    plant.fmu.freeFMUstate(sp)
    auto.fmu.freeFMUstate(sa)
    plant.free()
    auto.free()


K_SAVE, K_END = 2000, 4000
"""Save at t = 20 s, continue to t = 40 s."""


@pytest.mark.parametrize("fig,ap,k", CASES)
def test_serialized_state_continues_bit_for_bit_in_a_fresh_instance(fig, ap, k):
    c = cosim.case(fig, ap, k)
    plant, auto = cosim.make_pair(c)
    cosim.closed_loop(c, plant, auto, 0, K_SAVE)
    blobs = [s.fmu.serializeFMUstate(st) for s, st in
             ((plant, plant.fmu.getFMUstate()), (auto, auto.fmu.getFMUstate()))]
    rest = cosim.closed_loop(c, plant, auto, K_SAVE, K_END)
    end = _bits(_outputs(plant), _outputs(auto))

    # Fresh instances (new FMU2Slave, instantiate, the same setup and initialization) while the
    # first pair still lives: the serialized bytes carry everything.
    plant2, auto2 = cosim.make_pair(c)
    for s, blob in zip((plant2, auto2), blobs):
        s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
    rest2 = cosim.closed_loop(c, plant2, auto2, K_SAVE, K_END)
    assert _bits(_rows(rest2)) == _bits(_rows(rest))
    assert _bits(_outputs(plant2), _outputs(auto2)) == end
    REPORT.append(f"FMU state {c.id}: serialized sizes plant {len(blobs[0])} B, {ap} {len(blobs[1])} B; "
                  f"rest of the run from t = {K_SAVE * cosim.H:g} s bit for bit in a fresh instance")
    for s in (plant, auto, plant2, auto2):
        s.free()


def test_serialized_state_continues_bit_for_bit_in_another_process(tmp_path):
    """The bytes survive a process restart: a new Python process loads the FMUs anew,
    deserializes and finishes the run; its rows equal this process's, byte for byte."""
    fig, ap, k = CASES[0]
    c = cosim.case(fig, ap, k)
    plant, auto = cosim.make_pair(c)
    cosim.closed_loop(c, plant, auto, 0, K_SAVE)
    for s, name in ((plant, "plant"), (auto, "auto")):
        (tmp_path / f"{name}.bin").write_bytes(s.fmu.serializeFMUstate(s.fmu.getFMUstate()))
    rest = cosim.closed_loop(c, plant, auto, K_SAVE, K_END)
    script = textwrap.dedent(f"""
        import pathlib, numpy as np, cosim
        c = cosim.case({fig!r}, {ap!r}, {k})
        plant, auto = cosim.make_pair(c)
        d = pathlib.Path({str(tmp_path)!r})
        for s, name in ((plant, "plant"), (auto, "auto")):
            s.fmu.setFMUstate(s.fmu.deSerializeFMUstate((d / (name + ".bin")).read_bytes()))
        r = cosim.closed_loop(c, plant, auto, {K_SAVE}, {K_END})
        np.save(d / "rows.npy", np.stack([r.t, r.theta, r.q, r.delta, r.delta_c, r.theta_c]))
    """)
    here = str(cosim.ROOT / "tests" / "python")
    subprocess.run([sys.executable, "-c", script], check=True, cwd=here, capture_output=True,
                   env={"PYTHONPATH": here, "LVFMU_FMU_DIR": str(cosim.FMU_DIR), "PATH": "/usr/bin:/bin"})
    assert _bits(np.load(tmp_path / "rows.npy")) == _bits(_rows(rest))
    plant.free()
    auto.free()


@pytest.mark.parametrize("fmu_id", [PLANT_ID, AUTOPILOT_FMU["adaptive-pd"]])
def test_garbage_or_foreign_state_bytes_are_refused(fmu_id):
    c = cosim.case("fig9", "adaptive-pd", 0)
    plant, auto = cosim.make_pair(c)
    s, other = (plant, auto) if fmu_id == PLANT_ID else (auto, plant)
    good = s.fmu.serializeFMUstate(s.fmu.getFMUstate())
    foreign = other.fmu.serializeFMUstate(other.fmu.getFMUstate())
    flipped = bytearray(good)
    flipped[len(flipped) // 2] ^= 0x40
    for bad in (b"", b"\x00" * len(good), good[:-3], bytes(flipped), foreign):
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(bad)
    # and the instance still works with its own bytes
    s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(good))
    cosim.closed_loop(c, plant, auto, 0, 10)
    plant.free()
    auto.free()
