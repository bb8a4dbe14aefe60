#!/usr/bin/env bash
# The one test command (README "The two commands"): installs what the tests need on a fresh
# machine, then runs every test: Rust unit/integration tests, the CLI end to end, the FMU
# packaging and validation, the portable (glibc 2.17) FMUs and the merge of foreign-platform
# binaries, the Python (fmpy, libcosimpy, ecospy) tests on the portable FMUs in a venv with
# pinned packages, and the Python wheel (built, installed into a fresh venv without cargo, tested).
# One-core stages run in the background of two-core ones (the apt/pip setup beside the build,
# the Python suites beside cargo test and everything after it, valgrind beside clippy).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# Stage timings, printed at the end (also when a stage fails): `stage NAME` starts the next one.
# Beside each stage's wall time, the CPU time the machine spent in it (every core, every
# process: /proc/stat), and how many cores that kept busy on average.
t_start=$(date +%s)
cpu_ticks() { awk '/^cpu /{print $2 + $3 + $4 + $7 + $8 + $9; exit}' /proc/stat 2>/dev/null || echo 0; }
hz=$(getconf CLK_TCK 2>/dev/null || echo 100)
cpu_t0=$(cpu_ticks)
stage_name="" stage_t0=$t_start stage_c0=$cpu_t0
timings=()
stage() {
  local now c; now=$(date +%s) c=$(cpu_ticks)
  if [ -n "$stage_name" ]; then
    local wall=$((now - stage_t0)) cpu=$(((c - stage_c0) / hz))
    timings+=("$(printf '%5d s %6d CPU-s %5s cores  %s' "$wall" "$cpu" \
      "$(awk -v c="$cpu" -v w="$wall" 'BEGIN { printf (w > 0 ? "%.1f" : "-"), (w > 0 ? c / w : 0) }')" "$stage_name")")
  fi
  stage_name="$1" stage_t0=$now stage_c0=$c
  [ "$1" = "(end)" ] || echo "== $1"
}
report_timings() {
  local rc=$?
  stage "(end)"
  echo "== stage timings (exit status $rc)"
  printf '%s\n' "${timings[@]}"
  printf '%5d s %6d CPU-s  total\n' $(($(date +%s) - t_start)) $((($(cpu_ticks) - cpu_t0) / hz))
}
trap report_timings EXIT

stage "setup: system packages, the Python venv (in the background), cargo fetch"

# System packages and the Python venv are installed in the background while cargo fetches and
# builds (they are needed from the cargo test stage on: the venv's cargo-zigbuild and zig, fmpy);
# their output goes to $setup_log, printed when the script waits for them.
setup_log=$(mktemp)
setup_system_and_python() {
  # System packages, for the tests only (the lvfmu command itself needs none: its figures use a
  # font from the crates.io `dejavu` crate): libtbb12 for the ecospy co-simulation master,
  # valgrind for the lifecycle leak check.
  local need=() p
  for p in libtbb12 valgrind; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
  done
  if [ ${#need[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
    else
      echo "missing system packages: ${need[*]} (install them with apt-get as root)" >&2
      return 1
    fi
  fi
  # Python venv with the pinned test dependencies.
  if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
  fi
  .venv/bin/pip install -q --disable-pip-version-check -r tests/requirements.txt
  .venv/bin/pip install -q --disable-pip-version-check -r tests/requirements-masters.txt
  # zig for `lvfmu build --portable` (cargo-zigbuild runs `python3 -m ziglang`) and for the stub
  # binaries of tools/tests/lvfmu_suites/platforms_zig.rs; cargo-zigbuild itself (the portable FMUs:
  # x86_64-unknown-linux-gnu.2.17): PyPI's wheel carries the binary (seconds, where
  # `cargo install` compiles it for about 2 min).
  .venv/bin/pip install -q --disable-pip-version-check -r tests/requirements-portable.txt
}
# A one-core stage in the background of a two-core one: `bg_start LOG cmd…` (its pid in $bg_pid),
# `bg_wait PID LOG NAME` prints its output and fails the run if it failed.
bg_start() {
  local log=$1; shift
  "$@" > "$log" 2>&1 &
  bg_pid=$!
}
bg_wait() {
  local rc=0
  wait "$1" || rc=$?
  cat "$2"
  [ "$rc" = 0 ] || { echo "$3 failed with status $rc" >&2; exit 1; }
}

bg_start "$setup_log" setup_system_and_python
setup_pid=$bg_pid
wait_for_setup() {
  bg_wait "$setup_pid" "$setup_log" "setup (system packages, venv)"
  export PATH="$root/.venv/bin:$PATH"
  # .venv/bin is on PATH, where cargo finds cargo-zigbuild.
  command -v cargo-zigbuild >/dev/null || { echo "cargo-zigbuild not on PATH after the pip install" >&2; exit 1; }
  echo "$(cargo-zigbuild --version) from $(command -v cargo-zigbuild)"
}
cargo fetch --locked -q

stage "cargo fmt, cargo build"
cargo fmt --all --check
cargo build --workspace --release
# The main command links no font or system graphics library (plotters with ab_glyph).
if ldd target/release/lvfmu | grep -E 'fontconfig|freetype'; then
  echo "target/release/lvfmu links a system font library" >&2; exit 1
fi
# The FMUs first (FMI 2.0 in target/fmu, FMI 3.0 in target/fmu3): some Rust tests dlopen the
# packaged binaries (target/fmu-build/release: FMI 2.0, target/fmu-build/fmi3: FMI 3.0).
stage "FMU packaging (FMI 2.0 and 3.0)"
./target/release/lvfmu build --out target/fmu
stage "waiting for the background setup"
wait_for_setup
stage "portable FMUs (glibc 2.17, cargo-zigbuild): build, glibc baseline"
# The FMUs handed to users: binaries/linux64 built for x86_64-unknown-linux-gnu.2.17.
./target/release/lvfmu build --portable --out target/fmu-portable-fmus
# Every binary's highest GLIBC symbol version (printed), none above 2.17.
./target/release/lvfmu validate --max-glibc 2.17 target/fmu-portable-fmus/*.fmu target/fmu-portable-fmus3/*.fmu
# The Python suites (pytest with fmpy, libcosimpy, ecospy; modelDescription and glue checks) run
# on the portable FMUs only (the binaries users receive; the plain ones are covered by the Rust
# suites below: fmi-rs, dlopen conformance, threads, valgrind), in the background of every stage
# from here on (cargo test leaves a core idle much of the time).
# pytest first: the two scripts after it run cargo in target/, which waits while cargo test or
# clippy holds the build directory. pytest runs its own copy of lvfmu: `lvfmu wheel` below links
# target/release/lvfmu again (for glibc 2.17) while the suites may still run.
cp target/release/lvfmu target/python-suites-lvfmu
python_suites() {
  LVFMU="$root/target/python-suites-lvfmu" \
    LVFMU_FMU_DIR="$root/target/fmu-portable-fmus" LVFMU_FMU3_DIR="$root/target/fmu-portable-fmus3" \
    python -m pytest -q tests/python
  python modelDescription/tests/validate_xml.py
  python fmi2/tests/fmpy_e2e.py
}
python_log=$(mktemp)
bg_start "$python_log" python_suites
python_pid=$bg_pid
stage "cargo test (every Rust test); the Python suites in the background"
# The tools suites share the FMUs just packaged (tools/tests/common) instead of running their
# own `lvfmu build` per test file.
export LVFMU_TEST_FMU_DIR="$root/target/fmu"
cargo test --workspace --release
stage "clippy; valgrind in the background (1,000 instantiate/run/free cycles per FMI version, 0 bytes lost)"
valgrind_log=$(mktemp)
bg_start "$valgrind_log" bash tests/valgrind.sh --prebuilt
valgrind_pid=$bg_pid
cargo clippy --workspace --all-targets --release -- -D warnings

stage "lvfmu end to end"
out=$(mktemp -d)
./target/release/lvfmu design --json > "$out/design.json"
./target/release/lvfmu design --verify 2000 > "$out/verify.txt"
./target/release/lvfmu simulate --scenario fig4 --autopilot pd --out "$out/fig4.csv"
./target/release/lvfmu case-study --engine reference --samples 3 --out "$out/case-study" 2> "$out/case-study.log"
test -s "$out/case-study/report.json" && test -s "$out/case-study/figures/fig7.png"
echo "CLI end to end ok ($out)"

stage "FMUs: validate, exported symbols"
./target/release/lvfmu validate target/fmu/*.fmu target/fmu3/*.fmu
# The binaries export the 44 FMI 2.0 functions (FMI 3.0: the fmi3Functions.h set) and nothing
# else of ours (nm -D, as a user checks). Every FMU of the registry (`lvfmu list`).
ids=$(./target/release/lvfmu list | cut -f1)
[ -n "$ids" ] || { echo "lvfmu list gave no FMU" >&2; exit 1; }
# The FMI 3.0 count is the length of lv_fmi3::FMI3_FUNCTIONS (the exact set: tools/tests/lvfmu_suites/fmu.rs).
n3=$(sed -n "/^pub const FMI3_FUNCTIONS/,/^];/p" fmi3/src/lib.rs | grep -c "\"fmi3")
for id in $ids; do
  for v in 2 3; do
    if [ $v = 2 ]; then so=target/fmu-build/release/lib$id.so; want=44; else so=target/fmu-build/fmi3/lib$id.so; want=$n3; fi
    syms=$(nm -D --defined-only "$so" | awk '{print $3}' | sort)
    n_fmi=$(grep -c "^fmi$v" <<<"$syms" || true)
    n_all=$(wc -l <<<"$syms")
    echo "$so: $n_fmi fmi$v* symbols, $n_all defined dynamic symbols"
    [ "$n_fmi" = "$want" ] && [ "$n_all" = "$want" ] || { echo "unexpected dynamic symbols in $so" >&2; exit 1; }
  done
done

stage "waiting for valgrind"
bg_wait "$valgrind_pid" "$valgrind_log" "tests/valgrind.sh"

stage "dlopen suites on the portable binaries (FMI 2.0 and 3.0)"
# The dlopen suites on the portable binaries (the plain ones ran in cargo test above).
portable_so="$root/target/fmu-portable/x86_64-unknown-linux-gnu/release"
LV_FMU_BINARY_DIR="$portable_so" LVFMU_SO_DIR="$portable_so" \
  cargo test --workspace --release -q --test fmu_suites -- --nocapture conformance:: threads_so:: 2>&1 \
  | tee "$out/portable-so.log" | grep -E "identical to the glue|bit-identical|test result"
[ "$(grep -c "fmu-portable/.*identical to the glue" "$out/portable-so.log")" = "$(wc -l <<<"$ids")" ] \
  || { echo "the conformance suite did not load every portable binary" >&2; exit 1; }
# The same for the portable FMI 3.0 binaries (conformance grid, threads, fuzzers through dlopen).
portable_so3="$root/target/fmu-portable/fmi3"
LV_FMU3_BINARY_DIR="$portable_so3" LV_FUZZ_BINARIES=1 \
  cargo test --workspace --release -q --test fmu_suites \
    -- --nocapture conformance3:: threads_so:: fuzz_calls3:: state_blob_fuzz3:: 2>&1 | tee "$out/portable-so3.log" | grep -E "identical to the glue|bit-identical|FMI 3.0|test result"
[ "$(grep -c "FMI 3.0 calls through .*fmu-portable/fmi3/.* identical to the glue" "$out/portable-so3.log")" = "$(wc -l <<<"$ids")" ] \
  || { echo "the FMI 3.0 conformance suite did not load every portable FMI 3.0 binary" >&2; exit 1; }
grep -q "fmu-portable/fmi3, bit-identical" "$out/portable-so3.log" \
  || { echo "the FMI 3.0 threads test did not run on the portable binaries" >&2; exit 1; }
stage "platform merges (zig-built foreign binaries), portable vs plain"
# Several platforms in one FMU (zig-built PE / Mach-O / aarch64 / i386 stubs), the portable
# FMUs against the plain ones (tools/tests/lvfmu_suites/platforms_zig.rs).
# (--workspace, as `cargo test --workspace` above: the same feature set, nothing rebuilt.)
cargo test --workspace --release --test lvfmu_suites -- --ignored platforms_zig::

stage "Python wheel: lvfmu wheel (the workspace build's lvfmu linked for glibc 2.17)"
# The wheel of python/pyproject.toml: the lvfmu command, the portable FMUs (both versions), the
# SSP files, the lvfmu module. Installed with its dask extra into a fresh venv and tested there
# with nothing of the checkout on PATH (tests/wheel/test_wheel.py).
rm -rf target/wheels
./target/release/lvfmu wheel --out target/wheels --from-fmus target/fmu-portable-fmus
# lvfmu wheel left target/release/lvfmu linked for glibc 2.17; the host link again (seconds), so
# that tests/wheel compares the wheel's binary with the workspace's own.
cargo build --workspace --release -q
stage "the wheel: auditwheel, a fresh venv without cargo, tests/wheel"
whl=$(ls target/wheels/lvfmu-*.whl)
echo "wheel: $whl ($(du -k "$whl" | cut -f1) KiB)"
auditwheel show "$whl" | tee "$out/auditwheel.txt"
grep -q "manylinux_2_17_x86_64" "$out/auditwheel.txt" \
  || { echo "auditwheel: the wheel is not manylinux_2_17_x86_64" >&2; exit 1; }
rm -rf target/wheel-venv
python3 -m venv target/wheel-venv
target/wheel-venv/bin/pip install -q --disable-pip-version-check "$whl[dask]" -r tests/wheel/requirements.txt
env -i HOME="$HOME" LANG=C.UTF-8 PATH="$root/target/wheel-venv/bin:/usr/bin:/bin" \
  LVFMU_PLAIN_FMU_DIR="$root/target/fmu" LVFMU_WORKSPACE_BIN="$root/target/release/lvfmu" \
  LVFMU_EXPECTED_IDS="$ids" LVFMU_EXAMPLES="$root/examples" \
  target/wheel-venv/bin/python -m pytest -q -s -p no:cacheprovider tests/wheel
stage "waiting for the Python suites"
bg_wait "$python_pid" "$python_log" "the Python suites"
