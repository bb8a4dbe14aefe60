//! The getter and setter bodies both versions share, over the table's three scalar types
//! ([`Scalar`]): refresh, then [`Core::get`](crate::Core::get); the setter rule of the state,
//! then [`Core::set`](crate::Core::set); the refusal of a type no variable has. Each takes the C
//! function's name `f` and slices the ABI crate made of the importer's arrays (its NULL checks,
//! FMI 3.0's nValues / arrays); `conv` is the conversion the version's C type forces.

use super::{AbiState, FmiAbi, Instance};
use crate::core::Raw;
use crate::fmu_state::SnapshotState;
use crate::settable::settable;
use crate::{Model, Values};
use lv_model_description::VarType;
use std::mem::MaybeUninit;

/// A scalar type of the variable tables: Real (`f64`), Integer (`i32`), Boolean (`bool`).
pub trait Scalar: Copy {
    /// The table's type of these values.
    const TYPE: VarType;
    /// The value slots of this type.
    fn slots(values: &Values) -> &[Self];
    /// The value as a setter hands it to [`Core::set`](crate::Core::set).
    fn raw(self) -> Raw;
}

/// `scalar!(type, table type, slots, Raw variant)`: the [`Scalar`] impl of one table type.
macro_rules! scalar {
    ($($t:ty => $ty:ident, $slots:ident, $raw:ident;)*) => {$(
        impl Scalar for $t {
            const TYPE: VarType = VarType::$ty;
            fn slots(values: &Values) -> &[Self] {
                &values.$slots
            }
            fn raw(self) -> Raw {
                Raw::$raw(self)
            }
        }
    )*};
}

scalar! {
    f64 => Real, reals, R;
    i32 => Integer, integers, I;
    bool => Boolean, booleans, B;
}

/// A getter: refresh (outputs after inputs were set, initial unknowns), the time, then the
/// values of `vrs` (all of type `T`) written to `out` through `conv`.
pub fn get<A: FmiAbi, M: Model, T: Scalar, C>(
    inst: &mut Instance<A, M>,
    f: &str,
    vrs: &[u32],
    out: &mut [MaybeUninit<C>],
    conv: impl Fn(T) -> C,
) -> A::Status {
    if let Err(s) = inst.refresh(f) {
        return s;
    }
    inst.core.sync_time();
    let write = |i: usize, v: &Values, k: usize| match (out.get_mut(i), T::slots(v).get(k)) {
        (Some(o), Some(x)) => {
            o.write(conv(*x));
            true
        }
        _ => false,
    };
    match inst.core.get(vrs, T::TYPE, write) {
        Ok(()) => A::OK,
        Err(e) => inst.error(&format!("{f}: {e}")),
    }
}

/// A setter: `vals` (read through `conv`) to the variables `vrs` (all of type `T`), each
/// settable in the instance's state; on any error nothing is stored and the state is unchanged.
pub fn set<A: FmiAbi, M: Model, T: Scalar, C: Copy>(
    inst: &mut Instance<A, M>,
    f: &str,
    vrs: &[u32],
    vals: &[C],
    conv: impl Fn(C) -> T,
) -> A::Status {
    let state = inst.state;
    let settable = |v| settable(v, state.name(), state.set_phase()).map_err(|e| e.to_string());
    match inst.core.set(vrs, T::TYPE, settable, |i| vals.get(i).map(|x| conv(*x).raw())) {
        Ok(()) => A::OK,
        Err(e) => inst.error(&format!("{f}: {e}")),
    }
}

/// The get / set of a type no variable has (`type_name` as the version spells it): OK when
/// `vrs` is empty, else "unknown value reference" or the first vr's real type.
pub fn no_such_type<A: FmiAbi, M: Model>(inst: &Instance<A, M>, f: &str, vrs: &[u32], type_name: &str) -> A::Status {
    match inst.core.no_variable_of_type(vrs, type_name) {
        Ok(()) => A::OK,
        Err(e) => inst.error(&format!("{f}: {e}")),
    }
}
