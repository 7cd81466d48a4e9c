#!/usr/bin/env bash
# Builds the firmware, runs it under QEMU (an emulated Cortex-M4F, mps2-an386) and checks it
# against the same loop on the host. Last line: `instructions_per_update=<N> rmse_vs_host_m=<x>`
# (VSCPID in f32). Installs the rustup target and QEMU if missing. See docs/embedded.md.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here"

if ! rustup target list --installed | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf
fi
if ! command -v qemu-system-arm >/dev/null || ! command -v arm-none-eabi-size >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm binutils-arm-none-eabi >/dev/null
fi

echo "== build (thumbv7em-none-eabihf, release) and host check"
cargo build --quiet --release --target thumbv7em-none-eabihf -p vscpid-firmware-mcu
cargo build --quiet --release -p vscpid-firmware-host
echo "== tests of the shared loop (host)"
cargo test --quiet --release -p vscpid-firmware 2>&1 | grep -E "^test result" || { echo "tests failed"; exit 1; }

elf=target/thumbv7em-none-eabihf/release/vscpid-firmware-mcu
out=target/mcu.out
echo "== run under QEMU (-icount shift=0)"
status=0
timeout 900 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
    -icount shift=0 -semihosting-config enable=on,target=native -kernel "$elf" >"$out" 2>&1 || status=$?
cat "$out"
if [ "$status" -ne 0 ]; then
    echo "the target exited with status $status (panic or failed check on the target)"
    exit 1
fi
grep -qx done "$out" || { echo "the target did not finish"; exit 1; }

echo "== footprint"
arm-none-eabi-size -A "$elf" | grep -E "^(section|\.vector_table|\.text|\.rodata|\.data|\.bss)"
# The laws are generic and inlined: their code is the two `Law<T>::update` bodies of the control
# crate (f32 and f64) plus the control crate's and libm's functions they call.
echo "control code (arm-none-eabi-nm, bytes):"
total=0
while read -r _ size _ name; do
    printf "  %6d  %s\n" "$((16#$size))" "$name"
    total=$((total + 16#$size))
done < <(arm-none-eabi-nm --print-size --size-sort -C "$elf" \
    | grep -E " t (vscpid_control::|<vscpid_control::|libm::math::(tanhf|expf|expm1f)::)")
echo "  total: $total bytes of flash"
grep "^state_bytes" "$out"

echo "== library simulator on the same scenario (vscpid run)"
sim_out="$here/target/sim"
rm -rf "$sim_out"
(cd "$here/.." && cargo run --quiet --release -- run firmware/paper-dynamic-encoder.toml --quiet --out "$sim_out" >/dev/null)

echo "== compare with the host"
target/release/vscpid-firmware-host "$out" "$sim_out/metrics.csv"
