#!/usr/bin/env python3
"""Instruction counts of a study, for one vscpid binary or two side by side (valgrind callgrind).

On a shared VM the CPU time of the same study varies by 2x within minutes, so a change worth a
few per cent cannot be seen in time. callgrind counts executed instructions, conditional
branches and (with `--branch-sim=yes`) simulated mispredictions: the same counts on every rerun
of the same binary with the same inputs, whatever else the machine does. This script

1. runs `vscpid -q montecarlo STUDY --runs N --threads 1` under callgrind for each binary given
   (default: target/release/vscpid; `--against OTHER` adds a second one), each into its own
   temporary folder;
2. checks that the studies' `runs.csv` are byte-identical (a speed change must not change
   results; exits 1 when they differ, unless `--allow-different-results`);
3. prints the program totals (instructions, conditional branches, mispredictions) and the
   functions with the largest self instruction counts, per study run (a run being one
   controller on one drawn scenario), with the ratio second / first.

Counts are not time: a mispredicted branch or a division costs more cycles than an addition, and
callgrind simulates no pipeline. Read the ratios beside a time measurement (`vscpid bench`), and
see docs/performance.md ("Where a batch's time goes, in instructions").

Usage: python3 bench/callgrind.py [--bin target/release/vscpid] [--against OTHER_BIN]
           [--study bench/paper-dynamic-mc.toml] [--runs 16] [--top 15]
Needs valgrind (Debian: `apt-get install valgrind`), which provides callgrind_annotate.
"""

from __future__ import annotations

import argparse
import filecmp
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# A data line of `callgrind_annotate --show-percs=no` with the events Ir Bc Bcm Bi Bim:
# five counts ("." for none) and then `file:function [object]` or `PROGRAM TOTALS`.
LINE = re.compile(r"^\s*([\d,.]+)\s+([\d,.]+)\s+([\d,.]+)\s+([\d,.]+)\s+([\d,.]+)\s+(.*)$")


def count(field: str) -> int:
    return 0 if field == "." else int(field.replace(",", ""))


def function_name(rest: str) -> str:
    """`???:vscpid_sim::batch::batch [/path/vscpid]` -> `vscpid_sim::batch::batch`."""
    rest = re.sub(r"\s+\[[^\]]*\]$", "", rest.strip())
    return rest.split(":", 1)[1] if ":" in rest and not rest.startswith("<") else rest


def measure(binary: Path, study: str, runs: int, work: Path) -> tuple[dict, dict, Path]:
    """Runs the study under callgrind; returns (totals, per-function counts, output folder)."""
    out = work / "study"
    profile = work / "callgrind.out"
    cmd = [
        "valgrind", "--tool=callgrind", "--branch-sim=yes", f"--callgrind-out-file={profile}",
        str(binary), "-q", "montecarlo", study, "--runs", str(runs), "--threads", "1",
        "--out", str(out),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"callgrind.py: {' '.join(cmd)} exited {done.returncode}:\n{done.stderr[-2000:]}")
    text = subprocess.run(
        ["callgrind_annotate", "--show-percs=no", "--auto=no", "--threshold=100", str(profile)],
        capture_output=True, text=True, check=True,
    ).stdout
    totals: dict = {}
    functions: dict = {}
    for line in text.splitlines():
        m = LINE.match(line)
        if not m:
            continue
        ir, bc, bcm, _bi, bim = (count(m.group(i)) for i in range(1, 6))
        rest = m.group(6)
        if rest.strip() == "PROGRAM TOTALS":
            totals = {"ir": ir, "bc": bc, "mispredicted": bcm + bim}
        elif rest.strip() and not rest.lstrip().startswith(("=>", "file:function")):
            name = function_name(rest)
            prev = functions.get(name, (0, 0, 0))
            functions[name] = (prev[0] + ir, prev[1] + bc, prev[2] + bcm + bim)
    if not totals:
        sys.exit("callgrind.py: no PROGRAM TOTALS in callgrind_annotate's output")
    return totals, functions, out


def controllers_of(study_out: Path) -> int:
    """The number of controllers of a finished study (summary.csv: one rmse row per controller)."""
    rows = (study_out / "summary.csv").read_text().splitlines()[1:]
    names = {r.split(",", 1)[0] for r in rows if r}
    return max(1, len(names))


def short(name: str, width: int = 78) -> str:
    """`name` cut in the middle to `width` characters (its end says which method it is)."""
    if len(name) <= width:
        return name
    head = width // 3
    return name[:head] + "…" + name[len(name) - (width - head - 1):]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--bin", default=str(ROOT / "target/release/vscpid"))
    ap.add_argument("--against", help="a second vscpid binary, measured the same way")
    ap.add_argument("--study", default=str(ROOT / "bench/paper-dynamic-mc.toml"),
                    help="a study scenario file or `robustness` (default: %(default)s)")
    ap.add_argument("--runs", type=int, default=16, help="drawn scenarios (default: %(default)s)")
    ap.add_argument("--top", type=int, default=15, help="functions listed (default: %(default)s)")
    ap.add_argument("--allow-different-results", action="store_true")
    args = ap.parse_args()
    if args.runs < 1:
        sys.exit(f"callgrind.py: --runs must be at least 1, got {args.runs}")
    if args.top < 0:
        sys.exit(f"callgrind.py: --top must be at least 0, got {args.top}")
    for tool in ("valgrind", "callgrind_annotate"):
        if shutil.which(tool) is None:
            sys.exit(f"callgrind.py: {tool} not found (Debian: apt-get install valgrind)")
    binaries = [Path(args.bin)] + ([Path(args.against)] if args.against else [])
    for b in binaries:
        if not b.is_file():
            sys.exit(f"callgrind.py: no binary at {b} (cargo build --release)")

    with tempfile.TemporaryDirectory(prefix="vscpid-callgrind-") as tmp:
        results = []
        for i, b in enumerate(binaries):
            work = Path(tmp) / f"bin{i}"
            work.mkdir()
            print(f"callgrind: {b} montecarlo {args.study} --runs {args.runs} ...", file=sys.stderr)
            results.append(measure(b, args.study, args.runs, work))
        study_runs = args.runs * controllers_of(results[0][2])
        same = True
        if len(results) == 2:
            same = filecmp.cmp(results[0][2] / "runs.csv", results[1][2] / "runs.csv",
                               shallow=False)

    print(f"study: {args.study}, {args.runs} drawn scenarios, {study_runs} study runs; "
          "counts per study run")
    print()
    header = "| | " + " | ".join(str(b) for b in binaries)
    header += " | second / first |" if len(binaries) == 2 else " |"
    print(header)
    print("|---|" + "---:|" * (len(binaries) + (1 if len(binaries) == 2 else 0)))
    for key, label in (("ir", "instructions"), ("bc", "conditional branches"),
                       ("mispredicted", "mispredicted branches (conditional + indirect)")):
        vals = [r[0][key] / study_runs for r in results]
        row = f"| {label} | " + " | ".join(f"{v:,.0f}" for v in vals)
        if len(vals) == 2:
            row += f" | {vals[1] / vals[0]:.4f}" if vals[0] else " | –"
        print(row + " |")
    print()
    first = results[0][1]
    names = sorted(first, key=lambda n: -first[n][0])[: args.top]
    if len(results) == 2:
        second = results[1][1]
        # Functions of the second binary only (newly out of line, say), if they count.
        floor = 0.005 * results[1][0]["ir"]
        extra = [n for n in sorted(second, key=lambda n: -second[n][0])
                 if n not in first and second[n][0] >= floor]
        names += extra[: max(0, args.top // 3)]
    columns = " | ".join(f"instructions ({i + 1})" for i in range(len(results)))
    print(f"| function (self) | {columns}" + (" | ratio |" if len(results) == 2 else " |"))
    print("|---|" + "---:|" * (len(results) + (1 if len(results) == 2 else 0)))
    for n in names:
        vals = [r[1].get(n, (0, 0, 0))[0] / study_runs for r in results]
        row = f"| `{short(n)}` | " + " | ".join(f"{v:,.0f}" for v in vals)
        if len(vals) == 2:
            row += f" | {vals[1] / vals[0]:.3f}" if vals[0] else " | new"
        print(row + " |")
    if len(results) == 2:
        print()
        print("runs.csv: " + ("byte-identical" if same else "DIFFERENT"))
        if not same and not args.allow_different_results:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
