"""The compiled kernels hold no processor-specific instruction, and their clock is the operating system's."""

from __future__ import annotations

import re
import time
from pathlib import Path

import peintre._kernels as kernels
from peintre._kernels.clock import TICK_SECONDS, ticks

#: Instructions or intrinsics that exist on one processor family only (a cycle counter traps in user space on
#: Linux aarch64), inline assembly, and target-specific LLVM intrinsics.
FORBIDDEN = re.compile(r"readcyclecounter|rdtsc|rdtscp|cntvct|llvm\.(x86|aarch64|arm|ppc|riscv)\.|InlineAsm|"
                       r"\basm\b|__builtin_ia32|_mm_[a-z]")


def test_the_kernels_hold_no_processor_specific_intrinsic():
    root = Path(kernels.__file__).parent
    hits = [f"{p.name}:{i}: {line.strip()}" for p in sorted(root.rglob("*.py"))
            for i, line in enumerate(p.read_text().splitlines(), start=1) if FORBIDDEN.search(line)]
    assert hits == []


def test_the_scan_would_see_a_cycle_counter():
    # the pattern is not vacuous: the intrinsic the HQP loop used to read is caught
    assert FORBIDDEN.search('fn = get_or_insert_function(module, fnty, "llvm.readcyclecounter")')
    assert FORBIDDEN.search("builder.asm(fnty, 'rdtsc', '=A', [])")


def test_the_compiled_clock_is_monotonic_and_agrees_with_perf_counter():
    ticks()  # compiled (or loaded) before timing
    t0, c0 = time.perf_counter(), ticks()
    time.sleep(0.05)
    c1, t1 = ticks(), time.perf_counter()
    measured, wall = (c1 - c0) * TICK_SECONDS, t1 - t0
    assert c1 > c0
    assert 0.9 * 0.05 <= measured <= wall + 1e-3
