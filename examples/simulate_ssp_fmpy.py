"""Run one of our closed loops as an SSP file with fmpy's own SSP master.

    python examples/simulate_ssp_fmpy.py [FILE.ssp]

Without FILE.ssp: the installed wheel's backstepping loop (`lvfmu.ssp("backstepping")`); in a
checkout, `lvfmu build && lvfmu ssp` writes target/ssp/{pd,backstepping,adaptive_pd}.ssp.

The .ssp holds the three FMUs (guidance, autopilot, plant), their connections and the
parameter values of the case study's run, bound to each component. fmpy's `simulate_ssp`
applies only the parameter set it is given, with names `<component>.<variable>`, so we collect
the bindings of the .ssd into one. (fmpy's master is Jacobi: every FMU steps on the values of
the previous communication point.)
"""
import math
import sys

from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd


def parameters(ssp):
    """The component parameter bindings of the .ssd as one set named `<component>.<variable>`."""
    ps = ParameterSet(name="case_study")
    for component in read_ssd(ssp).system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    q = Parameter(name=f"{component.name}.{p.name}")
                    q.type, q.value = p.type, p.value
                    ps.parameters.append(q)
    return ps


def main():
    if len(sys.argv) > 1:
        ssp = sys.argv[1]
    else:
        import lvfmu  # the wheel: pip install lvfmu-*.whl

        ssp = str(lvfmu.ssp("backstepping"))
    # The .ssd's DefaultExperiment runs the whole 575 s pitch program; the first 60 s suffice here.
    result = simulate_ssp(ssp, stop_time=60.0, step_size=0.01, parameter_set=parameters(ssp))
    # Row k holds the time t_k at which a step starts and the values after it (at t_k + h):
    # the row of t = 59.99 s holds the values at 60 s.
    last = result[int(round(60.0 / 0.01)) - 1]
    theta, theta_c = last["plant.theta"], last["guidance.theta_c"]
    print(f"{ssp}: {len(result)} steps, theta(60 s) = {math.degrees(theta):.4f} deg, "
          f"theta_c = {math.degrees(theta_c):.4f} deg, theta - theta_c = {math.degrees(theta - theta_c):+.4f} deg")


if __name__ == "__main__":
    main()
