"""The closed loop lv_guidance -> autopilot -> lv_plant through fmpy's FMU2Slave, step by step.

    python examples/closed_loop_fmpy.py [--fmu-dir DIR] [--autopilot lv_pd] [--tau-a 0.0]

Copy this to drive our FMUs from your own Python code. The FMUs come from the installed wheel
(`pip install lvfmu-*.whl`, then `lvfmu.fmu("lv_plant")`), or with --fmu-dir from a directory of
.fmu files (a checkout's `lvfmu build` writes target/fmu).
Coupling (Gauss-Seidel, the case-study master's): at each communication point t_k, read the
plant's outputs and the guidance command, set them on the autopilot, read its delta_c (a direct
feedthrough of its inputs), set it on the plant, then doStep every FMU from t_k to t_k + h.
"""
import argparse
import math
import pathlib
import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def our_fmu(model_id, fmu_dir=None):
    """The path of our FMU `model_id`: in `fmu_dir`, or from the installed wheel."""
    if fmu_dir is not None:
        return pathlib.Path(fmu_dir) / f"{model_id}.fmu"
    import lvfmu  # the wheel: pip install lvfmu-*.whl

    return lvfmu.fmu(model_id)


class Fmu:
    """One FMU instance with its variables by name."""

    def __init__(self, path, name):
        md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def set(self, name, value):
        if self.types[name] == "Integer":
            self.fmu.setInteger([self.vr[name]], [int(value)])
        else:
            self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=pathlib.Path, help="directory of the .fmu files (default: the installed wheel's)")
    ap.add_argument("--autopilot", default="lv_pd", help="lv_pd, lv_backstepping or lv_adaptive_pd")
    ap.add_argument("--tau-a", type=float, default=0.0, help="actuator lag of the plant, s (backstepping: > 0)")
    ap.add_argument("--stop-time", type=float, default=60.0)
    ap.add_argument("--step", type=float, default=0.01)
    a = ap.parse_args()

    plant = Fmu(our_fmu("lv_plant", a.fmu_dir), "plant")
    autopilot = Fmu(our_fmu(a.autopilot, a.fmu_dir), "autopilot")
    guidance = Fmu(our_fmu("lv_guidance", a.fmu_dir), "guidance")  # default: the case study's pitch program
    fmus = [guidance, autopilot, plant]

    for f in fmus:
        f.fmu.setupExperiment(startTime=0.0, stopTime=a.stop_time)
        f.fmu.enterInitializationMode()
    plant.set("tau_a", a.tau_a)  # parameters are set in initialization mode
    plant.set("theta0", 0.0)
    for f in fmus:
        f.fmu.exitInitializationMode()

    # Inputs of the autopilot and where they come from; backstepping also reads the actuator.
    feeds = [("theta", plant), ("q", plant), ("theta_c", guidance)]
    if "delta" in autopilot.vr:
        feeds.append(("delta", plant))

    n = int(round(a.stop_time / a.step))
    for k in range(n):
        t = k * a.step
        for name, src in feeds:
            autopilot.set(name, src.get(name))
        plant.set("delta_c", autopilot.get("delta_c"))
        for f in fmus:
            f.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * a.step - t)

    theta, theta_c = plant.get("theta"), guidance.get("theta_c")
    print(f"{a.autopilot}: theta({a.stop_time:g} s) = {math.degrees(theta):.4f} deg, "
          f"theta_c = {math.degrees(theta_c):.4f} deg, theta - theta_c = {math.degrees(theta - theta_c):+.4f} deg")
    for f in fmus:
        f.close()


if __name__ == "__main__":
    main()
