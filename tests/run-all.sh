#!/usr/bin/env bash
# The one test command (README "Run the tests"): installs what the tests need on a fresh
# machine, then runs every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages: fontconfig/freetype headers for plotters' text rendering, and a font.
need=()
for p in libfontconfig1-dev libfreetype-dev fonts-dejavu-core; do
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

cargo build --workspace --release
cargo test --workspace --release
# The CLI end to end on a small case study (the full one is `lvfmu case-study`).
out=$(mktemp -d)
./target/release/lvfmu design --json > "$out/design.json"
./target/release/lvfmu design --verify 2000 > "$out/verify.txt"
./target/release/lvfmu simulate --scenario fig4 --autopilot pd --out "$out/fig4.csv"
head -c 300 "$out/fig4.csv" >/dev/null
echo "CLI smoke run ok ($out)"
