#!/usr/bin/env bash
# Issue 5, item 5a: 1,000 instantiate/run/state/free cycles of the packaged FMU binaries under
# valgrind memcheck, FMI 2.0 and then FMI 3.0 (1,000 each; the argument overrides); fails on any
# memcheck error or any definitely/indirectly lost byte.
# Builds what it needs (lvfmu for the registry of FMUs, the FMU .so files as `lvfmu build` does:
# FMI 3.0 with `<pkg>/export3` first, its cdylibs copied to target/fmu-build/fmi3, then FMI 2.0
# with `<pkg>/export` into target/fmu-build/release, and the driver example of lv-fmu-tests) in
# the workspace target dirs. About 10 s of valgrind time plus the builds.
# `--prebuilt` (first argument): the caller has built lvfmu and the driver (`cargo test --release`
# builds the examples) and run `lvfmu build`, which leaves exactly those cdylibs in
# target/fmu-build/fmi3 and target/fmu-build/release (tests/run-all.sh does): they are checked to
# exist, not rebuilt, and no cargo runs (so the script does not wait for another cargo's lock).
set -euo pipefail
prebuilt=0
if [ "${1:-}" = --prebuilt ]; then prebuilt=1; shift; fi
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind.sh: valgrind not installed" >&2; exit 1; }
if [ $prebuilt = 0 ]; then cargo build --release --quiet -p lvfmu; fi
# The FMUs' cargo packages, from the registry (`lvfmu list`: id, package, role, autopilot).
mapfile -t pkgs < <(target/release/lvfmu list | cut -f2)
[ ${#pkgs[@]} -gt 0 ] || { echo "valgrind.sh: lvfmu list gave no FMU" >&2; exit 1; }
mapfile -t ids < <(target/release/lvfmu list | cut -f1)
if [ $prebuilt = 1 ]; then
  for id in "${ids[@]}"; do
    for so in "target/fmu-build/fmi3/lib$id.so" "target/fmu-build/release/lib$id.so"; do
      [ -f "$so" ] || { echo "valgrind.sh --prebuilt: $so missing (run lvfmu build first)" >&2; exit 1; }
    done
  done
else
  features3=$(printf '%s/export3,' "${pkgs[@]}")
  cargo build --release --quiet --target-dir target/fmu-build "${pkgs[@]/#/-p}" --features "${features3%,}"
  mkdir -p target/fmu-build/fmi3
  for id in "${ids[@]}"; do cp "target/fmu-build/release/lib$id.so" target/fmu-build/fmi3/; done
  features=$(printf '%s/export,' "${pkgs[@]}")
  cargo build --release --quiet --target-dir target/fmu-build "${pkgs[@]/#/-p}" --features "${features%,}"
fi
if [ $prebuilt = 0 ]; then
  cargo build --release --quiet -p lv-fmu-tests --example lifecycle_so
else
  for f in target/release/lvfmu target/release/examples/lifecycle_so; do
    [ -x "$f" ] || { echo "valgrind.sh --prebuilt: $f missing" >&2; exit 1; }
  done
fi
SECONDS=0
LVFMU_SO_DIR=target/fmu-build/release valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect \
    --error-exitcode=1 target/release/examples/lifecycle_so "${1:-1000}"
LV_FMU3_BINARY_DIR=target/fmu-build/fmi3 valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect \
    --error-exitcode=1 target/release/examples/lifecycle_so --fmi3 "${1:-1000}"
echo "valgrind.sh: OK, FMI 2.0 and FMI 3.0 (valgrind runs ${SECONDS} s)"
