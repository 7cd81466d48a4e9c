#!/usr/bin/env bash
# Makes the example bench records of docs/commissioning.md: an 8 s multisine (fit) and an 8 s
# sequence of spool pulses (validation) on examples/twochamber-dynamic.toml's plant, logged at
# 1 kHz with 2 µm of position noise and 20 kPa of pressure noise, each with its reference table
# and the closed-loop scenario that reproduces it.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo run --release --quiet -- excite examples/twochamber-dynamic.toml --seed 1 --out examples/records/fit.csv
cargo run --release --quiet -- excite examples/twochamber-dynamic.toml --kind steps --seed 2 --out examples/records/val.csv
