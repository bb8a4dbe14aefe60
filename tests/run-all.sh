#!/usr/bin/env bash
# The one test command (README "Run the tests"): installs what the tests need on a fresh
# machine, then runs every test: Rust unit/integration tests, the CLI end to end, the FMU
# packaging and validation, and the Python (fmpy) tests in a venv with pinned packages.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# System packages, for the tests only (the lvfmu command itself needs none: its figures use a
# font from the crates.io `dejavu` crate): libtbb12 for the ecospy co-simulation master,
# valgrind for the lifecycle leak check.
need=()
for p in libtbb12 valgrind; do
  dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
  else
    echo "missing system packages: ${need[*]} (install them with apt-get as root)" >&2
    exit 1
  fi
fi

# Python venv with the pinned test dependencies.
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install -q --disable-pip-version-check -r tests/requirements.txt
.venv/bin/pip install -q --disable-pip-version-check -r tests/requirements-masters.txt
export PATH="$root/.venv/bin:$PATH"

echo "== cargo fmt, cargo build, FMU packaging, cargo test, clippy"
cargo fmt --all --check
cargo build --workspace --release
# The main command links no font or system graphics library (plotters with ab_glyph).
if ldd target/release/lvfmu | grep -E 'fontconfig|freetype'; then
  echo "target/release/lvfmu links a system font library" >&2; exit 1
fi
# The FMUs first: some Rust tests dlopen the packaged binaries (target/fmu-build).
./target/release/lvfmu build --out target/fmu
cargo test --workspace --release
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== lvfmu end to end"
out=$(mktemp -d)
./target/release/lvfmu design --json > "$out/design.json"
./target/release/lvfmu design --verify 2000 > "$out/verify.txt"
./target/release/lvfmu simulate --scenario fig4 --autopilot pd --out "$out/fig4.csv"
./target/release/lvfmu case-study --engine reference --samples 3 --out "$out/case-study" 2> "$out/case-study.log"
test -s "$out/case-study/report.json" && test -s "$out/case-study/figures/fig7.png"
echo "CLI end to end ok ($out)"

echo "== FMUs: validate"
./target/release/lvfmu validate target/fmu/*.fmu
# The binaries export the 44 FMI 2.0 functions and nothing else of ours (nm -D, as a user checks).
# Every FMU of the registry (`lvfmu list`: id, package, role, autopilot).
ids=$(./target/release/lvfmu list | cut -f1)
[ -n "$ids" ] || { echo "lvfmu list gave no FMU" >&2; exit 1; }
for id in $ids; do
  so=target/fmu-build/release/lib$id.so
  syms=$(nm -D --defined-only "$so" | awk '{print $3}' | sort)
  n_fmi=$(grep -c '^fmi2' <<<"$syms" || true)
  n_all=$(wc -l <<<"$syms")
  echo "$so: $n_fmi fmi2* symbols, $n_all defined dynamic symbols"
  [ "$n_fmi" = 44 ] && [ "$n_all" = 44 ] || { echo "unexpected dynamic symbols in $so" >&2; exit 1; }
done

echo "== valgrind: 1,000 instantiate/run/free cycles, 0 bytes definitely lost"
bash tests/valgrind.sh

echo "== Python: modelDescription and glue checks, fmpy tests"
python modelDescription/tests/validate_xml.py
python fmi2/tests/fmpy_e2e.py
LVFMU_FMU_DIR="$root/target/fmu" python -m pytest -q tests/python
