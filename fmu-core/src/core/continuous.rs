//! The continuous-state API (Model Exchange) and the directional / adjoint derivatives of
//! [`Core`], shared by the FMI 2.0 and FMI 3.0 glue.

use super::{CallError, Core, Interface};
use crate::{Jacobian, Model};
use lv_model_description::Causality;
use std::mem::MaybeUninit;

/// Room for `n` numbers: on the stack for the usual sizes (the ME functions run at every
/// evaluation of a master's right-hand side), on the heap beyond.
pub struct StateBuf {
    stack: [f64; 16],
    heap: Vec<f64>,
    n: usize,
}

impl StateBuf {
    pub fn new(n: usize) -> Self {
        StateBuf { stack: [0.0; 16], heap: if n > 16 { vec![0.0; n] } else { Vec::new() }, n }
    }

    pub fn get(&mut self) -> &mut [f64] {
        let n = self.n;
        match self.stack.get_mut(..n) {
            Some(s) => s,
            None => &mut self.heap,
        }
    }
}

/// Writes the model's continuous states and their derivatives at `t` into the table's state and
/// derivative variables (so that fmi2GetReal sees them). Nothing for a model without states.
pub(super) fn write_continuous<M: Model>(
    model: &M,
    values: &mut crate::Values,
    t: f64,
) -> Result<(), crate::ModelError> {
    let n = values.var_index().states().len();
    if n == 0 {
        return Ok(());
    }
    let index = values.var_index_arc();
    let states = index.states();
    // On the stack for the usual sizes (this runs after every doStep).
    let (mut xa, mut da) = ([0.0; 16], [0.0; 16]);
    let (mut xv, mut dv) = (Vec::new(), Vec::new());
    let (x, dx): (&mut [f64], &mut [f64]) = match (xa.get_mut(..n), da.get_mut(..n)) {
        (Some(x), Some(dx)) => (x, dx),
        _ => {
            xv.resize(n, 0.0);
            dv.resize(n, 0.0);
            (&mut xv, &mut dv)
        }
    };
    model.continuous_states(x);
    model.derivatives(values, t, dx)?;
    for ((s, d), (xi, dxi)) in states.iter().zip(x.iter().zip(dx.iter())) {
        if !(xi.is_finite() && dxi.is_finite()) {
            return Err(format!(
                "state `{}` = {xi} or its derivative `{}` = {dxi} is not finite at t = {t}",
                s.var.name, d.var.name
            )
            .into());
        }
        values.set_real(s.vr, *xi)?;
        values.set_real(d.vr, *dxi)?;
    }
    Ok(())
}

fn write_all(out: &mut [MaybeUninit<f64>], v: &[f64]) {
    for (o, x) in out.iter_mut().zip(v) {
        o.write(*x);
    }
}

impl<M: Model> Core<M> {
    /// `n` (an importer's count of states or event indicators) against `expected`.
    pub fn check_count(&self, what: &str, n: usize, expected: usize) -> Result<(), String> {
        if n == expected {
            Ok(())
        } else {
            Err(format!(
                "{what} = {n}, but {} has {expected} (see the modelDescription.xml)",
                M::info().model_identifier
            ))
        }
    }

    /// Sets the continuous states (`xs.len()` checked by the caller): finite, validated on a
    /// copy of the model first, so that a refusal leaves the instance unchanged.
    pub fn set_continuous_states(&mut self, xs: &[f64]) -> Result<(), String> {
        if let Some((i, v)) = xs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let name = M::info().states().nth(i).map_or("?", |(s, _)| s.name);
            return Err(format!("x[{i}] (state `{name}`) = {v} is not finite"));
        }
        let mut model = self.model.clone();
        model.set_continuous_states(xs).map_err(|e| e.to_string())?;
        self.model = model;
        self.dirty = true;
        Ok(())
    }

    /// A copy of the model and values initialized at the start time: what the initial
    /// unknowns are in initialization mode, where the instance itself is not initialized yet.
    fn initialized_copy(&self) -> Result<(M, crate::Values), crate::ModelError> {
        let mut model = self.model.clone();
        let mut values = self.values.clone();
        model.initialize(&mut values, self.start_time, self.stop_time)?;
        Ok((model, values))
    }

    /// The state derivatives at the current time into `out` (n_states long); `initializing`:
    /// on an initialized copy ([`Core::initialized_copy`]). A model error or a non-finite
    /// derivative is [`CallError::Failed`].
    pub fn derivatives(&self, initializing: bool, out: &mut [MaybeUninit<f64>]) -> Result<(), CallError> {
        let mut buf = StateBuf::new(self.n_states());
        let dx = buf.get();
        let t = self.time;
        let r = if initializing {
            self.initialized_copy().and_then(|(model, values)| model.derivatives(&values, t, dx))
        } else {
            self.model.derivatives(&self.values, t, dx)
        };
        if let Err(e) = r {
            return Err(CallError::Failed(format!("at t = {t}: {e}")));
        }
        if let Some((i, v)) = dx.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let name = M::info().states().nth(i).map_or("?", |(_, d)| d.name);
            return Err(CallError::Failed(format!("`{name}` = {v} is not finite at t = {t}")));
        }
        write_all(out, dx);
        Ok(())
    }

    /// The event indicators at the current time into `out`; `initializing`: on an initialized
    /// copy (in initialization mode the model is not initialized yet).
    pub fn event_indicators(&self, initializing: bool, out: &mut [MaybeUninit<f64>]) -> Result<(), String> {
        let n = M::info().event_indicators as usize;
        if n == 0 {
            return Ok(());
        }
        let mut z = vec![0.0; n];
        let t = self.time;
        let r = if initializing {
            self.initialized_copy().and_then(|(model, values)| model.event_indicators(&values, t, &mut z))
        } else {
            self.model.event_indicators(&self.values, t, &mut z)
        };
        r.map_err(|e| format!("at t = {t}: {e}"))?;
        write_all(out, &z);
        Ok(())
    }

    /// The continuous states into `out` (after [`Core::refresh`]): in initialization mode the
    /// initial values of the state variables, else the model's states.
    pub fn continuous_states(&self, initializing: bool, out: &mut [MaybeUninit<f64>]) {
        let mut buf = StateBuf::new(self.n_states());
        let xs = buf.get();
        if initializing {
            for ((s, _), o) in M::info().states().zip(xs.iter_mut()) {
                *o = self.values.real(s.vr).unwrap_or(f64::NAN);
            }
        } else {
            self.model.continuous_states(xs);
        }
        write_all(out, xs);
    }

    /// The nominal values of the continuous states (the table's, 1 where none).
    pub fn nominals(&self, out: &mut [MaybeUninit<f64>]) {
        for ((s, _), o) in M::info().states().zip(out.iter_mut()) {
            o.write(s.nominal.unwrap_or(1.0));
        }
    }

    /// The model's Jacobian at the current time after checking the value references:
    /// `unknowns` outputs and (Model Exchange) state derivatives, `knowns` inputs and (Model
    /// Exchange) continuous states; `names` are the arrays' names in the caller's API.
    /// `seed` (named `names.2`) must be finite.
    pub fn jacobian_for(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        names: (&str, &str, &str),
    ) -> Result<Jacobian, String> {
        let info = M::info();
        if !info.provides_directional_derivative {
            return Err("not supported by this FMU (providesDirectionalDerivative=\"false\")".to_string());
        }
        let me = self.interface == Interface::ModelExchange;
        for &k in knowns {
            match info.var(k) {
                None => return Err(format!("unknown value reference {k} in {}", names.1)),
                Some(v) if v.causality == Causality::Input || (me && info.is_state(k)) => {}
                Some(v) => {
                    return Err(format!(
                        "\"{}\" (vr {k}) cannot be a known: expected {}",
                        v.name,
                        if me { "an input or a continuous state" } else { "an input" }
                    ))
                }
            }
        }
        for &u in unknowns {
            match info.var(u) {
                None => return Err(format!("unknown value reference {u} in {}", names.0)),
                Some(v) if v.causality == Causality::Output || (me && v.derivative.is_some()) => {}
                Some(v) => {
                    return Err(format!(
                        "\"{}\" (vr {u}) cannot be an unknown: expected {}",
                        v.name,
                        if me { "an output or a state derivative" } else { "an output" }
                    ))
                }
            }
        }
        if let Some((i, x)) = seed.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!("{}[{i}] = {x} is not finite", names.2));
        }
        let t = self.time;
        match self.model.jacobian(&self.values, t) {
            Ok(Some(j)) => Ok(j),
            Ok(None) => Err("the model provides no Jacobian".to_string()),
            Err(e) => Err(format!("at t = {t}: {e}")),
        }
    }

    /// ∂u/∂k from `jac`, or the message of a missing entry.
    fn partial(jac: &Jacobian, u: u32, k: u32) -> Result<f64, String> {
        jac.get(u, k).ok_or_else(|| {
            let name = |vr: u32| M::info().var(vr).map_or("?", |v| v.name);
            format!("internal: the Jacobian has no entry for ∂{}/∂{}", name(u), name(k))
        })
    }

    /// Directional derivative `out = J(unknowns, knowns) · seed` (`seed` over the knowns,
    /// `out` over the unknowns); `names`: the API's names of (unknowns, knowns, seed).
    pub fn directional(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [MaybeUninit<f64>],
        names: (&str, &str, &str),
    ) -> Result<(), String> {
        let jac = self.jacobian_for(unknowns, knowns, seed, names)?;
        Self::contract(
            unknowns,
            knowns,
            seed,
            out,
            |u, k| Self::partial(&jac, u, k),
            |u, sum| {
                let name = M::info().var(u).map_or("?", |v| v.name);
                format!("∂{name}/∂(known) · {} = {sum} is not finite", names.2)
            },
        )
    }

    /// Adjoint derivative `out = seedᵀ · J(unknowns, knowns)` (`seed` over the unknowns, `out`
    /// over the knowns): the transpose of [`Core::directional`]'s product.
    pub fn adjoint(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [MaybeUninit<f64>],
        names: (&str, &str, &str),
    ) -> Result<(), String> {
        let jac = self.jacobian_for(unknowns, knowns, seed, names)?;
        Self::contract(
            knowns,
            unknowns,
            seed,
            out,
            |k, u| Self::partial(&jac, u, k),
            |k, sum| {
                let name = M::info().var(k).map_or("?", |v| v.name);
                format!("{}ᵀ · ∂(unknown)/∂{name} = {sum} is not finite", names.2)
            },
        )
    }

    /// `out[i] = Σ_j entry(rows[i], cols[j])·seed[j]`, each sum refused with `not_finite(row, sum)`
    /// unless finite: the product of [`Core::directional`] (rows the unknowns) and of
    /// [`Core::adjoint`] (rows the knowns, the Jacobian transposed).
    fn contract(
        rows: &[u32],
        cols: &[u32],
        seed: &[f64],
        out: &mut [MaybeUninit<f64>],
        entry: impl Fn(u32, u32) -> Result<f64, String>,
        not_finite: impl Fn(u32, f64) -> String,
    ) -> Result<(), String> {
        for (&r, o) in rows.iter().zip(out.iter_mut()) {
            let mut sum = 0.0;
            for (&c, &d) in cols.iter().zip(seed) {
                sum += entry(r, c)? * d;
            }
            if !sum.is_finite() {
                return Err(not_finite(r, sum));
            }
            o.write(sum);
        }
        Ok(())
    }
}
