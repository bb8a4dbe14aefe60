//! The variable values owned by the glue, and the value-reference map built from the table.

use crate::error::{ModelError, ValueError};
use lv_model_description::{Causality, ModelInfo, VarDef, VarType};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The source of [`Values::parameter_generation`]: one counter per process (per loaded library),
/// so that no two parameter contents ever get the same generation, whichever `Values` they
/// live in (copies, snapshots, restored states).
static NEXT_GENERATION: AtomicU64 = AtomicU64::new(1);

fn fresh_generation() -> u64 {
    NEXT_GENERATION.fetch_add(1, Ordering::Relaxed)
}

/// Whether the generation covers the variable: parameters (fixed and tunable) and calculated
/// parameters.
fn is_parameter(var: &VarDef) -> bool {
    matches!(var.causality, Causality::Parameter | Causality::CalculatedParameter)
}

/// Largest value reference for which [`VarIndex`] keeps a dense vr-indexed table (4 bytes per
/// vr up to it).
pub const DENSE_LIMIT: u32 = 4096;

/// Where the value of one variable lives.
#[derive(Debug, Clone, Copy)]
pub struct Slot {
    pub vr: u32,
    pub ty: VarType,
    /// Index into [`Values::reals`], [`Values::integers`] or [`Values::booleans`].
    pub index: usize,
    pub var: &'static VarDef,
    /// A parameter or calculated parameter (covered by [`Values::parameter_generation`]).
    pub parameter: bool,
}

/// vr → slot map of a table: slots sorted by vr, found through a dense vr-indexed table when
/// the value references are small (as in every FMU of this workspace), by binary search
/// otherwise. The models read every input and parameter at each step, so this lookup is on the
/// hot path of `fmi2DoStep` and of every get/set.
#[derive(Debug)]
pub struct VarIndex {
    pub info: &'static ModelInfo,
    slots: Vec<Slot>,
    /// `dense[vr]` = position of `vr` in `slots` + 1 (0: no such vr); empty when the largest
    /// vr is above [`DENSE_LIMIT`].
    dense: Vec<u32>,
    pub n_reals: usize,
    pub n_integers: usize,
    pub n_booleans: usize,
    /// [`ModelInfo::states`] as slots (state, derivative), in the order of the state vector:
    /// found once, not by a search of the table at every step.
    states: Vec<(Slot, Slot)>,
    /// The Real indices of the independent variable(s) (the time).
    independent: Vec<usize>,
}

impl VarIndex {
    pub fn new(info: &'static ModelInfo) -> Self {
        let (mut nr, mut ni, mut nb) = (0, 0, 0);
        let mut slots = Vec::with_capacity(info.variables.len());
        for v in info.variables {
            let counter = match v.ty {
                VarType::Real => &mut nr,
                VarType::Integer => &mut ni,
                VarType::Boolean => &mut nb,
            };
            slots.push(Slot { vr: v.vr, ty: v.ty, index: *counter, var: v, parameter: is_parameter(v) });
            *counter += 1;
        }
        slots.sort_by_key(|s| s.vr);
        let max_vr = slots.last().map_or(0, |s| s.vr);
        let mut dense = Vec::new();
        if max_vr <= DENSE_LIMIT {
            dense = vec![0; max_vr as usize + 1];
            for (i, s) in slots.iter().enumerate() {
                if let Some(d) = dense.get_mut(s.vr as usize) {
                    *d = i as u32 + 1;
                }
            }
        }
        let mut idx = VarIndex {
            info,
            slots,
            dense,
            n_reals: nr,
            n_integers: ni,
            n_booleans: nb,
            states: Vec::new(),
            independent: Vec::new(),
        };
        let states: Vec<(Slot, Slot)> =
            info.states().filter_map(|(s, d)| Some((*idx.slot(s.vr)?, *idx.slot(d.vr)?))).collect();
        let independent = idx
            .slots
            .iter()
            .filter(|s| s.var.causality == Causality::Independent && s.ty == VarType::Real)
            .map(|s| s.index)
            .collect();
        idx.states = states;
        idx.independent = independent;
        idx
    }

    /// The continuous states and their derivatives (slots), in the order of the state vector
    /// ([`ModelInfo::states`]).
    pub fn states(&self) -> &[(Slot, Slot)] {
        &self.states
    }

    /// The Real indices (into [`Values::reals`]) of the independent variable(s).
    pub fn independent(&self) -> &[usize] {
        &self.independent
    }

    pub fn slot(&self, vr: u32) -> Option<&Slot> {
        if self.dense.is_empty() {
            return self.slots.binary_search_by_key(&vr, |s| s.vr).ok().and_then(|i| self.slots.get(i));
        }
        match self.dense.get(vr as usize) {
            Some(&d) if d > 0 => self.slots.get(d as usize - 1),
            _ => None,
        }
    }

    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }
}

/// The values of all variables, one vector per base type, indexed by the position of the
/// variable among the variables of that type in the table (see [`Values::index_of`]). Models
/// usually go through the vr-based accessors ([`Values::real`], [`Values::set_real`], ...),
/// which return a [`ValueError`] on an unknown vr or a type mismatch so `?` propagates it, or
/// through the typed reads/writes ([`Values::read`], [`Values::read_checked`], [`Values::write`])
/// that `lv_fmu_core::variables!` generates calls to.
///
/// **Parameter generation.** [`Values::parameter_generation`] changes whenever the value of a
/// parameter or calculated parameter may have changed: a write through [`Values::set_real`] &
/// co. or [`Values::write`] that changes a stored value, fmi2SetReal/Integer/Boolean of a
/// parameter, fmi2Reset, fmi2SetFMUstate and fmi2DeSerializeFMUstate. A new generation comes
/// from a process-wide counter, so two `Values` with the same generation hold the same
/// parameters (a copy keeps its generation until one of its parameters changes). A model
/// caches what it derives from the parameters against it ([`crate::ParamCache`]). The vectors
/// below are public for reading; code that writes a parameter's entry in them directly must
/// call [`Values::parameters_changed`].
#[derive(Debug, Clone)]
pub struct Values {
    pub reals: Vec<f64>,
    pub integers: Vec<i32>,
    pub booleans: Vec<bool>,
    index: Arc<VarIndex>,
    generation: u64,
}

impl Values {
    /// All variables at their start values (0 / false where the table gives none).
    pub fn start(info: &'static ModelInfo) -> Self {
        Self::start_with(Arc::new(VarIndex::new(info)))
    }

    pub(crate) fn start_with(index: Arc<VarIndex>) -> Self {
        let mut v = Values {
            reals: vec![0.0; index.n_reals],
            integers: vec![0; index.n_integers],
            booleans: vec![false; index.n_booleans],
            index,
            generation: fresh_generation(),
        };
        v.reset_to_start();
        v
    }

    pub(crate) fn reset_to_start(&mut self) {
        self.parameters_changed();
        let index = Arc::clone(&self.index);
        for s in index.slots() {
            let x = s.var.start.unwrap_or(0.0);
            match s.ty {
                VarType::Real => {
                    if let Some(r) = self.reals.get_mut(s.index) {
                        *r = x;
                    }
                }
                VarType::Integer => {
                    if let Some(r) = self.integers.get_mut(s.index) {
                        *r = x as i32;
                    }
                }
                VarType::Boolean => {
                    if let Some(r) = self.booleans.get_mut(s.index) {
                        *r = x != 0.0;
                    }
                }
            }
        }
    }

    /// The generation of the parameter values (see the type's documentation): equal
    /// generations mean equal parameters and calculated parameters.
    pub fn parameter_generation(&self) -> u64 {
        self.generation
    }

    /// Writes `t` into the independent variable(s) (the time).
    pub(crate) fn set_time(&mut self, t: f64) {
        for &k in &self.index.independent {
            if let Some(r) = self.reals.get_mut(k) {
                *r = t;
            }
        }
    }

    /// Starts a new parameter generation: for code that changed parameters other than through
    /// the setters (which call it themselves when a stored parameter value changes).
    pub fn parameters_changed(&mut self) {
        self.generation = fresh_generation();
    }

    pub fn info(&self) -> &'static ModelInfo {
        self.index.info
    }

    pub fn var_index(&self) -> &VarIndex {
        &self.index
    }

    pub(crate) fn var_index_arc(&self) -> Arc<VarIndex> {
        Arc::clone(&self.index)
    }

    /// Type and per-type index of the variable `vr`.
    pub fn index_of(&self, vr: u32) -> Option<(VarType, usize)> {
        self.index.slot(vr).map(|s| (s.ty, s.index))
    }

    fn slot_of(&self, vr: u32, ty: VarType) -> Result<Slot, ValueError> {
        match self.index.slot(vr) {
            None => Err(ValueError::UnknownVr(vr)),
            Some(s) if s.ty != ty => Err(ValueError::WrongType { vr, name: s.var.name, is: s.ty, wanted: ty }),
            Some(s) => Ok(*s),
        }
    }

    fn missing(vr: u32) -> ValueError {
        ValueError::NoStorage(vr)
    }

    pub fn real(&self, vr: u32) -> Result<f64, ValueError> {
        let s = self.slot_of(vr, VarType::Real)?;
        self.reals.get(s.index).copied().ok_or_else(|| Self::missing(vr))
    }

    pub fn set_real(&mut self, vr: u32, x: f64) -> Result<(), ValueError> {
        let s = self.slot_of(vr, VarType::Real)?;
        let r = self.reals.get_mut(s.index).ok_or_else(|| Self::missing(vr))?;
        let changed = r.to_bits() != x.to_bits();
        *r = x;
        if changed && s.parameter {
            self.parameters_changed();
        }
        Ok(())
    }

    pub fn integer(&self, vr: u32) -> Result<i32, ValueError> {
        let s = self.slot_of(vr, VarType::Integer)?;
        self.integers.get(s.index).copied().ok_or_else(|| Self::missing(vr))
    }

    pub fn set_integer(&mut self, vr: u32, x: i32) -> Result<(), ValueError> {
        let s = self.slot_of(vr, VarType::Integer)?;
        let r = self.integers.get_mut(s.index).ok_or_else(|| Self::missing(vr))?;
        let changed = *r != x;
        *r = x;
        if changed && s.parameter {
            self.parameters_changed();
        }
        Ok(())
    }

    pub fn boolean(&self, vr: u32) -> Result<bool, ValueError> {
        let s = self.slot_of(vr, VarType::Boolean)?;
        self.booleans.get(s.index).copied().ok_or_else(|| Self::missing(vr))
    }

    pub fn set_boolean(&mut self, vr: u32, x: bool) -> Result<(), ValueError> {
        let s = self.slot_of(vr, VarType::Boolean)?;
        let r = self.booleans.get_mut(s.index).ok_or_else(|| Self::missing(vr))?;
        let changed = *r != x;
        *r = x;
        if changed && s.parameter {
            self.parameters_changed();
        }
        Ok(())
    }

    /// The value of any variable as f64 (Integer as its value, Boolean as 0/1).
    pub fn get_f64(&self, vr: u32) -> Result<f64, ValueError> {
        let s = self.index.slot(vr).ok_or(ValueError::UnknownVr(vr))?;
        let x = match s.ty {
            VarType::Real => self.reals.get(s.index).copied(),
            VarType::Integer => self.integers.get(s.index).map(|&i| f64::from(i)),
            VarType::Boolean => self.booleans.get(s.index).map(|&b| if b { 1.0 } else { 0.0 }),
        };
        x.ok_or_else(|| Self::missing(vr))
    }

    /// The table entry of the variable `vr`.
    pub fn var(&self, vr: u32) -> Result<&'static VarDef, ValueError> {
        self.index.slot(vr).map(|s| s.var).ok_or(ValueError::UnknownVr(vr))
    }

    /// The value of `vr` as a `T` (f64 for Real, i32 for Integer, bool for Boolean).
    pub fn read<T: Scalar>(&self, vr: u32) -> Result<T, ValueError> {
        T::get(self, vr)
    }

    /// The value of `vr` as a `T`, checked against the variable's table entry (finite, and
    /// its [`Rule`](lv_model_description::Rule)): the error names the variable and says what
    /// is allowed.
    pub fn read_checked<T: Scalar>(&self, vr: u32) -> Result<T, ModelError> {
        let s = self.slot_of(vr, T::TYPE)?;
        let x = T::at(self, s.index).ok_or_else(|| Self::missing(vr))?;
        ModelError::check(s.var, x.to_f64())?;
        Ok(x)
    }

    /// Stores `x` as the value of `vr`.
    pub fn write<T: Scalar>(&mut self, vr: u32, x: T) -> Result<(), ValueError> {
        T::set(self, vr, x)
    }

    /// Whether two value sets have the same shape (same table).
    pub(crate) fn same_shape(&self, reals: usize, integers: usize, booleans: usize) -> bool {
        self.reals.len() == reals && self.integers.len() == integers && self.booleans.len() == booleans
    }
}

/// A Rust type that stores an FMI 2.0 base type: f64 ↔ Real, i32 ↔ Integer, bool ↔ Boolean.
pub trait Scalar: Copy {
    const TYPE: VarType;
    fn get(values: &Values, vr: u32) -> Result<Self, ValueError>;
    fn set(values: &mut Values, vr: u32, x: Self) -> Result<(), ValueError>;
    /// The value at per-type index `i` (see [`Values::index_of`]).
    fn at(values: &Values, i: usize) -> Option<Self>;
    /// The value as f64 (Boolean as 0/1), as the table's start/min/max and rules see it.
    fn to_f64(self) -> f64;
}

impl Scalar for f64 {
    const TYPE: VarType = VarType::Real;
    fn get(values: &Values, vr: u32) -> Result<Self, ValueError> {
        values.real(vr)
    }
    fn set(values: &mut Values, vr: u32, x: Self) -> Result<(), ValueError> {
        values.set_real(vr, x)
    }
    fn at(values: &Values, i: usize) -> Option<Self> {
        values.reals.get(i).copied()
    }
    fn to_f64(self) -> f64 {
        self
    }
}

impl Scalar for i32 {
    const TYPE: VarType = VarType::Integer;
    fn get(values: &Values, vr: u32) -> Result<Self, ValueError> {
        values.integer(vr)
    }
    fn set(values: &mut Values, vr: u32, x: Self) -> Result<(), ValueError> {
        values.set_integer(vr, x)
    }
    fn at(values: &Values, i: usize) -> Option<Self> {
        values.integers.get(i).copied()
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Scalar for bool {
    const TYPE: VarType = VarType::Boolean;
    fn get(values: &Values, vr: u32) -> Result<Self, ValueError> {
        values.boolean(vr)
    }
    fn set(values: &mut Values, vr: u32, x: Self) -> Result<(), ValueError> {
        values.set_boolean(vr, x)
    }
    fn at(values: &Values, i: usize) -> Option<Self> {
        values.booleans.get(i).copied()
    }
    fn to_f64(self) -> f64 {
        if self {
            1.0
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lv_model_description::{Causality, VarDef};

    fn table(vrs: &[u32]) -> &'static ModelInfo {
        let vars: Vec<VarDef> = vrs
            .iter()
            .map(|&vr| VarDef {
                name: lv_model_description::leak_str(format!("x{vr}")),
                vr,
                causality: Causality::Input,
                start: Some(f64::from(vr)),
                ..VarDef::DEFAULT
            })
            .collect();
        Box::leak(Box::new(ModelInfo { variables: Box::leak(vars.into_boxed_slice()), ..ModelInfo::DEFAULT }))
    }

    /// The dense table (small vrs) and the binary search (a vr above DENSE_LIMIT) find the same
    /// slots, and neither finds a vr that is not in the table.
    #[test]
    fn both_lookups_find_exactly_the_table() {
        for vrs in [&[3, 0, 7, 20][..], &[3, 0, 7, DENSE_LIMIT + 1, u32::MAX - 1][..]] {
            let info = table(vrs);
            let idx = VarIndex::new(info);
            assert_eq!(idx.dense.is_empty(), vrs.iter().any(|&v| v > DENSE_LIMIT));
            let values = Values::start(info);
            for &vr in vrs {
                assert_eq!(idx.slot(vr).map(|s| s.vr), Some(vr));
                assert_eq!(values.read_checked::<f64>(vr).ok(), Some(f64::from(vr)));
            }
            for vr in [1, 2, 8, 19, 21, DENSE_LIMIT, u32::MAX] {
                assert!(idx.slot(vr).is_none(), "vr {vr} found in {vrs:?}");
                assert!(values.real(vr).is_err());
            }
        }
    }
}
