//! FMU state snapshots (`fmi2FMUstate`) and their serialized byte format.
//!
//! Format, version 2 (all numbers little-endian; version 1, without the Model Exchange flag,
//! is still read):
//!
//! | bytes | content |
//! |---|---|
//! | 5 | magic `LVFMU` |
//! | 2 | format version (u16) = 1 |
//! | 2 | token length n (u16, ≤ 64) |
//! | n | the FMU's instantiation token (a state of another FMU is refused) |
//! | 1 | machine state (9 eventMode, 10 continuousTimeMode: version 2 only) |
//! | 1 | flags: bit 0 stop time defined, bit 1 tolerance defined, bit 2 initial values stale, bit 3 a Model Exchange instance, bit 4 written by the FMI 3.0 interface (`lv-fmi3`; its own state numbering) (bits 3, 4: version 2 only) |
//! | 5 × 8 | time, start time, stop time, tolerance, last successful time (f64) |
//! | 4 × 4 | counts: reals, integers, booleans, model-state values (u32) |
//! | … | reals (f64), integers (i32), booleans (u8 0/1), model state (f64) |
//! | 8 | FNV-1a 64 checksum of everything before it |
//!
//! Decoding checks the checksum, magic, version, token, counts against the table (and the
//! model-state count against the bytes actually present) *before* allocating anything, so a
//! corrupt length field cannot cause a huge allocation. It also refuses non-finite times and
//! Real values, and `fmi2DeSerializeFMUstate` has the model check the model state (on a copy),
//! so that a blob it accepts is one `fmi2SetFMUstate` accepts: a mutated blob whose checksum
//! was recomputed and that passes every check is a valid state of the FMU (another time, input
//! or plant state) and is usable (`fmu-tests/tests/fmu_suites/state_blob_fuzz.rs`).

use crate::core::{Core, FmiVersion, Interface};
use crate::Model;
use lv_model_description::Fnv1a;

mod memory;
pub use memory::{free_snapshot, snapshot_ref, store_snapshot, NotOurState};

pub const STATE_MAGIC: u64 = 0x4c56_464d_5553_5441; // "LVFMUSTA"
pub const FORMAT_MAGIC: &[u8; 5] = b"LVFMU";
pub const FORMAT_VERSION: u16 = 2;
/// The oldest format version still read.
pub const OLDEST_FORMAT_VERSION: u16 = 1;
const MAX_TOKEN_LEN: usize = 64;
/// Upper bound for any count field (far above any real table).
const MAX_COUNT: usize = 1 << 24;

/// Why `GenericSnapshot::restore` (fmi2SetFMUstate) refused a state. The variants say what happened to the instance:
/// see [`RestoreError::left_instance_unchanged`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RestoreError {
    /// The state was taken from another FMU (another token). Nothing was changed.
    #[error("the FMU state belongs to another FMU (token {state_token}, this FMU is {fmu_token})")]
    ForeignFmu { state_token: String, fmu_token: String },
    /// The state holds another number of Real/Integer/Boolean values than this FMU's table.
    /// Nothing was changed.
    #[error("the FMU state does not match this FMU's variables")]
    ShapeMismatch,
    /// The state was taken from an instance of the other interface. Nothing was changed.
    #[error("the FMU state was taken from a {} instance; this instance is {}", .state.name(), .instance.name())]
    OtherInterface { state: Interface, instance: Interface },
    /// The model's `set_state` refused the model state (its message). The model may be partly
    /// changed: the caller puts the instance into state error.
    #[error("the model refused the state: {0}")]
    ModelRefused(String),
}

impl RestoreError {
    /// Whether the instance is exactly as before the call (a refused argument, fmi2Error
    /// without a state change) rather than possibly half-restored (state error).
    pub fn left_instance_unchanged(&self) -> bool {
        match self {
            RestoreError::ForeignFmu { .. } | RestoreError::ShapeMismatch | RestoreError::OtherInterface { .. } => true,
            RestoreError::ModelRefused(_) => false,
        }
    }
}

/// Why [`GenericSnapshot::serialize`] failed (only for tables far larger than any real one).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SerializeError {
    #[error("token too long")]
    TokenTooLong,
    #[error("too many {what} ({count}) to serialize")]
    TooMany { what: &'static str, count: usize },
}

/// Why [`GenericSnapshot::deserialize`] refused bytes. Every variant means "not a usable state of this
/// FMU"; the message names the field that is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeserializeError {
    #[error("{len} bytes is too short for a serialized FMU state (at least {min})")]
    TooShort { len: usize, min: usize },
    #[error("checksum mismatch: the serialized FMU state is corrupted or truncated")]
    Checksum,
    #[error("not a serialized FMU state of an lvfmu FMU (bad magic bytes)")]
    BadMagic,
    #[error(
        "unsupported serialized FMU state format version {0} (this FMU reads {OLDEST_FORMAT_VERSION} to {FORMAT_VERSION})"
    )]
    UnsupportedVersion(u16),
    #[error("token length {0} out of range")]
    TokenLength(usize),
    #[error("the serialized FMU state belongs to another FMU (token {state_token}, this FMU is {fmu_token})")]
    ForeignFmu { state_token: String, fmu_token: String },
    #[error("invalid machine state {0}")]
    InvalidMachineState(u8),
    /// The state (its name) cannot be restored (fatal, stepInProgress, a state of the other
    /// interface).
    #[error("a state saved in state {0} cannot be restored")]
    NotRestorable(&'static str),
    /// The bytes were written by the other FMI version's interface of an lvfmu FMU.
    #[error("the serialized FMU state was written by the {} interface of this FMU; this is its {} interface", .written.name(), .reader.name())]
    OtherFmiVersion { written: FmiVersion, reader: FmiVersion },
    #[error("invalid flags {0:#x}")]
    InvalidFlags(u8),
    /// A time field (`what`) that must be finite is not.
    #[error("invalid {what} {value} in the serialized FMU state")]
    NonFiniteTime { what: &'static str, value: f64 },
    /// (reals, integers, booleans) in the bytes vs in this FMU's table.
    #[error(
        "the serialized FMU state has {} reals, {} integers, {} booleans; this FMU has {}, {}, {}",
        .found.0, .found.1, .found.2, .expected.0, .expected.1, .expected.2
    )]
    ShapeMismatch { found: (usize, usize, usize), expected: (usize, usize, usize) },
    #[error("length fields overflow")]
    LengthFieldsOverflow,
    #[error("length fields announce {announced} payload bytes but {present} are present")]
    PayloadLength { announced: usize, present: usize },
    #[error("non-finite Real value {0} in the serialized FMU state")]
    NonFiniteReal(f64),
    #[error("invalid boolean byte {0}")]
    InvalidBoolean(u8),
    #[error("count {0} out of range")]
    CountOutOfRange(usize),
    #[error("unexpected end of the serialized FMU state")]
    UnexpectedEnd,
    #[error("length overflow")]
    LengthOverflow,
    /// Cannot happen (a slice of checked length did not convert to an array).
    #[error("internal: {0}")]
    Internal(&'static str),
}

/// The machine state of an FMI version, as stored in an FMU state: FMI 2.0's
/// [`MachineState`], or FMI 3.0's (in `lv-fmi3`).
pub trait SnapshotState: Copy + PartialEq + std::fmt::Debug + 'static {
    /// The API whose states these are (the format's bit 4).
    const VERSION: FmiVersion;
    /// The first field of a [`GenericSnapshot`] of these states in memory.
    const MAGIC: u64;
    fn to_u8(self) -> u8;
    fn from_u8(x: u8) -> Option<Self>;
    fn name(self) -> &'static str;
    /// Whether an instance of `interface` may be put into this state by SetFMUState.
    fn restorable(self, interface: Interface) -> bool;
}

/// The data of one FMU state (of the FMI version whose machine states are `S`). Boxed behind
/// an `fmi2FMUstate` / `fmi3FMUState`.
#[repr(C)]
#[derive(Debug, Clone, PartialEq)]
pub struct GenericSnapshot<S: SnapshotState> {
    /// [`SnapshotState::MAGIC`]: tells a state of this FMU version from other memory.
    pub magic: u64,
    pub token: String,
    pub state: S,
    pub interface: Interface,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub last_successful_time: f64,
    pub dirty: bool,
    pub reals: Vec<f64>,
    pub integers: Vec<i32>,
    pub booleans: Vec<bool>,
    pub model_state: Vec<f64>,
}

impl<S: SnapshotState> GenericSnapshot<S> {
    /// The FMU state of an instance in machine state `state`.
    pub fn capture<M: Model>(core: &Core<M>, state: S) -> Self {
        GenericSnapshot {
            magic: S::MAGIC,
            token: core.token.clone(),
            state,
            interface: core.interface,
            time: core.time,
            start_time: core.start_time,
            stop_time: core.stop_time,
            tolerance: core.tolerance,
            last_successful_time: core.last_successful_time,
            dirty: core.dirty,
            reals: core.values.reals.clone(),
            integers: core.values.integers.clone(),
            booleans: core.values.booleans.clone(),
            model_state: core.model.state(),
        }
    }

    pub(crate) fn is_valid(&self) -> bool {
        self.magic == S::MAGIC
    }

    /// Restores `core` from the snapshot and returns the machine state to enter. On `Err`
    /// nothing was changed unless the model's `set_state` failed
    /// ([`RestoreError::ModelRefused`]: then the caller puts the instance into the error state).
    pub fn restore<M: Model>(&self, core: &mut Core<M>) -> Result<S, RestoreError> {
        if self.token != core.token {
            return Err(RestoreError::ForeignFmu { state_token: self.token.clone(), fmu_token: core.token.clone() });
        }
        if !core.values.same_shape(self.reals.len(), self.integers.len(), self.booleans.len()) {
            return Err(RestoreError::ShapeMismatch);
        }
        if self.interface != core.interface {
            return Err(RestoreError::OtherInterface { state: self.interface, instance: core.interface });
        }
        core.model.set_state(&self.model_state).map_err(|e| RestoreError::ModelRefused(e.to_string()))?;
        core.values.reals.clone_from(&self.reals);
        core.values.integers.clone_from(&self.integers);
        core.values.booleans.clone_from(&self.booleans);
        // A new parameter generation: the model's parameter caches are rebuilt from these values.
        core.values.parameters_changed();
        core.time = self.time;
        core.start_time = self.start_time;
        core.stop_time = self.stop_time;
        core.tolerance = self.tolerance;
        core.last_successful_time = self.last_successful_time;
        core.dirty = self.dirty;
        Ok(self.state)
    }

    fn header_len(&self) -> usize {
        5 + 2 + 2 + self.token.len() + 1 + 1 + 5 * 8 + 4 * 4
    }

    /// Exact length of [`GenericSnapshot::serialize`]'s output.
    pub fn serialized_len(&self) -> usize {
        self.header_len()
            + 8 * self.reals.len()
            + 4 * self.integers.len()
            + self.booleans.len()
            + 8 * self.model_state.len()
            + 8
    }

    pub fn serialize(&self) -> Result<Vec<u8>, SerializeError> {
        let token = self.token.as_bytes();
        if token.len() > MAX_TOKEN_LEN {
            return Err(SerializeError::TokenTooLong);
        }
        let count = |n: usize, what: &'static str| -> Result<[u8; 4], SerializeError> {
            let too_many = SerializeError::TooMany { what, count: n };
            if n > MAX_COUNT {
                return Err(too_many);
            }
            u32::try_from(n).map(u32::to_le_bytes).map_err(|_| too_many)
        };
        let mut b = Vec::with_capacity(self.serialized_len());
        b.extend_from_slice(FORMAT_MAGIC);
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        b.extend_from_slice(&(token.len() as u16).to_le_bytes());
        b.extend_from_slice(token);
        b.push(self.state.to_u8());
        let flags = u8::from(self.stop_time.is_some())
            | (u8::from(self.tolerance.is_some()) << 1)
            | (u8::from(self.dirty) << 2)
            | (u8::from(self.interface == Interface::ModelExchange) << 3)
            | (u8::from(S::VERSION == FmiVersion::Fmi3) << 4);
        b.push(flags);
        for x in [
            self.time,
            self.start_time,
            self.stop_time.unwrap_or(0.0),
            self.tolerance.unwrap_or(0.0),
            self.last_successful_time,
        ] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend_from_slice(&count(self.reals.len(), "reals")?);
        b.extend_from_slice(&count(self.integers.len(), "integers")?);
        b.extend_from_slice(&count(self.booleans.len(), "booleans")?);
        b.extend_from_slice(&count(self.model_state.len(), "model state values")?);
        for x in &self.reals {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for x in &self.integers {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for x in &self.booleans {
            b.push(u8::from(*x));
        }
        for x in &self.model_state {
            b.extend_from_slice(&x.to_le_bytes());
        }
        let mut h = Fnv1a::new();
        h.write(&b);
        b.extend_from_slice(&h.finish().to_le_bytes());
        Ok(b)
    }

    /// Decodes and validates bytes from [`GenericSnapshot::serialize`] for an FMU with `token` and
    /// `(reals, integers, booleans)` variables.
    pub fn deserialize(bytes: &[u8], token: &str, shape: (usize, usize, usize)) -> Result<Self, DeserializeError> {
        type E = DeserializeError;
        let min = 5 + 2 + 2 + 1 + 1 + 5 * 8 + 4 * 4 + 8;
        if bytes.len() < min {
            return Err(E::TooShort { len: bytes.len(), min });
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let mut h = Fnv1a::new();
        h.write(body);
        let stored = u64::from_le_bytes(sum.try_into().map_err(|_| E::Internal("checksum slice"))?);
        if h.finish() != stored {
            return Err(E::Checksum);
        }
        let mut r = Reader { b: body, pos: 0 };
        if r.take(5)? != FORMAT_MAGIC {
            return Err(E::BadMagic);
        }
        let version = r.u16()?;
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(E::UnsupportedVersion(version));
        }
        let tlen = usize::from(r.u16()?);
        if tlen > MAX_TOKEN_LEN {
            return Err(E::TokenLength(tlen));
        }
        let t = r.take(tlen)?;
        if t != token.as_bytes() {
            return Err(E::ForeignFmu {
                state_token: String::from_utf8_lossy(t).into_owned(),
                fmu_token: token.to_string(),
            });
        }
        let st = r.u8()?;
        let flags = r.u8()?;
        let known_flags = if version >= 2 { 0b1_1111 } else { 0b111 };
        if flags & !known_flags != 0 {
            return Err(E::InvalidFlags(flags));
        }
        // The machine state's numbering is the writer's FMI version's: check that first.
        let written = if flags & 16 != 0 { FmiVersion::Fmi3 } else { FmiVersion::Fmi2 };
        if written != S::VERSION {
            return Err(E::OtherFmiVersion { written, reader: S::VERSION });
        }
        let state = S::from_u8(st).ok_or(E::InvalidMachineState(st))?;
        let interface = if flags & 8 != 0 { Interface::ModelExchange } else { Interface::CoSimulation };
        if !state.restorable(interface) {
            return Err(E::NotRestorable(state.name()));
        }
        let time = r.f64()?;
        let start_time = r.f64()?;
        let stop = r.f64()?;
        let tol = r.f64()?;
        let last_successful_time = r.f64()?;
        // Every time a real instance holds is finite (fmi2SetupExperiment and fmi2DoStep refuse
        // the others); a non-finite one would defeat doStep's time check.
        for (what, x, used) in [
            ("time", time, true),
            ("start time", start_time, true),
            ("stop time", stop, flags & 1 != 0),
            ("tolerance", tol, flags & 2 != 0),
            ("last successful time", last_successful_time, true),
        ] {
            if used && !x.is_finite() {
                return Err(E::NonFiniteTime { what, value: x });
            }
        }
        let nr = r.count()?;
        let ni = r.count()?;
        let nb = r.count()?;
        let ns = r.count()?;
        if (nr, ni, nb) != shape {
            return Err(E::ShapeMismatch { found: (nr, ni, nb), expected: shape });
        }
        // Exact remaining length, checked before any allocation.
        let need = nr
            .checked_mul(8)
            .and_then(|a| a.checked_add(ni.checked_mul(4)?))
            .and_then(|a| a.checked_add(nb))
            .and_then(|a| a.checked_add(ns.checked_mul(8)?))
            .ok_or(E::LengthFieldsOverflow)?;
        if need != r.remaining() {
            return Err(E::PayloadLength { announced: need, present: r.remaining() });
        }
        let mut reals = Vec::with_capacity(nr);
        for _ in 0..nr {
            // Setters refuse non-finite values and the models never write one.
            let x = r.f64()?;
            if !x.is_finite() {
                return Err(E::NonFiniteReal(x));
            }
            reals.push(x);
        }
        let mut integers = Vec::with_capacity(ni);
        for _ in 0..ni {
            integers.push(r.i32()?);
        }
        let mut booleans = Vec::with_capacity(nb);
        for _ in 0..nb {
            booleans.push(match r.u8()? {
                0 => false,
                1 => true,
                x => return Err(E::InvalidBoolean(x)),
            });
        }
        let mut model_state = Vec::with_capacity(ns);
        for _ in 0..ns {
            model_state.push(r.f64()?);
        }
        Ok(GenericSnapshot {
            magic: S::MAGIC,
            token: token.to_string(),
            state,
            interface,
            time,
            start_time,
            stop_time: (flags & 1 != 0).then_some(stop),
            tolerance: (flags & 2 != 0).then_some(tol),
            last_successful_time,
            dirty: flags & 4 != 0,
            reals,
            integers,
            booleans,
            model_state,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DeserializeError> {
        let end = self.pos.checked_add(n).ok_or(DeserializeError::LengthOverflow)?;
        let s = self.b.get(self.pos..end).ok_or(DeserializeError::UnexpectedEnd)?;
        self.pos = end;
        Ok(s)
    }
    fn remaining(&self) -> usize {
        self.b.len().saturating_sub(self.pos)
    }
    fn arr<const N: usize>(&mut self) -> Result<[u8; N], DeserializeError> {
        self.take(N)?.try_into().map_err(|_| DeserializeError::Internal("slice length"))
    }
    fn u8(&mut self) -> Result<u8, DeserializeError> {
        let [b] = self.arr::<1>()?;
        Ok(b)
    }
    fn u16(&mut self) -> Result<u16, DeserializeError> {
        Ok(u16::from_le_bytes(self.arr()?))
    }
    fn i32(&mut self) -> Result<i32, DeserializeError> {
        Ok(i32::from_le_bytes(self.arr()?))
    }
    fn f64(&mut self) -> Result<f64, DeserializeError> {
        Ok(f64::from_le_bytes(self.arr()?))
    }
    fn count(&mut self) -> Result<usize, DeserializeError> {
        let n = u32::from_le_bytes(self.arr()?) as usize;
        if n > MAX_COUNT {
            return Err(DeserializeError::CountOutOfRange(n));
        }
        Ok(n)
    }
}
