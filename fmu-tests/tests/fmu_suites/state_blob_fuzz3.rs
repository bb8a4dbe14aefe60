//! State-blob fuzzing of `fmi3DeserializeFMUState`, deterministic, over the registered FMUs
//! through lv-fmi3's glue and (when built) through each packaged FMI 3.0 binary (dlopen).
//!
//! Default: 20 000 blobs per FMU and target (seed 1) plus every truncation of every seed blob;
//! `LVFMU_FUZZ_BLOBS=N`, `LVFMU_FUZZ_SEED=S` for long runs:
//!
//! ```sh
//! LVFMU_FUZZ_BLOBS=1000000 cargo test --release -p lv-fmu-tests --test fmu_suites -- --nocapture state_blob_fuzz3::
//! ```
//!
//! Seeds: valid states of CS, CS+eventModeUsed and ME instances in every state they reach.
//! Classes that can never be valid and must give fmi3Error with `*FMUState` left NULL and a log
//! line: every truncation; wrong format version (resealed); the blob marked as written by the
//! FMI 2.0 interface (resealed; refused naming FMI 2.0); a blob of another FMU; 1-8 flipped bits
//! without reseal; random bytes (raw and behind a valid header, resealed); bytes appended or
//! removed (resealed). Structural mutations (random bytes or special f64 written over the
//! payload, resealed) may be accepted only as a usable state: fmi3SetFMUState OK, every Float64
//! fmi3GetFloat64 returns with OK finite. Never a crash, never a status other than OK/Error.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi3::types::fmi3Status::*;
use lv_fmi3::types::*;
use lv_fmu_core::lv_model_description::VarType;
use lv_fmu_core::Model;
use lv_fmu_tests::calls::{reseal, state_byte_offset};
use lv_fmu_tests::calls3::*;
use lv_fmus::{for_each_fmu, Fmu, FMUS};
use std::ptr::null_mut;

struct Rng(lv_reference::rng::Sampler);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

#[derive(Default, Debug)]
struct Tally {
    blobs: u64,
    refused: u64,
    accepted: u64,
    restored: u64,
}

fn seeds(api: &dyn Api3) -> Vec<(Kind, Vec<u8>)> {
    let mut out = vec![];
    for kind in Kind::ALL {
        for &s in kind.states() {
            let inst = Inst3::new(api, kind);
            enter_state3(&inst, s);
            let st = inst.get_state();
            out.push((kind, inst.serialize(st)));
            inst.free_state(st);
        }
    }
    out
}

/// Deserializes `blob` in a fresh instance of `kind`; `must_refuse`: a class that is never valid.
fn check(api: &dyn Api3, kind: Kind, blob: &[u8], must_refuse: bool, t: &mut Tally, what: &str) {
    // ME blobs are refused by CS instances (and vice versa): use the seed's interface.
    let inst = Inst3::new(api, if kind == Kind::Me { Kind::Me } else { Kind::Cs });
    let n0 = inst.n_log();
    let mut st: fmi3FMUState = null_mut();
    let r = unsafe { api.deserialize_fmu_state(inst.c, blob.as_ptr(), blob.len(), &mut st) };
    t.blobs += 1;
    assert!(r == fmi3OK || r == fmi3Error, "{}: {what}: status {r:?}", api.label());
    if r == fmi3Error {
        t.refused += 1;
        assert!(st.is_null(), "{}: {what}: refused but *FMUState set", api.label());
        assert!(!inst.entries_since(n0).is_empty(), "{}: {what}: fmi3Error without a log line", api.label());
        return;
    }
    assert!(!must_refuse, "{}: {what}: accepted a blob that cannot be valid ({} bytes)", api.label(), blob.len());
    t.accepted += 1;
    let rs = unsafe { api.set_fmu_state(inst.c, st) };
    assert_eq!(rs, fmi3OK, "{}: {what}: deserialized but not restorable: {}", api.label(), inst.last_error());
    t.restored += 1;
    let vrs = inst.vrs_of(VarType::Real);
    let mut v = vec![0.0; vrs.len()];
    if unsafe { api.get_float64(inst.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), vrs.len()) } == fmi3OK {
        assert!(v.iter().all(|x| x.is_finite()), "{}: {what}: non-finite value after restore", api.label());
    }
    inst.free_state(st);
}

fn fuzz(api: &dyn Api3, foreign: &[Vec<u8>], n: usize, seed: u64) -> Tally {
    let own = seeds(api);
    let mut t = Tally::default();
    let mut rng = Rng(lv_reference::rng::Sampler::new(seed));
    // Each seed as is (accepted), every truncation (refused).
    for (kind, b) in &own {
        let before = t.accepted;
        check(api, *kind, b, false, &mut t, "seed");
        assert_eq!(t.accepted, before + 1, "{}: a valid seed was refused", api.label());
        for len in 0..b.len() {
            check(api, *kind, &b[..len], true, &mut t, "truncated");
        }
    }
    let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308, -1e308, 5e-324, -0.0];
    for i in 0..n {
        let (kind, base) = own[rng.below(own.len())].clone();
        let k = state_byte_offset(&base);
        let mut b = base.clone();
        let (what, must_refuse) = match i % 9 {
            0 => {
                b[5..7].copy_from_slice(&(3 + rng.below(1000) as u16).to_le_bytes());
                reseal(&mut b);
                ("wrong version", true)
            }
            1 => {
                b[k + 1] &= !0x10; // "written by FMI 3.0" cleared: an FMI 2.0 blob
                reseal(&mut b);
                ("FMI 2.0 blob", true)
            }
            2 if !foreign.is_empty() => {
                b = foreign[rng.below(foreign.len())].clone();
                ("other FMU", true)
            }
            3 => {
                for _ in 0..1 + rng.below(8) {
                    let j = rng.below(b.len());
                    b[j] ^= 1 << rng.below(8);
                }
                ("flipped bits", b != base)
            }
            4 => {
                b = (0..rng.below(400)).map(|_| rng.next() as u8).collect();
                ("random bytes", true)
            }
            5 => {
                let keep = k + 2;
                b.truncate(keep);
                b.extend((0..rng.below(300)).map(|_| rng.next() as u8));
                reseal(&mut b);
                ("random payload behind a valid header", b.len() != base.len())
            }
            6 => {
                let d = 1 + rng.below(16);
                if rng.below(2) == 0 {
                    b.splice(k..k, (0..d).map(|_| rng.next() as u8));
                } else {
                    b.drain(k..(k + d).min(b.len() - 8));
                }
                reseal(&mut b);
                ("length changed", true)
            }
            _ => {
                let end = b.len() - 8;
                for _ in 0..1 + rng.below(4) {
                    let j = k + rng.below(end - k - 8);
                    if rng.below(2) == 0 {
                        b[j..j + 8].copy_from_slice(&specials[rng.below(specials.len())].to_le_bytes());
                    } else {
                        b[j] = rng.next() as u8;
                    }
                }
                reseal(&mut b);
                ("structural mutation", false)
            }
        };
        check(api, kind, &b, must_refuse, &mut t, what);
    }
    t
}

fn glue<M: Model>(_: &Fmu) -> Box<dyn Api3> {
    Box::new(Glue3::<M>::default())
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// The glue (linked in) and the packaged binaries (dlopen) are two tests, so that the two run
/// side by side; each fuzzes its targets with the seeds and foreign blobs of all of them.
#[test]
fn deserialize_refuses_corrupt_fmi3_blobs_without_crash_in_the_glue() {
    fuzz_targets(false);
}

#[test]
fn deserialize_refuses_corrupt_fmi3_blobs_without_crash_in_the_binaries() {
    fuzz_targets(true);
}

/// Fuzzes the glue targets (`binaries` false) or the packaged FMI 3.0 binaries (true; none when
/// none is built) with blobs mutated from every target's seeds.
fn fuzz_targets(binaries: bool) {
    let n = env("LVFMU_FUZZ_BLOBS", 20_000) as usize;
    let seed = env("LVFMU_FUZZ_SEED", 1);
    let mut targets: Vec<Box<dyn Api3>> = for_each_fmu!(glue).into_iter().collect();
    let n_glue = targets.len();
    for f in FMUS {
        if let Some(p) = fmu3_binary(f.id) {
            targets.push(Box::new(Lib3::open(&p, (f.model_info)()).unwrap()));
        }
    }
    let all: Vec<Vec<Vec<u8>>> = targets.iter().map(|a| seeds(&**a).into_iter().map(|(_, b)| b).collect()).collect();
    let mut total = Tally::default();
    let mine = if binaries { n_glue..targets.len() } else { 0..n_glue };
    let n_mine = mine.len();
    for k in mine {
        let api = &targets[k];
        let id = api.info().model_identifier;
        let foreign: Vec<Vec<u8>> = targets
            .iter()
            .zip(&all)
            .filter(|(a, _)| a.info().model_identifier != id)
            .flat_map(|(_, s)| s.iter().cloned())
            .collect();
        let t = fuzz(&**api, &foreign, n, seed.wrapping_add((k % FMUS.len()) as u64));
        println!("{}: {t:?}", api.label());
        total.blobs += t.blobs;
        total.refused += t.refused;
        total.accepted += t.accepted;
        total.restored += t.restored;
    }
    if n_mine == 0 {
        // Asked for binaries (the portable run of the test command) and none there: a failure.
        assert!(std::env::var_os("LV_FMU3_BINARY_DIR").is_none(), "no FMI 3.0 binary in {}", fmi3_dir().display());
        println!("FMI 3.0 state blobs: no packaged FMI 3.0 binary in {} (run `lvfmu build`)", fmi3_dir().display());
        return;
    }
    assert!(total.refused > total.blobs / 2);
    println!(
        "FMI 3.0 state blobs ({}): {} targets, {} blobs, {} refused (fmi3Error, logged), {} accepted and restored, no crash",
        if binaries { "packaged binaries" } else { "glue" },
        n_mine,
        total.blobs,
        total.refused,
        total.restored
    );
}
