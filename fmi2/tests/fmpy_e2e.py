#!/usr/bin/env python3
"""End to end with fmpy: builds lv-fmi2's demo model as a real FMU (lv-fmu-tests' examples
integrator_fmu.rs + integrator_xml.rs), validates it (fmpy.validate_fmu), simulates it (Co-Simulation), and drives
it through FMU2Slave: wrong-state call, unknown vr, FMU state serialize/deserialize rollback,
garbage bytes, and the logger (fmpy's variadic C logger proxy).

    python3 fmi2/tests/fmpy_e2e.py

Exit status: 0 ok, 1 failure, 2 fmpy missing (nothing was tested).
"""
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile

checks = []


def check(name, cond, detail=""):
    checks.append((name, bool(cond)))
    print(("ok   " if cond else "FAIL ") + name + ("" if cond else f"  ({detail})"))


def main():
    try:
        import fmpy
        from ctypes import byref
        from fmpy.fmi1 import FMICallException
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.logging import addLoggerProxy
    except ImportError:
        print("SKIPPED: fmpy is not installed (pip install fmpy); nothing was tested")
        return 2
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(root, "target"))
    # --workspace: the workspace's feature set, as `cargo test --workspace --release` builds it
    # (with -p lv-fmu-tests alone cargo rebuilds the FMU crates with other features, and the
    # next workspace build rebuilds them again).
    subprocess.run(["cargo", "build", "-q", "--release", "--workspace", "--example", "integrator_fmu",
                    "--example", "integrator_xml"], cwd=root, check=True)
    xml = subprocess.run([os.path.join(target, "release", "examples", "integrator_xml")],
                         check=True, capture_output=True, text=True).stdout
    so = os.path.join(target, "release", "examples", "libintegrator_fmu.so")

    tmp = tempfile.mkdtemp(prefix="lv-fmi2-e2e-")
    fmu = os.path.join(tmp, "integrator.fmu")
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml)
        z.write(so, "binaries/linux64/integrator.so")

    from fmpy.validation import validate_fmu
    problems = validate_fmu(fmu)
    check("validate_fmu", not problems, problems)

    res = fmpy.simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=1.0, output_interval=0.1,
                            start_values={"k": 2.0, "y0": 1.0, "u": 3.0, "n": 4})
    y = res["y"][-1]
    check("simulate_fmu y(1) = 1 + 2*3*1", abs(y - 7.0) < 1e-9, y)
    check("simulate_fmu time column", abs(res["time"][-1] - 1.0) < 1e-12, res["time"][-1])

    md = fmpy.read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = fmpy.extract(fmu)
    messages = []

    def logger(env, name, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="integrator",
                  instanceName="e2e")
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    addLoggerProxy(byref(callbacks))  # fmpy's C variadic logger: formats, then calls `logger`
    s.instantiate(loggingOn=False, callbacks=callbacks)
    try:
        s.doStep(0.0, 0.1)
        check("DoStep before initialization refused", False, "no error")
    except FMICallException:
        check("DoStep before initialization refused",
              any("not allowed in state instantiated" in m for _, _, m in messages), messages)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.setReal([vr["u"]], [1.0])
    s.doStep(0.0, 0.5)
    try:
        s.getReal([4242])
        check("unknown vr refused", False, "no error")
    except FMICallException:
        check("unknown vr refused, named", any("4242" in m for _, _, m in messages), messages)
    try:
        s.setReal([vr["u"]], [50.0])
        check("out-of-range input refused", False, "no error")
    except FMICallException:
        check("out-of-range input refused with range",
              any('"u"' in m and "[-10, 10]" in m for _, _, m in messages), messages)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    y05 = s.getReal([vr["y"]])[0]
    s.doStep(0.5, 0.5)
    y1 = s.getReal([vr["y"]])[0]
    st = s.deSerializeFMUstate(blob)
    s.setFMUstate(st)
    s.freeFMUstate(st)
    check("rollback via serialized state", s.getReal([vr["y"]])[0] == y05, (y05, y1))
    s.doStep(0.5, 0.5)
    check("re-step after rollback", abs(s.getReal([vr["y"]])[0] - y1) < 1e-15)
    bad = bytearray(blob)
    bad[len(bad) // 2] ^= 0xFF
    try:
        s.deSerializeFMUstate(bytes(bad))
        check("corrupted state refused", False, "accepted")
    except FMICallException:
        check("corrupted state refused", any("checksum" in m for _, _, m in messages), messages)
    check("every message pre-formatted (no stray %)", all("%s" not in m for _, _, m in messages), messages)
    check("errors in logStatusError", all(c == "logStatusError" for st_, c, _ in messages if st_ >= 3), messages)
    s.terminate()
    s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    shutil.rmtree(tmp, ignore_errors=True)

    failed = sum(1 for _, ok in checks if not ok)
    print(f"{len(checks) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
