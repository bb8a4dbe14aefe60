"""Pair one of our autopilot FMUs with your own plant FMU (any FMI 2.0 Co-Simulation FMU).

    python examples/own_plant_fmpy.py my_plant.fmu [--autopilot FILE.fmu]
        [--theta theta --q q --delta-c delta_c] [--param G=2.0 --param tau_a=0.05] [--theta-c 0.0]

Your plant needs an input for the commanded deflection (rad) and outputs for the pitch angle
(rad) and rate (rad/s); tell the script their names if they differ from ours. The autopilot's
gains keep their defaults (the case study's design: lv_pd kp = 0.43, kd = 0.99); set
`--ap-param kp=...` to change them. The command θc is held constant (`--theta-c`). The loop is
Gauss-Seidel: the autopilot sees the plant's outputs of the same communication point. Without
--autopilot: the installed wheel's lv_pd (`lvfmu.fmu("lv_pd")`).
"""
import argparse
import math
import shutil

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def load(path, name, params, validate=True):
    md = read_model_description(str(path), validate=validate)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(path))
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.unzipped = unzipped
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    for k, v in params.items():  # start values, before initialization
        f.setReal([vr[k]], [v])
    f.enterInitializationMode()
    f.exitInitializationMode()
    return f, vr


def pairs(items):
    return {k: float(v) for k, v in (s.split("=", 1) for s in items)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plant")
    ap.add_argument("--autopilot", help="the autopilot .fmu (default: the installed wheel's lv_pd)")
    ap.add_argument("--theta", default="theta", help="plant output: pitch angle, rad")
    ap.add_argument("--q", default="q", help="plant output: pitch rate, rad/s")
    ap.add_argument("--delta-c", default="delta_c", help="plant input: commanded deflection, rad")
    ap.add_argument("--param", action="append", default=[], help="plant parameter NAME=VALUE")
    ap.add_argument("--ap-param", action="append", default=[], help="autopilot parameter NAME=VALUE")
    ap.add_argument("--theta-c", type=float, default=0.0, help="constant command, rad")
    ap.add_argument("--stop-time", type=float, default=60.0)
    ap.add_argument("--step", type=float, default=0.01)
    a = ap.parse_args()

    # validate=False: some generators' modelDescriptions (e.g. pythonfmu's) fail fmpy's checks.
    plant, pv = load(a.plant, "plant", pairs(a.param), validate=False)
    if a.autopilot is None:
        import lvfmu  # the wheel: pip install lvfmu-*.whl

        a.autopilot = str(lvfmu.fmu("lv_pd"))
    auto, av = load(a.autopilot, "autopilot", pairs(a.ap_param) | {"theta_c": a.theta_c})

    n = int(round(a.stop_time / a.step))
    theta = np.empty(n + 1)
    theta[0] = plant.getReal([pv[a.theta]])[0]
    for k in range(n):
        y = plant.getReal([pv[a.theta], pv[a.q]])
        auto.setReal([av["theta"], av["q"]], y)
        plant.setReal([pv[a.delta_c]], auto.getReal([av["delta_c"]]))
        t = k * a.step
        for f in (auto, plant):
            f.doStep(currentCommunicationPoint=t, communicationStepSize=a.step)
        theta[k + 1] = plant.getReal([pv[a.theta]])[0]

    tail = np.abs(theta[-int(10.0 / a.step):] - a.theta_c).max()
    print(f"own plant + {a.autopilot}: theta(0) = {theta[0]:.4f} rad, theta({a.stop_time:g} s) = {theta[-1]:.3e} rad, "
          f"max|theta - theta_c| over the last 10 s = {tail:.3e} rad ({math.degrees(tail):.2e} deg)")
    for f in (auto, plant):
        f.terminate()
        f.freeInstance()
        shutil.rmtree(f.unzipped, ignore_errors=True)


if __name__ == "__main__":
    main()
