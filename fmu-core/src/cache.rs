//! [`ParamCache`]: what a model derives from its parameters, computed once per parameter
//! generation.

use crate::{ModelError, Values};
use std::cell::Cell;
use std::fmt;

/// A value a model derives from the parameters and calculated parameters alone (the checked
/// `Params`, a physics object built from them), kept per instance and valid for one
/// [`Values::parameter_generation`]: [`ParamCache::get`] returns the kept value while the
/// generation is the one it was built for, and builds it again otherwise — after
/// fmi2SetReal/Integer/Boolean of a parameter, a write of a (calculated) parameter by the model,
/// fmi2Reset, fmi2SetFMUstate, fmi2DeSerializeFMUstate. A failed build keeps nothing, so a
/// refused parameter is refused again, with the same error, at every call (as without a cache).
///
/// The build must read nothing but parameters and calculated parameters (no inputs, no time, no
/// model state). Interior mutability (a [`Cell`]) lets `&self` callbacks (derivatives,
/// Jacobian) use it; the cache is not part of the model's state: two caches always compare
/// equal, a clone copies the kept value (valid for the same generation).
pub struct ParamCache<T> {
    slot: Cell<Option<(u64, T)>>,
}

impl<T: Clone> ParamCache<T> {
    pub const fn new() -> Self {
        ParamCache { slot: Cell::new(None) }
    }

    /// The value for the current parameters of `values`: the kept one if it was built for
    /// their generation, else `build(values)` (kept when `Ok`).
    pub fn get(&self, values: &Values, build: impl FnOnce(&Values) -> Result<T, ModelError>) -> Result<T, ModelError> {
        let generation = values.parameter_generation();
        if let Some((g, kept)) = self.slot.take() {
            if g == generation {
                let out = kept.clone();
                self.slot.set(Some((g, kept)));
                return Ok(out);
            }
        }
        let fresh = build(values)?;
        self.slot.set(Some((generation, fresh.clone())));
        Ok(fresh)
    }

    /// Forgets the kept value.
    pub fn clear(&self) {
        self.slot.set(None);
    }

    /// The generation the kept value was built for, if any.
    pub fn generation(&self) -> Option<u64> {
        let kept = self.slot.take();
        let g = kept.as_ref().map(|(g, _)| *g);
        self.slot.set(kept);
        g
    }
}

impl<T: Clone> Default for ParamCache<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Clone> Clone for ParamCache<T> {
    fn clone(&self) -> Self {
        let kept = self.slot.take();
        let copy = kept.clone();
        self.slot.set(kept);
        ParamCache { slot: Cell::new(copy) }
    }
}

/// Always equal: the cache is not part of the model's state.
impl<T> PartialEq for ParamCache<T> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl<T> fmt::Debug for ParamCache<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ParamCache")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lv_model_description::{ModelInfo, VarDef};

    static VARS: [VarDef; 3] = [
        VarDef::input("u", 0, 0.0, ""),
        VarDef::tunable("k", 1, 2.0, "").check(|x| x > 0.0, "{name} > 0"),
        VarDef::output("y", 2, ""),
    ];
    static INFO: ModelInfo =
        ModelInfo { model_name: "cache", model_identifier: "cache", variables: &VARS, ..ModelInfo::DEFAULT };

    fn build(calls: &Cell<u32>) -> impl Fn(&Values) -> Result<f64, ModelError> + '_ {
        move |v| {
            calls.set(calls.get() + 1);
            let k = v.read_checked::<f64>(1)?;
            Ok(10.0 * k)
        }
    }

    /// Built once per generation: inputs and outputs do not invalidate, a changed parameter
    /// does, an unchanged write does not; a refused parameter is refused at every call and
    /// nothing is kept; a copy of the values keeps the generation until a parameter changes.
    #[test]
    fn rebuilt_exactly_when_a_parameter_changes() {
        let calls = Cell::new(0);
        let b = build(&calls);
        let mut v = Values::start(&INFO);
        let c = ParamCache::new();
        assert_eq!((c.get(&v, &b), c.get(&v, &b), calls.get()), (Ok(20.0), Ok(20.0), 1));
        v.set_real(0, 5.0).ok();
        v.set_real(2, 7.0).ok();
        v.set_real(1, 2.0).ok(); // the same value: same generation
        assert_eq!((c.get(&v, &b), calls.get()), (Ok(20.0), 1));
        v.set_real(1, 3.0).ok();
        assert_eq!((c.get(&v, &b), c.get(&v, &b), calls.get()), (Ok(30.0), Ok(30.0), 2));
        v.set_real(1, -1.0).ok();
        for n in [3, 4] {
            let e = c.get(&v, &b).map_err(|e| e.to_string());
            assert_eq!(e, Err("parameter `k` = -1 is not allowed: expected k > 0".to_string()));
            assert_eq!((calls.get(), c.generation()), (n, None));
        }
        v.set_real(1, 4.0).ok();
        let copy = v.clone();
        assert_eq!((c.get(&copy, &b), c.get(&v, &b), calls.get()), (Ok(40.0), Ok(40.0), 5));
        let mut other = v.clone();
        other.set_real(1, 5.0).ok();
        v.set_real(1, 6.0).ok();
        assert_ne!(other.parameter_generation(), v.parameter_generation());
        assert_eq!((c.get(&v, &b), c.clone().get(&v, &b), calls.get()), (Ok(60.0), Ok(60.0), 6));
        v.parameters_changed();
        assert_eq!((c.get(&v, &b), calls.get()), (Ok(60.0), 7));
    }
}
