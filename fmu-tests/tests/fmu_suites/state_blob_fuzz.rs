//! State-blob fuzzing of `fmi2DeSerializeFMUstate` (issue 5, item 3), deterministic, over the
//! registered FMUs (through lv-fmi2's generic glue, as the exported symbols do).
//!
//! Default: 100 000 blobs (shared equally by the FMUs: 25 000 each for four, seed 1) plus every
//! truncation of every seed blob;
//! about 1 s in release. **Long-run mode** (the "fuzz target" of the issue): set
//! `LVFMU_FUZZ_BLOBS=N` (and optionally `LVFMU_FUZZ_SEED=S`), e.g.
//!
//! ```sh
//! LVFMU_FUZZ_BLOBS=1000000 cargo test --release -p lv-fmu-tests --test fmu_suites -- --nocapture state_blob_fuzz::
//! ```
//!
//! Why not cargo-fuzz: it needs a nightly toolchain (`-Z sanitizer`, libFuzzer linkage) and only
//! stable Rust is available here; this test runs on stable in the normal test command and its
//! mutators target the format's structure (lengths, counts, version, token, checksum fix-up),
//! which a coverage-guided fuzzer would first have to rediscover through the checksum.
//!
//! Seeds: valid states of Co-Simulation and (version 2) Model Exchange instances in every
//! restorable state; a blob is deserialized in an instance of the interface its flags say.
//! Blob classes: every truncation of each seed blob; wrong version (checksum fixed up); a valid
//! blob of another FMU; 1-8 flipped bits; huge/random token length or count fields (fixed up);
//! random bytes (raw, and behind a valid header with the checksum fixed up); bytes appended or
//! removed (fixed up); and structural mutations of valid blobs — bytes overwritten with random
//! bytes or special f64 (NaN, ±inf, ±1e308, subnormal, -0) — with the checksum fixed up.
//!
//! Contract checked (decided here, documented in `lv_fmu_core::fmu_state`):
//! - no call ever returns fmi2Fatal (a caught panic) or anything but OK/Error, no crash, and no
//!   single allocation exceeds 4 MiB (a counting global allocator in this test binary);
//! - every blob that is not a structurally valid state of this FMU gives fmi2Error and leaves
//!   `*FMUstate` NULL; the classes that cannot be valid (truncated, wrong version, other FMU,
//!   flipped bits without fix-up, huge lengths, random bytes, length changed) must give Error;
//! - a mutated blob with a recomputed checksum that is still structurally valid may be accepted
//!   (it *is* a valid state: e.g. another time, input value or plant state). Then it must be
//!   usable: fmi2SetFMUstate returns OK (DeSerialize already checked what SetFMUstate would
//!   refuse), every Real that fmi2GetReal returns with OK is finite, and — when the restored state is stepComplete — a doStep from
//!   the restored time returns OK or Error, and after OK every Real is finite.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi2::glue as g;
use lv_fmi2::types::*;
use lv_fmu_core::lv_model_description::{Fnv1a, VarType};
use lv_fmu_core::Model;
use lv_fmu_tests::glue::*;
use lv_fmu_tests::plausible_inputs;
use lv_fmus::{for_each_fmu, FMUS};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

// ---------------------------------------------------------------------------------------------
// Counting allocator: largest single request, live and peak live bytes.
// ---------------------------------------------------------------------------------------------

struct Counting;
static MAX_SINGLE: AtomicUsize = AtomicUsize::new(0);
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn note(size: usize) {
    MAX_SINGLE.fetch_max(size, Relaxed);
    let live = LIVE.fetch_add(size, Relaxed) + size;
    PEAK.fetch_max(live, Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LIVE.fetch_sub(l.size(), Relaxed);
        note(new);
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static A: Counting = Counting;

const MAX_ALLOC: usize = 4 << 20;

// ---------------------------------------------------------------------------------------------

/// The sequence of the seeded SplitMix64 sampler of lv-reference (the same numbers as before).
struct Rng(lv_reference::rng::Sampler);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

fn fix_checksum(b: &mut [u8]) {
    if b.len() < 8 {
        return;
    }
    let n = b.len() - 8;
    let mut h = Fnv1a::new();
    h.write(&b[..n]);
    b[n..].copy_from_slice(&h.finish().to_le_bytes());
}

/// Offset of the four count fields.
fn hdr_counts(tlen: usize) -> usize {
    9 + tlen + 2 + 40
}

fn tlen(b: &[u8]) -> usize {
    u16::from_le_bytes([b[7], b[8]]) as usize
}

const SPECIAL: [f64; 9] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308, -1e308, 5e-324, -0.0, 1e30, -7.5];

#[derive(Default, Debug)]
struct Tally {
    blobs: usize,
    errors: usize,
    accepted_mutants: usize,
    accepted_then_step_ok: usize,
    accepted_then_step_error: usize,
    not_stepped: usize,
}

fn reals_finite<M: Model>(f: &Fmu<M>) -> bool {
    M::info().variables.iter().filter(|v| v.ty == VarType::Real).all(|v| {
        let (s, x) = f.get(v.name);
        s != OK || x.is_finite()
    })
}

/// DeSerialize `blob`; `strict`: it cannot be a valid state, Error is required.
fn check_blob<M: Model>(f: &Fmu<M>, blob: &[u8], seed: Option<&[u8]>, strict: bool, tally: &mut Tally, what: &str) {
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let r = unsafe { g::de_serialize_fmu_state::<M>(f.c, blob.as_ptr() as *const fmi2Byte, blob.len(), &mut st) };
    f.log.0.lock().unwrap().clear();
    tally.blobs += 1;
    match r {
        ERROR => {
            assert!(st.is_null(), "{what}: Error but *FMUstate was set");
            tally.errors += 1;
        }
        OK => {
            assert!(!strict, "{} {what}: accepted a blob that cannot be valid: {blob:?}", M::info().model_identifier);
            assert!(!st.is_null());
            f.free_state(st);
            tally.accepted_mutants += 1;
            usable::<M>(blob, seed, tally, what);
        }
        other => panic!("{what}: fmi2DeSerializeFMUstate returned {other:?}"),
    }
}

/// Whether a blob says it is a Model Exchange state (flags bit 3; version 2).
fn is_me(blob: &[u8]) -> bool {
    if blob.len() < 9 {
        return false;
    }
    let at = 10 + tlen(blob);
    blob.len() > at && blob[at] & 8 != 0
}

/// A fresh instance of the interface the blob says.
fn instance_for<M: Model>(blob: &[u8]) -> Fmu<M> {
    if is_me(blob) {
        Fmu::<M>::new_as(fmi2Type::fmi2ModelExchange)
    } else {
        Fmu::<M>::new()
    }
}

/// An accepted blob must be usable in a fresh instance.
fn usable<M: Model>(blob: &[u8], seed: Option<&[u8]>, tally: &mut Tally, what: &str) {
    let id = M::info().model_identifier;
    let h = instance_for::<M>(blob);
    let st = h.deserialize(blob);
    assert_eq!(h.set_state(st), OK, "{id} {what}: SetFMUstate of an accepted blob: {}", h.last_error());
    h.free_state(st);
    assert!(
        reals_finite(&h),
        "{id} {what}: a restored Real is not finite: {:?}",
        M::info()
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Real)
            .map(|v| (v.name, h.get(v.name)))
            .filter(|x| x.1 .0 == OK && !x.1 .1.is_finite())
            .collect::<Vec<_>>()
    );
    let n = tlen(blob);
    let state = blob[9 + n];
    let time = f64::from_le_bytes(blob[11 + n..19 + n].try_into().unwrap());
    if state == lv_fmi2::MachineState::EventMode as u8 || state == lv_fmi2::MachineState::ContinuousTimeMode as u8 {
        // The derivatives at the restored point: OK (finite) or Error, never anything else.
        let n = M::info().n_states();
        let mut dx = vec![0.0; n];
        match unsafe { g::get_derivatives::<M>(h.c, dx.as_mut_ptr(), n) } {
            OK => {
                tally.accepted_then_step_ok += 1;
                assert!(dx.iter().all(|x| x.is_finite()), "{id} {what}: derivatives OK but not finite: {dx:?}");
            }
            ERROR => tally.accepted_then_step_error += 1,
            other => panic!("{id} {what}: GetDerivatives after an accepted blob returned {other:?}"),
        }
    }
    if state == lv_fmi2::MachineState::StepComplete as u8 {
        if !cheap_to_step::<M>(blob, seed) {
            tally.not_stepped += 1;
            return;
        }
        let rr = h.step(time, 0.01);
        match rr {
            OK => {
                tally.accepted_then_step_ok += 1;
                assert!(reals_finite(&h), "{id} {what}: doStep OK but a Real is not finite");
            }
            ERROR => tally.accepted_then_step_error += 1,
            other => panic!("{id} {what}: doStep after an accepted blob returned {other:?}"),
        }
    }
}

/// Whether a doStep on an accepted mutant is cheap enough for this test. A mutant differing from
/// its seed in a parameter value, or in a time or model-state value beyond 1e6 in magnitude or
/// below 1e-9 (e.g. the saved step size, t = -1e-300), is a valid state, but a doStep on it may run into the
/// integrator's max_steps (10⁷ steps, measured up to 22 s) before failing with fmi2Error; the
/// same holds for such values set through fmi2SetReal, so it says nothing about the blob
/// handling. Those get SetFMUstate and getters checked, not doStep.
fn cheap_to_step<M: Model>(blob: &[u8], seed: Option<&[u8]>) -> bool {
    use lv_fmu_core::lv_model_description::Causality;
    let Some(seed) = seed else { return false };
    let n = tlen(blob);
    let c = hdr_counts(n);
    let count = |k: usize| u32::from_le_bytes(blob[c + 4 * k..c + 4 * k + 4].try_into().unwrap()) as usize;
    let (nr, ni, nb, ns) = (count(0), count(1), count(2), count(3));
    let f = |b: &[u8], at: usize| f64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    let reals_at = c + 16;
    let real_vars: Vec<_> = M::info().variables.iter().filter(|v| v.ty == VarType::Real).collect();
    for (i, v) in real_vars.iter().enumerate().take(nr) {
        let at = reals_at + 8 * i;
        if blob[at..at + 8] != seed[at..at + 8]
            && matches!(v.causality, Causality::Parameter | Causality::CalculatedParameter)
        {
            return false;
        }
    }
    let plain = |x: f64| x == 0.0 || (1e-9..=1e6).contains(&x.abs());
    if !(0..5).all(|k| {
        let at = 11 + n + 8 * k;
        blob[at..at + 8] == seed[at..at + 8] || plain(f(blob, at))
    }) {
        return false;
    }
    let xs_at = reals_at + 8 * nr + 4 * ni + nb;
    (0..ns).all(|j| {
        let at = xs_at + 8 * j;
        let x = f(blob, at);
        blob[at..at + 8] == seed[at..at + 8] || plain(x)
    })
}

fn snap<M: Model>(f: &Fmu<M>) -> Vec<u8> {
    let st = f.get_state();
    let b = f.serialize(st);
    f.free_state(st);
    b
}

/// Valid blobs of `M` in every restorable machine state: instantiated, initialization mode,
/// stepComplete at t0 and after steps (inputs set by `prep`), terminated.
fn seeds<M: Model>(prep: &dyn Fn(&Fmu<M>)) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    let f = Fmu::<M>::new();
    out.push(snap(&f));
    assert_eq!(f.setup(0.0, Some(100.0)), OK);
    assert_eq!(f.enter_init(), OK);
    out.push(snap(&f));
    assert_eq!(f.exit_init(), OK, "{}", f.last_error());
    out.push(snap(&f));
    prep(&f);
    for k in 0..5 {
        assert_eq!(f.step(k as f64 * 0.01, 0.01), OK, "{}", f.last_error());
    }
    out.push(snap(&f));
    let f2 = Fmu::<M>::new();
    f2.init(0.0, None);
    prep(&f2);
    assert_eq!(f2.step(0.0, 0.05), OK, "{}", f2.last_error());
    out.push(snap(&f2));
    assert_eq!(unsafe { g::terminate::<M>(f2.c) }, OK);
    out.push(snap(&f2));
    // Model Exchange: instantiated, initialization mode, event mode, continuous-time mode after
    // an integrator step, terminated.
    let m = Fmu::<M>::new_as(fmi2Type::fmi2ModelExchange);
    out.push(snap(&m));
    assert_eq!(m.setup(0.0, Some(100.0)), OK);
    assert_eq!(m.enter_init(), OK);
    out.push(snap(&m));
    assert_eq!(m.exit_init(), OK, "{}", m.last_error());
    prep(&m);
    out.push(snap(&m));
    let n = M::info().n_states();
    let mut x = vec![0.0; n];
    let mut dx = vec![0.0; n];
    unsafe {
        assert_eq!(g::enter_continuous_time_mode::<M>(m.c), OK);
        assert_eq!(g::get_continuous_states::<M>(m.c, x.as_mut_ptr(), n), OK);
        assert_eq!(g::get_derivatives::<M>(m.c, dx.as_mut_ptr(), n), OK, "{}", m.last_error());
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += 0.01 * di;
        }
        assert_eq!(g::set_time::<M>(m.c, 0.01), OK);
        assert_eq!(g::set_continuous_states::<M>(m.c, x.as_ptr(), n), OK);
    }
    out.push(snap(&m));
    assert_eq!(unsafe { g::terminate::<M>(m.c) }, OK);
    out.push(snap(&m));
    out
}

fn fuzz<M: Model>(own: &[Vec<u8>], foreign: &[Vec<u8>], n: usize, rng: &mut Rng) -> Tally {
    let id = M::info().model_identifier;
    let cs = Fmu::<M>::new();
    let me = Fmu::<M>::new_as(fmi2Type::fmi2ModelExchange);
    // The instance a blob is deserialized in: the interface it says.
    let inst = |b: &[u8]| if is_me(b) { &me } else { &cs };
    let mut t = Tally::default();
    // Each seed is valid: accepted, usable.
    for s in own {
        let f = inst(s);
        let st = f.deserialize(s);
        f.free_state(st);
        usable::<M>(s, None, &mut t, "seed");
    }
    // Every truncation of every seed.
    for s in own {
        for len in 0..s.len() {
            check_blob(inst(&s[..len]), &s[..len], None, true, &mut t, "truncated");
        }
    }
    for _ in 0..n {
        let seed = &own[rng.below(own.len())];
        let mut b = seed.clone();
        let hdr = 9 + tlen(&b);
        let kind = rng.below(10);
        let strict = match kind {
            0 => {
                // A version this FMU does not read (it reads 1 and 2).
                let mut v = rng.next() as u16;
                if (lv_fmu_core::fmu_state::OLDEST_FORMAT_VERSION..=lv_fmu_core::fmu_state::FORMAT_VERSION).contains(&v)
                {
                    v = lv_fmu_core::fmu_state::FORMAT_VERSION + 1;
                }
                b[5..7].copy_from_slice(&v.to_le_bytes());
                fix_checksum(&mut b);
                true
            }
            1 => {
                b = foreign[rng.below(foreign.len())].clone();
                true
            }
            2 => {
                let before = b.clone();
                for _ in 0..1 + rng.below(8) {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
                if b == before {
                    b[0] ^= 1;
                }
                true
            }
            3 => {
                // Huge or random length fields: token length, or one of the four counts.
                let which = rng.below(5);
                let big = [u32::MAX, 1 << 24, (1 << 24) + 1, 1 << 31, rng.next() as u32][rng.below(5)];
                if which == 0 {
                    let v = (big as u16).max(65);
                    b[7..9].copy_from_slice(&v.to_le_bytes());
                } else {
                    let at = hdr_counts(hdr - 9) + 4 * (which - 1);
                    let v = big.max(1 << 20);
                    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
                }
                if rng.below(2) == 0 {
                    fix_checksum(&mut b);
                }
                true
            }
            4 => {
                let len = rng.below(1200);
                b = rng.bytes(len);
                if rng.below(4) == 0 {
                    fix_checksum(&mut b);
                }
                true
            }
            5 => {
                // Valid header (magic, version, token), random rest, checksum fixed up.
                let mut r = b[..hdr].to_vec();
                let extra = rng.below(b.len() + 64);
                r.extend(rng.bytes(extra));
                b = r;
                fix_checksum(&mut b);
                false
            }
            6 => {
                // Length changed: bytes appended or removed before the checksum, fixed up.
                let body = b.len() - 8;
                if rng.below(2) == 0 {
                    let at = rng.below(body + 1);
                    let len = 1 + rng.below(16);
                    let extra = rng.bytes(len);
                    b.splice(at..at, extra);
                } else {
                    let at = rng.below(body);
                    let k = 1 + rng.below((body - at).min(16));
                    b.drain(at..at + k);
                }
                fix_checksum(&mut b);
                true
            }
            _ => {
                // Structural mutations with the checksum fixed up (may stay valid).
                let body = b.len() - 8;
                for _ in 0..1 + rng.below(3) {
                    if rng.below(2) == 0 && body >= 8 {
                        // An f64 slot (any 8-aligned-or-not position) := special value.
                        let at = rng.below(body - 7);
                        let x = SPECIAL[rng.below(SPECIAL.len())];
                        b[at..at + 8].copy_from_slice(&x.to_le_bytes());
                    } else {
                        let at = rng.below(body);
                        b[at] = rng.next() as u8;
                    }
                }
                fix_checksum(&mut b);
                false
            }
        };
        let same_len = b.len() == seed.len();
        check_blob(inst(&b), &b, same_len.then_some(&seed[..]), strict, &mut t, &format!("kind {kind}"));
    }
    println!("{id}: {t:?}");
    t
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|s| s.replace('_', "").parse().ok()).unwrap_or(default)
}

/// The seed blobs of one FMU, its inputs set to plausible values.
fn seeds_of<M: Model>(_: &lv_fmus::Fmu) -> Vec<Vec<u8>> {
    seeds::<M>(&|f| {
        for (name, x) in plausible_inputs(M::info()) {
            f.set_ok(name, x);
        }
    })
}

/// The FMU's share of `n` blobs (the last one takes the remainder), with the seeds of the
/// other FMUs as foreign blobs.
fn fuzz_of<M: Model>(fmu: &lv_fmus::Fmu, all: &[Vec<Vec<u8>>], n: usize, rng: &mut Rng) -> Tally {
    let k = FMUS.iter().position(|f| f.id == fmu.id).unwrap();
    let others: Vec<Vec<u8>> =
        all.iter().enumerate().filter(|(j, _)| *j != k).flat_map(|(_, v)| v.iter().cloned()).collect();
    let q = n / FMUS.len();
    let share = if k + 1 == FMUS.len() { n - (FMUS.len() - 1) * q } else { q };
    fuzz::<M>(&all[k], &others, share, rng)
}

#[test]
fn deserialize_refuses_corrupt_blobs_without_crash_or_huge_allocation() {
    let n = env("LVFMU_FUZZ_BLOBS", 100_000) as usize;
    let mut rng = Rng(lv_reference::rng::Sampler::new(env("LVFMU_FUZZ_SEED", 1)));
    let all = for_each_fmu!(seeds_of);

    MAX_SINGLE.store(0, Relaxed);
    let live0 = LIVE.load(Relaxed);
    PEAK.store(live0, Relaxed);
    let t0 = Instant::now();
    let tallies = for_each_fmu!(fuzz_of, &all, n, &mut rng);
    let dt = t0.elapsed();
    let blobs: usize = tallies.iter().map(|t| t.blobs).sum();
    let accepted: usize = tallies.iter().map(|t| t.accepted_mutants).sum();
    let max_single = MAX_SINGLE.load(Relaxed);
    let peak = PEAK.load(Relaxed).saturating_sub(live0);
    println!(
        "{blobs} blobs ({accepted} mutants accepted as valid states and checked usable) in {:.2} s; \
         largest single allocation {max_single} B, peak live heap above baseline {peak} B",
        dt.as_secs_f64()
    );
    assert!(max_single <= MAX_ALLOC, "a single allocation of {max_single} B (> {MAX_ALLOC} B)");
    assert!(blobs >= n);
}
