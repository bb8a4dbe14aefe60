//! The instantiation token (`guid`): a hash of the whole table.

use crate::{Initial, ModelInfo};

/// 64-bit FNV-1a.
#[derive(Clone, Copy)]
pub struct Fnv1a(pub u64);

impl Fnv1a {
    pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    pub fn new() -> Self {
        Fnv1a(Self::OFFSET_BASIS)
    }

    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    pub fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// Canonical byte encoding of the table: every field, length-prefixed, in a fixed order.
fn canonical_bytes(info: &ModelInfo) -> Vec<u8> {
    struct Enc(Vec<u8>);
    impl Enc {
        fn str(&mut self, s: &str) {
            self.0.extend_from_slice(&(s.len() as u64).to_le_bytes());
            self.0.extend_from_slice(s.as_bytes());
        }
        fn ostr(&mut self, s: Option<&str>) {
            match s {
                None => self.0.push(0),
                Some(s) => {
                    self.0.push(1);
                    self.str(s);
                }
            }
        }
        fn f(&mut self, x: f64) {
            self.0.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        fn of(&mut self, x: Option<f64>) {
            match x {
                None => self.0.push(0),
                Some(x) => {
                    self.0.push(1);
                    self.f(x);
                }
            }
        }
        fn u(&mut self, x: u64) {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        fn i(&mut self, x: i32) {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        fn b(&mut self, x: bool) {
            self.0.push(u8::from(x));
        }
    }
    let mut e = Enc(Vec::with_capacity(1024));
    e.str("lvfmu-model-description-v1");
    e.str(info.model_name);
    e.str(info.model_identifier);
    e.str(info.description);
    e.str(info.author);
    e.str(info.version);
    e.u(info.variables.len() as u64);
    for v in info.variables {
        e.str(v.name);
        e.u(u64::from(v.vr));
        e.str(v.ty.as_str());
        e.str(v.causality.as_str());
        e.str(v.variability.as_str());
        e.ostr(v.initial.map(Initial::as_str));
        e.of(v.start);
        e.of(v.min);
        e.of(v.max);
        e.ostr(v.unit);
        e.ostr(v.display_unit);
        e.str(v.description);
        e.of(v.derivative.map(f64::from));
        e.of(v.nominal);
    }
    e.u(info.outputs_depend_on.len() as u64);
    for (o, deps) in info.outputs_depend_on {
        e.u(u64::from(*o));
        e.u(deps.len() as u64);
        for d in *deps {
            e.u(u64::from(*d));
        }
    }
    match &info.default_experiment {
        None => e.b(false),
        Some(d) => {
            e.b(true);
            e.of(d.start_time);
            e.of(d.stop_time);
            e.of(d.tolerance);
            e.of(d.step_size);
        }
    }
    e.b(info.can_handle_variable_step);
    e.b(info.can_get_and_set_fmu_state);
    e.b(info.can_serialize);
    e.b(info.model_exchange);
    e.u(info.derivatives_depend_on.len() as u64);
    for (o, deps) in info.derivatives_depend_on {
        e.u(u64::from(*o));
        e.u(deps.len() as u64);
        for d in *deps {
            e.u(u64::from(*d));
        }
    }
    e.u(u64::from(info.event_indicators));
    e.b(info.provides_directional_derivative);
    e.u(info.units.len() as u64);
    for u in info.units {
        e.str(u.name);
        for x in [u.base.kg, u.base.m, u.base.s, u.base.a, u.base.k, u.base.mol, u.base.cd, u.base.rad] {
            e.i(x);
        }
        e.f(u.factor);
        e.f(u.offset);
        e.u(u.display_units.len() as u64);
        for d in u.display_units {
            e.str(d.name);
            e.f(d.factor);
            e.f(d.offset);
        }
    }
    e.u(info.log_categories.len() as u64);
    for c in info.log_categories {
        e.str(c.name);
        e.str(c.description);
    }
    e.0
}

/// The instantiation token (`guid`): `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from two
/// independent 64-bit FNV-1a hashes of the canonical encoding of the whole table. Any change
/// of the table (a name, a range, a description, a unit...) changes it.
pub fn token(info: &ModelInfo) -> String {
    let bytes = canonical_bytes(info);
    let mut h1 = Fnv1a::new();
    h1.write(&bytes);
    // Second hash: another basis (the FNV-1a hash of a salt) and the bytes in reverse order.
    let mut h2 = Fnv1a::new();
    h2.write(b"lvfmu token, second half");
    for b in bytes.iter().rev() {
        h2.write(&[*b]);
    }
    let a = h1.finish();
    let b = h2.finish();
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
