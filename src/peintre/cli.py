"""The command line (placeholder until the study issue lands)."""

from __future__ import annotations


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``peintre``; returns the exit code."""
    import argparse

    parser = argparse.ArgumentParser(prog="peintre", description="Redundant planar robot arms.")
    parser.parse_args(argv)
    return 0
