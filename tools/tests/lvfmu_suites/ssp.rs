//! `lvfmu ssp` and `lvfmu simulate --ssp` (tools/cosim/src/ssp/): the written systems read back, run
//! with the Gauss-Seidel scheme they equal the case-study master, and the reader's refusals.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::fmu_dir;

use lv_cosim::master::{self, MasterOptions, StepPolicy};
use lv_cosim::ssp::read::{self, Value};
use lv_cosim::ssp::run::{self, Clock, Scheme, SspOptions};
use lv_cosim::ssp::write;
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn ssp_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lvfmu-ssp");
        let written = write::write_all(&dir, fmu_dir()).unwrap();
        assert_eq!(written.len(), 3);
        dir
    })
}

#[test]
fn written_systems_read_back_with_the_runs_parameters() {
    let gains = Gains::case_study(Variant::Paper);
    for l in write::loops().unwrap() {
        let sys = read::open(&ssp_dir().join(format!("{}.ssp", l.name))).unwrap();
        assert_eq!(sys.name, l.name);
        assert_eq!(sys.stop_time, Some(l.run.t_end));
        let names: Vec<_> = sys.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["guidance", "autopilot", "plant"]);
        let plant = &sys.components[2];
        let expected = (lv_fmus::plant().parameters)(&l.run, &gains, GainSet::Sampled);
        assert_eq!(plant.parameters.len(), expected.len());
        for ((n, v), (en, ev)) in plant.parameters.iter().zip(&expected) {
            assert_eq!((n.as_str(), *v), (*en, Value::Real(*ev)), "{}: plant parameter", l.name);
        }
        let has_delta = sys.connections.iter().any(|c| c.end == ("autopilot".into(), "delta".into()));
        assert_eq!(has_delta, l.name == "backstepping");
        assert!(sys.fmu_path(plant).is_file());
    }
}

/// The Gauss-Seidel run of an .ssp against the case-study master on the same run: the master
/// evaluates θc(t_k) itself, the SSP has the guidance FMU (θc at (k−1)h + h instead of k·h);
/// measured: equal bit for bit over 60 s.
#[test]
fn gauss_seidel_ssp_run_equals_the_case_study_master() {
    let gains = Gains::case_study(Variant::Paper);
    for l in write::loops().unwrap().into_iter().filter(|l| l.name != "adaptive_pd") {
        let sys = read::open(&ssp_dir().join(format!("{}.ssp", l.name))).unwrap();
        let o = SspOptions {
            step: 0.01,
            stop_time: Some(60.0),
            scheme: Scheme::GaussSeidel,
            clock: Clock::Product,
            init_exchange: None,
        };
        let r = run::run(&sys, &o).unwrap();
        assert_eq!(r.order, ["guidance", "autopilot", "plant"]);
        assert_eq!(r.rows.len(), 6001);
        let th = r.columns.iter().position(|c| c == "plant.theta").unwrap();
        let opts = MasterOptions { steps: StepPolicy::Fixed(0.01), output_step: 0.01, gain_set: GainSet::Sampled };
        let m = master::simulate(fmu_dir(), &l.run, &gains, &opts).unwrap();
        assert!(m.error.is_none());
        let mut max_d: f64 = 0.0;
        for (a, b) in r.rows.iter().zip(&m.traj.rows) {
            assert_eq!(a[0], b[0], "time grid");
            max_d = max_d.max((a[th] - b[1]).abs());
        }
        println!("{}: max|theta_ssp - theta_master| over 60 s = {max_d:.3e} rad", l.name);
        assert_eq!(max_d, 0.0, "{}: the SSP run differs from the master", l.name);
    }
}

const HEAD: &str = r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="t">"#;

fn parse(system: &str) -> Result<read::System, String> {
    read::parse_ssd(&format!("{HEAD}{system}</ssd:SystemStructureDescription>"), Path::new("/nonexistent"))
        .map_err(|e| format!("{e:#}"))
}

#[test]
fn reader_accepts_system_bindings_and_transformations() {
    let s = parse(
        r#"<ssd:System name="s">
          <ssd:Elements>
            <ssd:Component name="a" source="resources/a.fmu">
              <ssd:Connectors><ssd:Connector name="y" kind="output"/></ssd:Connectors>
            </ssd:Component>
            <ssd:Component name="b" source="resources/b.fmu">
              <ssd:Connectors><ssd:Connector name="u" kind="input"/></ssd:Connectors>
              <ssd:ParameterBindings><ssd:ParameterBinding prefix="p_"><ssd:ParameterValues>
                <ssv:ParameterSet version="1.0" name="x"><ssv:Parameters>
                  <ssv:Parameter name="n"><ssv:Integer value="3"/></ssv:Parameter>
                </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
            </ssd:Component>
          </ssd:Elements>
          <ssd:Connections>
            <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u">
              <ssc:LinearTransformation factor="2.5" offset="-1"/>
            </ssd:Connection>
          </ssd:Connections>
          <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="x"><ssv:Parameters>
              <ssv:Parameter name="a.k"><ssv:Real value="0.25"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
        </ssd:System>
        <ssd:DefaultExperiment startTime="1" stopTime="2.5"/>"#,
    )
    .unwrap();
    assert_eq!((s.start_time, s.stop_time), (1.0, Some(2.5)));
    assert_eq!(s.components[0].parameters, [("k".to_string(), Value::Real(0.25))]);
    assert_eq!(s.components[1].parameters, [("p_n".to_string(), Value::Integer(3))]);
    let c = &s.connections[0];
    assert_eq!((c.factor, c.offset), (2.5, -1.0));
    assert_eq!(s.components[1].connectors[0].kind, "input");
}

#[test]
fn reader_refuses_what_it_cannot_run() {
    let comp = r#"<ssd:Component name="a" source="a.fmu"/>"#;
    let cases = [
        (
            format!(r#"<ssd:System name="s"><ssd:Elements>{comp}<ssd:System name="inner"/></ssd:Elements></ssd:System>"#),
            "nested <ssd:System> `inner`",
        ),
        (
            r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" type="application/x-ssp-package" source="x.ssp"/></ssd:Elements></ssd:System>"#.to_string(),
            "only FMUs",
        ),
        (
            format!(
                r#"<ssd:System name="s"><ssd:Elements>{comp}</ssd:Elements><ssd:Connections>
                <ssd:Connection startConnector="in" endElement="a" endConnector="u"/></ssd:Connections></ssd:System>"#
            ),
            "system connectors are not supported",
        ),
        (
            format!(
                r#"<ssd:System name="s"><ssd:Elements>{comp}</ssd:Elements><ssd:Connections>
                <ssd:Connection startElement="zz" startConnector="y" endElement="a" endConnector="u"/></ssd:Connections></ssd:System>"#
            ),
            "no component `zz`",
        ),
        (
            format!(
                r#"<ssd:System name="s"><ssd:Elements>{comp}</ssd:Elements><ssd:ParameterBindings><ssd:ParameterBinding>
                <ssd:ParameterValues><ssv:ParameterSet version="1.0" name="x"><ssv:Parameters>
                <ssv:Parameter name="a.k"><ssv:Real value="fast"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>
                </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:System>"#
            ),
            "parameter `a.k` = `fast` is not a number",
        ),
        ("".to_string(), "no <ssd:System>"),
    ];
    for (xml, needle) in cases {
        let e = parse(&xml).map(|_| ()).unwrap_err();
        assert!(e.contains(needle), "expected `{needle}` in: {e}");
    }
}

#[test]
fn simulate_ssp_refuses_bad_options() {
    let sys = read::open(&ssp_dir().join("pd.ssp")).unwrap();
    let o =
        SspOptions { step: 0.0, stop_time: Some(1.0), scheme: Scheme::Jacobi, clock: Clock::Sum, init_exchange: None };
    let e = run::run(&sys, &o).unwrap_err().to_string();
    assert!(e.contains("--step 0"), "{e}");
    let o = SspOptions { step: 0.01, stop_time: Some(-1.0), ..o };
    let e = run::run(&sys, &o).unwrap_err().to_string();
    assert!(e.contains("stop time -1"), "{e}");
}
