"""The case study's closed loops as SSP 1.0 files (`lvfmu ssp`): XSD-valid, and run with no
code beyond loading and stepping by three SSP-capable masters — fmpy's `simulate_ssp`,
libcosim (`CosimExecution.from_ssp_file`) and Ecos (`EcosSimulation(ssp_path=...)`) — each
compared with `lvfmu simulate --ssp` in the same coupling scheme and clock:

| master | scheme | initialization | clock (doStep's t, h) | lvfmu options |
|---|---|---|---|---|
| fmpy 0.3.32 `simulate_ssp` | Jacobi | none (inputs 0.0 for the first step) | running sum | `--scheme jacobi --init-exchange 0 --clock sum` |
| libcosim (libcosimpy 0.0.6) | Jacobi | N exchanges in init mode + one after | int64 ns | `--scheme jacobi --clock ns` |
| Ecos (ecospy 0.7.2) | Jacobi | N exchanges in init mode + one after | running sum | `--scheme jacobi --clock sum` |

(N = number of components; read from their sources, see test_masters.py.) Same FMU binaries,
same calls, same double arguments: θ agrees bit for bit (TOL_SAME = 1e-12 rad is the issue's
bound; the measured difference is printed). The Gauss-Seidel run of `lvfmu simulate --ssp` (the
case-study master's scheme: the autopilot sees the plant of the same communication point)
differs from the Jacobi masters by one communication step of delay: within TOL_SCHEME.
θ(60 s) is within 0.5 deg of θc(60 s) in every run (the pitch program from Θ0 = 0 with
θc(0) = 10 deg; the PD's ramp lag (kd/kp)·θ̇c ≈ 0.07 deg remains).

fmpy's `simulate_ssp` applies only the parameter set it is handed, with names
`<component>.<variable>`: `component_parameter_set` reads the bindings of the .ssd into one
(that is the loading). Its rows are (t_k, values after doStep(t_k, h)), and its running-sum loop
`while time < stop_time` takes one step more than n = 6000; row k is compared with lvfmu's row
k + 1.
"""
import math
import time
import zipfile

import numpy as np
import pytest
from lxml import etree

import ssp_util
from conftest import REPORT

try:
    import ecospy
except OSError as e:  # libecosc.so links libtbb.so.12
    raise ImportError(f"ecospy cannot load its C library ({e}); install it with: apt-get install libtbb12") from e
import pyssp_standard
from fmpy.ssp.simulation import simulate_ssp
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

H = 0.01
T = 60.0
N = 6000
TOL_SAME = 1e-12  # rad, same scheme and clock
TOL_SCHEME = 5e-3  # rad, Gauss-Seidel vs Jacobi (one step of delay)
TOL_TRACK = math.radians(0.5)
LOOPS = ("pd", "backstepping", "adaptive_pd")


@pytest.fixture(scope="module")
def ssps(tmp_path_factory, fmu_paths):
    return ssp_util.write_ssps(tmp_path_factory.mktemp("ssp"))


@pytest.fixture(scope="module")
def ours(ssps, tmp_path_factory):
    """lvfmu simulate --ssp runs, cached by (loop, scheme, clock, init_exchange)."""
    d = tmp_path_factory.mktemp("lvfmu-ssp")
    cache = {}

    def run(loop, scheme="gauss-seidel", clock="product", init_exchange=None):
        key = (loop, scheme, clock, init_exchange)
        if key not in cache:
            out = d / f"{loop}-{scheme}-{clock}-{init_exchange}.csv"
            t0 = time.perf_counter()
            cols, line = ssp_util.simulate_ssp_lvfmu(ssps[loop], out, H, T, scheme, clock, init_exchange)
            cache[key] = (cols, time.perf_counter() - t0, line)
        return cache[key]

    return run


def _xsd(name):
    root = next(p for p in pyssp_standard.__path__)
    return etree.XMLSchema(etree.parse(f"{root}/resources/{name}"))


@pytest.mark.parametrize("loop", LOOPS)
def test_ssd_is_valid_against_the_ssp_1_0_xsd_of_pyssp_standard(ssps, loop):
    schema = _xsd("SystemStructureDescription.xsd")
    with zipfile.ZipFile(ssps[loop]) as z:
        names = z.namelist()
        doc = etree.fromstring(z.read("SystemStructure.ssd"))
    ok = schema.validate(doc)
    assert ok, "\n".join(f"line {e.line}: {e.message}" for e in schema.error_log)
    assert doc.get("version") == "1.0"
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    comps = doc.findall("ssd:System/ssd:Elements/ssd:Component", ns)
    assert [c.get("name") for c in comps] == ["guidance", "autopilot", "plant"]
    for c in comps:
        assert c.get("source") in names, c.get("source")
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in doc.findall("ssd:System/ssd:Connections/ssd:Connection", ns)}
    assert ("guidance", "theta_c", "autopilot", "theta_c") in conns
    assert ("autopilot", "delta_c", "plant", "delta_c") in conns
    assert (("plant", "delta", "autopilot", "delta") in conns) == (loop == "backstepping")
    # A unit on every Real connector of the case study's variables.
    units = {u.get("name") for u in doc.findall("ssd:Units/{http://ssp-standard.org/SSP1/SystemStructureCommon}Unit", ns)}
    for u in ("rad", "rad/s"):
        assert u in units
    assert float(doc.find("ssd:DefaultExperiment", ns).get("stopTime")) == 575.0


def _fmpy(ssp):
    t0 = time.perf_counter()
    r = simulate_ssp(str(ssp), stop_time=T, step_size=H, parameter_set=ssp_util.component_parameter_set(ssp))
    return r, time.perf_counter() - t0


def _libcosim(ssp, tmp_path):
    log_output_level(CosimLogLevel.FATAL)  # FMIL's "Start attribute is required" for `time` (test_masters.py)
    d = tmp_path / "unpacked"
    zipfile.ZipFile(ssp).extractall(d)
    t0 = time.perf_counter()
    ex = CosimExecution.from_ssp_file(str(d), step_size=int(round(H * 1e9)))
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx["plant"])}["theta"]
    obs = CosimObserver.create_time_series(buffer_size=N + 10)
    assert ex.add_observer(obs)
    assert obs.start_time_series(idx["plant"], vr, CosimVariableType.REAL)
    assert ex.simulate_until(int(round(T * 1e9))), ex.status()
    _, steps, theta = obs.time_series_real_samples(idx["plant"], vr, from_step=1, sample_count=N)
    assert list(steps) == list(range(1, N + 1))
    return np.array(theta), time.perf_counter() - t0


def _ecos(ssp):
    ecospy.EcosLib.set_log_level("warn")
    t0 = time.perf_counter()
    theta = np.empty(N)
    with ecospy.EcosSimulation(step_size=H, ssp_path=str(ssp)) as sim:
        assert sim.init(parameter_set="case_study"), ecospy.EcosLib.get_last_error()
        for k in range(N):
            sim.step()
            theta[k] = sim.get_real("plant::theta")
        theta_c = sim.get_real("guidance::theta_c")
        sim.terminate()
    return theta, theta_c, time.perf_counter() - t0


def _check(master, loop, theta, ref, theta_c_end, wall, ref_wall, gs):
    assert theta.shape == (N,) and np.all(np.isfinite(theta)), master
    d = float(np.max(np.abs(theta - ref)))
    d_gs = float(np.max(np.abs(theta - gs)))
    err = abs(theta[-1] - theta_c_end)
    REPORT.append(f"ssp {loop} via {master}: theta(60 s) = {theta[-1]:.15f} rad, theta - theta_c = "
                  f"{math.degrees(theta[-1] - theta_c_end):+.4f} deg; max|theta - lvfmu same scheme| = {d:.1e} rad "
                  f"(bit for bit: {d == 0.0}); vs lvfmu Gauss-Seidel {d_gs:.2e} rad; wall {master} {wall:.2f} s, "
                  f"lvfmu {ref_wall:.2f} s")
    assert err < TOL_TRACK, f"{master} {loop}: |theta(60) - theta_c(60)| = {math.degrees(err):.3f} deg"
    assert d < TOL_SAME, f"{master} {loop}: max|theta - lvfmu| = {d:.3e} rad"
    assert d_gs < TOL_SCHEME, f"{master} {loop}: Gauss-Seidel differs by {d_gs:.3e} rad"
    assert d_gs > 1e3 * TOL_SAME, f"{master} {loop}: Gauss-Seidel within {d_gs:.1e} rad: the comparison is blind"


@pytest.mark.parametrize("loop", LOOPS)
def test_lvfmu_gauss_seidel_converges(ours, loop):
    cols, wall, line = ours(loop)
    assert len(cols["time"]) == N + 1 and cols["time"][-1] == T
    err = abs(cols["plant.theta"][-1] - cols["guidance.theta_c"][-1])
    REPORT.append(f"ssp {loop} via lvfmu simulate --ssp (Gauss-Seidel): {line}")
    assert err < TOL_TRACK, f"{loop}: |theta - theta_c|(60 s) = {math.degrees(err):.3f} deg"


@pytest.mark.parametrize("loop", LOOPS)
def test_fmpy_simulate_ssp(ssps, ours, loop):
    r, wall = _fmpy(ssps[loop])
    assert len(r) >= N
    cols, ref_wall, _ = ours(loop, "jacobi", "sum", 0)
    # fmpy's row k holds the values after doStep(t_k, h): lvfmu's row k + 1.
    assert np.array_equal(r["time"][:N], cols["time"][:N])
    theta = np.asarray(r["plant.theta"][:N])
    _check("fmpy simulate_ssp", loop, theta, cols["plant.theta"][1:], cols["guidance.theta_c"][-1], wall, ref_wall,
           ours(loop)[0]["plant.theta"][1:])


@pytest.mark.parametrize("loop", LOOPS)
def test_libcosim_from_ssp_file(ssps, ours, loop, tmp_path):
    theta, wall = _libcosim(ssps[loop], tmp_path)
    cols, ref_wall, _ = ours(loop, "jacobi", "ns")
    _check("libcosim", loop, theta, cols["plant.theta"][1:], cols["guidance.theta_c"][-1], wall, ref_wall,
           ours(loop)[0]["plant.theta"][1:])


@pytest.mark.parametrize("loop", LOOPS)
def test_ecos_ssp(ssps, ours, loop):
    theta, theta_c, wall = _ecos(ssps[loop])
    cols, ref_wall, _ = ours(loop, "jacobi", "sum")
    assert theta_c == cols["guidance.theta_c"][-1]
    _check("Ecos", loop, theta, cols["plant.theta"][1:], theta_c, wall, ref_wall, ours(loop)[0]["plant.theta"][1:])


# ---------------------------------------------------------------- a third-party FMU in an SSP

from test_third_party import third_party_fmu  # noqa: E402,F401  (the pythonfmu plant fixture)

THIRD_PARTY_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="third_party">
  <ssd:System name="third_party">
    <ssd:ParameterBindings><ssd:ParameterBinding source="resources/vehicle.ssv"/></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="guidance" type="application/x-fmu-sharedlibrary" source="resources/lv_guidance.fmu">
        <ssd:Connectors><ssd:Connector name="theta_c" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="vehicle"><ssv:Parameters>
            <ssv:Parameter name="profile"><ssv:Integer value="0"/></ssv:Parameter>
            <ssv:Parameter name="theta_constant"><ssv:Real value="0.0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="autopilot" type="application/x-fmu-sharedlibrary" source="resources/lv_pd.fmu">
        <ssd:Connectors>
          <ssd:Connector name="theta" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="q" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="theta_c" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="delta_c" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="plant" type="application/x-fmu-sharedlibrary" source="resources/ThirdPartyPitch.fmu">
        <ssd:Connectors>
          <ssd:Connector name="delta_c" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="theta" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="q" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="delta" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="guidance" startConnector="theta_c" endElement="autopilot" endConnector="theta_c"/>
      <ssd:Connection startElement="plant" startConnector="theta" endElement="autopilot" endConnector="theta"/>
      <ssd:Connection startElement="plant" startConnector="q" endElement="autopilot" endConnector="q"/>
      <ssd:Connection startElement="autopilot" startConnector="delta_c" endElement="plant" endConnector="delta_c"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="60.0"/>
</ssd:SystemStructureDescription>
"""

VEHICLE_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="vehicle">
  <ssv:Parameters>
    <ssv:Parameter name="plant.G"><ssv:Real value="2.0"/></ssv:Parameter>
    <ssv:Parameter name="plant.tau_a"><ssv:Real value="0.05"/></ssv:Parameter>
    <ssv:Parameter name="plant.theta0"><ssv:Real value="1.0"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def _libpython():
    """The shared libpython of this interpreter: pythonfmu's binary does not link it (it
    expects a Python host), so a non-Python master such as lvfmu needs it preloaded."""
    import pathlib
    import sysconfig
    name = sysconfig.get_config_var("LDLIBRARY") or ""
    for d in (sysconfig.get_config_var("LIBDIR"), "/usr/lib/x86_64-linux-gnu"):
        p = pathlib.Path(d or "") / name
        if name.endswith(".so") or ".so." in name:
            if p.is_file():
                return p
    return None


def test_simulate_ssp_runs_a_system_with_a_third_party_plant(third_party_fmu, fmu_paths, tmp_path):
    """Any SSP of CS FMUs, not only ours: a hand-written .ssd (parameters of the pythonfmu plant
    in a system-level .ssv, the guidance's inline) with the pythonfmu plant of
    test_third_party.py, our lv_pd and lv_guidance (constant 0), run by `lvfmu simulate --ssp`
    (Gauss-Seidel: converges) and, in the Jacobi scheme, bit for bit like fmpy's simulate_ssp."""
    lib = _libpython()
    if lib is None:
        pytest.skip("no shared libpython for this interpreter: pythonfmu's FMU cannot load outside Python")
    ssp = tmp_path / "third_party.ssp"
    with zipfile.ZipFile(ssp, "w") as z:
        z.writestr("SystemStructure.ssd", THIRD_PARTY_SSD)
        z.writestr("resources/vehicle.ssv", VEHICLE_SSV)
        z.write(third_party_fmu, "resources/ThirdPartyPitch.fmu")
        z.write(fmu_paths["lv_pd"], "resources/lv_pd.fmu")
        z.write(fmu_paths["lv_guidance"], "resources/lv_guidance.fmu")
    with zipfile.ZipFile(ssp) as z:
        schema = _xsd("SystemStructureDescription.xsd")
        assert schema.validate(etree.fromstring(z.read("SystemStructure.ssd"))), schema.error_log

    import os
    env_preload = os.environ.get("LD_PRELOAD")
    os.environ["LD_PRELOAD"] = str(lib)
    try:
        gs, line = ssp_util.simulate_ssp_lvfmu(ssp, tmp_path / "gs.csv", H, T)
        jac, _ = ssp_util.simulate_ssp_lvfmu(ssp, tmp_path / "jacobi.csv", H, T, "jacobi", "sum", 0)
    finally:
        if env_preload is None:
            del os.environ["LD_PRELOAD"]
        else:
            os.environ["LD_PRELOAD"] = env_preload
    theta = gs["plant.theta"]
    assert theta[0] == 1.0, "plant.theta0 = 1 from the system-level .ssv"
    tail = np.abs(theta[gs["time"] >= T - 10.0])
    REPORT.append(f"ssp third-party (pythonfmu plant + lv_pd + lv_guidance) via lvfmu simulate --ssp: {line}; "
                  f"max|theta| over the last 10 s {tail.max():.2e} rad")
    assert tail.max() < 1e-3

    r = simulate_ssp(str(ssp), stop_time=T, step_size=H, parameter_set=ssp_util.component_parameter_set(ssp))
    d = float(np.max(np.abs(np.asarray(r["plant.theta"][:N]) - jac["plant.theta"][1:])))
    REPORT.append(f"ssp third-party: fmpy simulate_ssp vs lvfmu --scheme jacobi --clock sum --init-exchange 0: "
                  f"max|dtheta| = {d:.1e} rad")
    assert d < TOL_SAME
