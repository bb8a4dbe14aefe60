#!/usr/bin/env bash
# Issue 5, item 5a: 1,000 instantiate/run/state/free cycles of the packaged FMU binaries under
# valgrind memcheck; fails on any memcheck error or any definitely/indirectly lost byte.
# Builds what it needs (lvfmu for the registry of FMUs, the FMU .so files as `lvfmu build` does,
# and the driver example of lv-fmu-tests) in the workspace target dirs. About 5 s of valgrind
# time plus the builds.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind.sh: valgrind not installed" >&2; exit 1; }
cargo build --release --quiet -p lvfmu
# The FMUs' cargo packages, from the registry (`lvfmu list`: id, package, role, autopilot).
mapfile -t pkgs < <(target/release/lvfmu list | cut -f2)
[ ${#pkgs[@]} -gt 0 ] || { echo "valgrind.sh: lvfmu list gave no FMU" >&2; exit 1; }
features=$(printf '%s/export,' "${pkgs[@]}")
cargo build --release --quiet --target-dir target/fmu-build "${pkgs[@]/#/-p}" --features "${features%,}"
cargo build --release --quiet -p lv-fmu-tests --example lifecycle_so
SECONDS=0
LVFMU_SO_DIR=target/fmu-build/release valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect \
    --error-exitcode=1 target/release/examples/lifecycle_so "${1:-1000}"
echo "valgrind.sh: OK (valgrind run ${SECONDS} s)"
