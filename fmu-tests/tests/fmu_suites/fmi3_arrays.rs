//! FMI 3.0 arrays ([`ArrayElement`](lv_fmi3::lv_model_description::ArrayElement)) through the
//! C ABI: an array's value reference stands for its elements (nValues = sum of the sizes), the
//! later elements' value references are unknown, a set goes through every element's checks and
//! a refused element refuses the whole call.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

use lv_fmi3::glue as g;
use lv_fmi3::lv_model_description::{check3, to_xml3, Array, ModelInfo, VarDef};
use lv_fmi3::types::fmi3FMUState;
use lv_fmi3::State;
use lv_fmu_core::{Model, ModelError, Values};
use lv_fmu_tests::demo3::*;

const K: Array = Array { name: "k", len: 3, description: "gains k1..k3" };
const C: Array = Array { name: "c", len: 2, description: "sums" };

static VARS: [VarDef; 8] = [
    VarDef::independent("time", 0, ""),
    VarDef::input("u", 1, 0.0, ""),
    VarDef::output("y", 2, "y = k1 u"),
    VarDef::tunable("k_1", 10, 1.0, "k1").min(0.0).check(|x| x != 5.0, "{name} != 5").element_of(K, 0),
    VarDef::tunable("k_2", 11, 2.0, "k2").min(0.0).check(|x| x != 5.0, "{name} != 5").element_of(K, 1),
    VarDef::tunable("k_3", 12, 3.0, "k3").min(0.0).check(|x| x != 5.0, "{name} != 5").element_of(K, 2),
    VarDef::calculated("c_1", 20, "k1 + k2").element_of(C, 0),
    VarDef::calculated("c_2", 21, "k2 + k3").element_of(C, 1),
];
static INFO: ModelInfo = ModelInfo {
    model_name: "arr",
    model_identifier: "arr",
    variables: &VARS,
    outputs_depend_on: &[(2, &[1])],
    ..ModelInfo::DEFAULT
};

#[derive(Clone, Debug)]
struct Arr;
impl Arr {
    fn calc(v: &mut Values) -> Result<(), ModelError> {
        let (a, b, c) = (v.real(10)?, v.real(11)?, v.real(12)?);
        v.set_real(20, a + b)?;
        v.set_real(21, b + c)?;
        Ok(v.set_real(2, a * v.real(1)?)?)
    }
}
impl Model for Arr {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(_: &Values) -> Self {
        Arr
    }
    fn initialize(&mut self, v: &mut Values, _: f64, _: Option<f64>) -> Result<(), ModelError> {
        Arr::calc(v)
    }
    fn do_step(&mut self, v: &mut Values, _: f64, _: f64) -> Result<(), ModelError> {
        Arr::calc(v)
    }
    fn update_outputs(&mut self, v: &mut Values, _: f64) -> Result<(), ModelError> {
        Arr::calc(v)
    }
}

fn get(f: &Fmu<Arr>, vrs: &[u32], n: usize) -> (fmi3Status, Vec<f64>) {
    let mut out = vec![f64::NAN; n];
    let s = unsafe { g::get_float64::<Arr>(f.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
    (s, out)
}

fn set(f: &Fmu<Arr>, vrs: &[u32], x: &[f64]) -> fmi3Status {
    unsafe { g::set_float64::<Arr>(f.c, vrs.as_ptr(), vrs.len(), x.as_ptr(), x.len()) }
}

use lv_fmi3::types::fmi3Status;

#[test]
fn the_table_is_a_valid_fmi3_table_with_two_arrays() {
    assert_eq!(check3(&INFO), Vec::<String>::new());
    let x = to_xml3(&INFO, "");
    assert!(x.contains(r#"name="k" valueReference="10" description="gains k1..k3""#), "{x}");
    assert!(x.contains(r#"start="1.0 2.0 3.0">"#), "{x}");
    assert!(x.contains(r#"<Dimension start="3"/>"#) && x.contains(r#"<Dimension start="2"/>"#), "{x}");
    assert!(!x.contains("k_2") && !x.contains(r#"valueReference="21""#), "{x}");
}

/// `r` is fmi3Error, the last message has every needle, the instance is terminated (FMI 3.0.2
/// section 2.3.1); restores `saved`.
fn refused(f: &Fmu<Arr>, r: fmi3Status, saved: fmi3FMUState, needles: &[&str]) {
    assert_eq!((r, f.state()), (ERR, State::Terminated), "{}", f.log.all());
    for n in needles {
        assert!(f.log.last().contains(n), "{n}: {}", f.log.last());
    }
    assert_eq!(unsafe { g::set_fmu_state::<Arr>(f.c, saved) }, OK, "{}", f.log.all());
}

#[test]
fn an_array_vr_stands_for_its_elements() {
    let f = Fmu::<Arr>::cs(false);
    assert_eq!(set(&f, &[10], &[4.0, 6.0, 7.0]), OK, "{}", f.log.all());
    f.init(0.0);
    let saved = f.get_state();
    // Mixed with scalars; the sizes add up (1 + 3 + 2); c computed at initialization.
    let (s, v) = get(&f, &[1, 10, 20], 6);
    assert_eq!(s, OK, "{}", f.log.all());
    assert_eq!(v, [0.0, 4.0, 6.0, 7.0, 10.0, 13.0]);
    // nValues must be the sum of the sizes: both numbers named.
    refused(&f, get(&f, &[10], 1).0, saved, &["nValues = 1 but nValueReferences = 1 stand for 3 value(s)"]);
    refused(
        &f,
        set(&f, &[1, 10], &[0.0, 1.0, 2.0]),
        saved,
        &["nValues = 3 but nValueReferences = 2 stand for 4 value(s)"],
    );
    // The later elements are no FMI 3.0 variables.
    refused(
        &f,
        get(&f, &[11], 1).0,
        saved,
        &["unknown value reference 11", "element 1 of the array `k`, whose value reference is 10"],
    );
    refused(&f, set(&f, &[12], &[1.0]), saved, &[]);
    f.free_state(saved);
    // A set of the whole (tunable) array in step mode.
    assert_eq!(set(&f, &[10], &[1.5, 2.5, 3.5]), OK, "{}", f.log.all());
    let (s, v) = get(&f, &[10], 3);
    assert_eq!((s, v), (OK, vec![1.5, 2.5, 3.5]));
}

#[test]
fn a_refused_element_refuses_the_whole_call() {
    let f = Fmu::<Arr>::cs(false);
    f.init(0.0);
    let saved = f.get_state();
    // Element 2 below its min, then element 1 against its rule: nothing changes (the values
    // are read in terminated, before the restore).
    let r = set(&f, &[1, 10], &[0.5, 4.0, 4.0, -1.0]);
    assert!(f.log.last().contains("\"k_3\" (vr 12) = -1 is outside its range"), "{}", f.log.last());
    assert_eq!(get(&f, &[1, 10], 4).1, [0.0, 1.0, 2.0, 3.0]);
    refused(&f, r, saved, &[]);
    let r = set(&f, &[10], &[4.0, 5.0, 4.0]);
    assert!(f.log.last().contains("k_2 != 5"), "{}", f.log.last());
    assert_eq!(get(&f, &[1, 10], 4).1, [0.0, 1.0, 2.0, 3.0]);
    refused(&f, r, saved, &[]);
    // A calculated parameter array is not settable.
    refused(&f, set(&f, &[20], &[1.0, 2.0]), saved, &[]);
    assert_eq!(get(&f, &[1, 10], 4).1, [0.0, 1.0, 2.0, 3.0]);
    f.free_state(saved);
}
