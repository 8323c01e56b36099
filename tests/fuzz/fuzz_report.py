"""Summarise a ``make fuzz`` run: executions, rate and coverage per target and per source file.

Reads, for each target directory given (``build/fuzz/<target>``), libFuzzer's final statistics in
``fuzz.log`` (``-print_final_stats=1``) and the ``llvm-cov report`` table in ``coverage.txt``
(written by ``make fuzz-coverage``), and prints Markdown tables for docs/benchmarks.md.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["TargetStats", "main", "read_coverage", "read_stats"]

_STAT = re.compile(r"^stat::(\w+):\s+(\d+)", re.MULTILINE)
_PULSE = re.compile(r"^#(\d+)\s+\w+\s+cov: (\d+) ft: (\d+) corp: (\d+)/", re.MULTILINE)


@dataclass(frozen=True)
class TargetStats:
    """Final figures of one fuzzing run.

    Attributes
    ----------
    name : str
        Target name (directory name).
    executions : int
        Inputs executed (``stat::number_of_executed_units``).
    execs_per_s : int
        Average executions per second (``stat::average_exec_per_sec``).
    edges : int
        Coverage counters hit (libFuzzer's ``cov``).
    features : int
        libFuzzer features (``ft``).
    corpus : int
        Inputs in the corpus at the end.
    """

    name: str
    executions: int
    execs_per_s: int
    edges: int
    features: int
    corpus: int


def read_stats(target_dir: Path) -> TargetStats | None:
    """Parse ``fuzz.log`` of one target; None if it has no final statistics."""
    log = target_dir / "fuzz.log"
    if not log.is_file():
        return None
    text = log.read_text(errors="replace")
    stats = {k: int(v) for k, v in _STAT.findall(text)}
    pulses = _PULSE.findall(text)
    if "number_of_executed_units" not in stats or not pulses:
        return None
    _, cov, ft, corp = (int(x) for x in pulses[-1])
    return TargetStats(
        name=target_dir.name,
        executions=stats["number_of_executed_units"],
        execs_per_s=stats.get("average_exec_per_sec", 0),
        edges=cov,
        features=ft,
        corpus=corp,
    )


def read_coverage(target_dir: Path) -> list[tuple[str, str, str]]:
    """(file, region cover, line cover) rows of ``coverage.txt`` (llvm-cov report)."""
    path = target_dir / "coverage.txt"
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        cols = line.split()
        # Filename Regions Missed Cover Functions Missed Executed Lines Missed Cover ...
        if len(cols) >= 10 and cols[0].endswith(".c") and cols[3].endswith("%"):
            rows.append((cols[0], cols[3], cols[9]))
    return rows


def main(argv: list[str]) -> int:
    """Print the tables for the target directories in ``argv``; 1 if a log is missing."""
    missing = 0
    print("| target | executions | exec/s | edges | features | corpus |")
    print("|---|---:|---:|---:|---:|---:|")
    for d in (Path(a) for a in argv):
        st = read_stats(d)
        if st is None:
            print(f"| {d.name} | (no final statistics in {d / 'fuzz.log'}) | | | | |")
            missing = 1
            continue
        print(f"| {st.name} | {st.executions:,} | {st.execs_per_s:,} | {st.edges} | "
              f"{st.features} | {st.corpus} |")
    print()
    print("| target | file | regions covered | lines covered |")
    print("|---|---|---:|---:|")
    for d in (Path(a) for a in argv):
        for file, regions, lines in read_coverage(d):
            if regions != "0.00%" or lines != "0.00%":
                print(f"| {d.name} | {file} | {regions} | {lines} |")
    return missing


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
