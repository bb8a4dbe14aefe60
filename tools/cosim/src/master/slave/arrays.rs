//! FMI 3.0 arrays seen through FMI 2.0 scalar names. The tools name parameters as in FMI 2.0
//! (`kappa_manual_3`, see `lv_fmus::KAPPA_MANUAL`); an FMI 3.0 FMU of this workspace has the
//! array `kappa_manual` instead (`lv_model_description::Array`). The convention, the one of
//! the tables: element `k` (0-based) of a one-dimensional Float64 array `a` with a fixed
//! `<Dimension start="n"/>` is the FMI 2.0 scalar `a_<k+1>`. Such a name is mapped to (the
//! array's value reference, `k`, `n`) from the FMI 3.0 modelDescription (fmi-rs's
//! `ModelVariable::dimensions`), and the element is read or set by getting the whole array,
//! replacing the element and setting the whole array back (FMI 3.0 gets and sets arrays
//! whole).

use super::Slave;
use anyhow::{anyhow, Result};
use fmi_rs::model_description::fmi3::{Dimension, ModelDescription, VariableType};
use std::collections::BTreeMap;

/// Element `index` of the array with value reference `vr` and `len` elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Element {
    pub vr: u32,
    pub index: usize,
    pub len: usize,
}

/// The FMI 2.0 scalar names of the elements of the one-dimensional Float64 arrays of `md`.
pub(crate) fn elements3(md: &ModelDescription) -> BTreeMap<String, Element> {
    let mut out = BTreeMap::new();
    for v in &md.modelVariables {
        let (VariableType::Float64 { .. }, [Dimension::Fixed { start: len }]) = (&v.variableType, &v.dimensions[..])
        else {
            continue;
        };
        for index in 0..*len {
            out.insert(format!("{}_{}", v.name, index + 1), Element { vr: v.valueReference, index, len: *len });
        }
    }
    out
}

/// The array of `e` read by `get`, element `e.index` replaced by `x`, written by `set`.
pub(crate) fn replace(
    e: Element,
    x: f64,
    get: impl FnOnce(&mut [f64]) -> Result<()>,
    set: impl FnOnce(&[f64]) -> Result<()>,
) -> Result<()> {
    let mut all = vec![f64::NAN; e.len];
    get(&mut all)?;
    *all.get_mut(e.index).ok_or_else(|| anyhow!("array element {} beyond its {} elements", e.index, e.len))? = x;
    set(&all)
}

/// Element `e.index` of the array read by `get`.
pub(crate) fn element(e: Element, get: impl FnOnce(&mut [f64]) -> Result<()>) -> Result<f64> {
    let mut all = vec![f64::NAN; e.len];
    get(&mut all)?;
    all.get(e.index).copied().ok_or_else(|| anyhow!("array element {} beyond its {} elements", e.index, e.len))
}

impl Slave {
    /// The array element called `name` (an FMI 2.0 scalar name), if the FMU has one.
    pub(crate) fn array_element(&self, name: &str) -> Option<Element> {
        self.elements.get(name).copied()
    }

    /// Sets the array element `e` to `x` (get, replace, set).
    pub(crate) fn set_element(&mut self, e: Element, x: f64) -> Result<()> {
        let mut all = vec![f64::NAN; e.len];
        self.get_reals(&[e.vr], &mut all)?;
        *all.get_mut(e.index).ok_or_else(|| anyhow!("array element {} beyond its {} elements", e.index, e.len))? = x;
        self.set_reals(&[e.vr], &all)
    }

    /// The value of the array element `e`.
    pub(crate) fn get_element(&mut self, e: Element) -> Result<f64> {
        element(e, |a| self.get_reals(&[e.vr], a))
    }
}
