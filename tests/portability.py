"""Another processor, simulated: the unit tests and nbval under other BLAS and SIMD kernels (`make portability`).

    python tests/portability.py [--only unit|nbval] [--variant NAME ...]

Every printed number must come out the same on any x86-64 processor with the pinned
environment. What differs between processors is which kernels run: OpenBLAS picks its kernels by
the processor (``OPENBLAS_CORETYPE`` overrides that choice), and numpy dispatches its SIMD loops
by the processor's feature groups (``NPY_DISABLE_CPU_FEATURES`` switches groups off). Each
variant below sets one or both and runs what the test command runs, the unit tests and nbval,
in a fresh process tree. Only kernels this processor can execute are tried (a SkylakeX kernel
needs AVX-512).

Never part of the test command: there the two variables stay as the machine has them. A full
run takes about five minutes a variant on two cores.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PYTHON = sys.executable


def _flags() -> set:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


NUMPY_BASELINE = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
"""numpy's dispatched groups above its X86_V2 baseline (the names numpy lists when given a wrong one)."""


def variants() -> dict:
    """Name -> environment changes, for the kernels this processor can run."""
    flags = _flags()
    out = {"OpenBLAS Prescott": {"OPENBLAS_CORETYPE": "Prescott"}}
    if "avx" in flags:
        out["OpenBLAS Sandybridge"] = {"OPENBLAS_CORETYPE": "Sandybridge"}
    if "avx2" in flags:
        out["OpenBLAS Haswell"] = {"OPENBLAS_CORETYPE": "Haswell"}
    if "avx512f" in flags:
        out["OpenBLAS SkylakeX"] = {"OPENBLAS_CORETYPE": "SkylakeX"}
    out["numpy at its X86_V2 baseline"] = {"NPY_DISABLE_CPU_FEATURES": NUMPY_BASELINE}
    out["both: Prescott, X86_V2"] = {"OPENBLAS_CORETYPE": "Prescott", "NPY_DISABLE_CPU_FEATURES": NUMPY_BASELINE}
    return out


COMMANDS = {
    "unit": [PYTHON, "-m", "pytest", "tests", "gyrograv", "-q", "-p", "no:cacheprovider"],
    "nbval": [PYTHON, "-m", "pytest", "--nbval", "notebooks", "--nbval-sanitize-with", "tests/nbval_sanitize.cfg",
              "-W", "default", "-q"],
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=tuple(COMMANDS), help="run only the unit tests or only nbval")
    parser.add_argument("--variant", action="append", help="run only these variants (by name)")
    args = parser.parse_args(argv)
    chosen = variants()
    if args.variant:
        unknown = set(args.variant) - set(chosen)
        if unknown:
            parser.error(f"unknown or unsupported variants {sorted(unknown)}; this processor runs {sorted(chosen)}")
        chosen = {k: chosen[k] for k in args.variant}
    commands = {args.only: COMMANDS[args.only]} if args.only else COMMANDS
    summary = []
    for name, change in chosen.items():
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", **change)
        for what, command in commands.items():
            print(f"== {name} ({' '.join(f'{k}={v}' for k, v in change.items())}): {what}", flush=True)
            start = time.monotonic()
            done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
            tail = [line for line in done.stdout.splitlines() if line.strip()][-1:] or ["(no output)"]
            failed = [line for line in done.stdout.splitlines() if line.startswith("FAILED")]
            print("\n".join(failed + tail), flush=True)
            summary.append((name, what, done.returncode, time.monotonic() - start))
    print("\nvariant                          run     result  seconds")
    for name, what, code, seconds in summary:
        print(f"{name:<32} {what:<7} {'pass' if code == 0 else 'FAIL':<7} {seconds:7.0f}")
    return 0 if all(code == 0 for _, _, code, _ in summary) else 1


if __name__ == "__main__":
    sys.exit(main())
