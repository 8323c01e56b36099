"""CPU cost of one fuzzer execution per target (tests/fuzz, issue 12).

For each ``target:max_len`` pair: a fresh corpus from the target's seed writer
(``<build-dir>/<target>/seeds``), then ``<build-dir>/<target>/fuzz -seed=1 -runs=N
-len_control=0 -max_len=M`` (fixed seed, inputs up to ``max_len`` from the start, as late in a long
run), and the fuzzer's CPU time (user + system, from ``wait4``) divided by the executions it
reports. CPU time, not wall time, so that the figure does not depend on how many other jobs share
the machine; exec/s per CPU second is its inverse, and the wall rate of a run is that times the
fraction of a core the fuzzer gets. ``--build-dir`` may point at another tree's ``build/fuzz``
(the code before a change): the corpus and artefacts go to a temporary directory.

Run: ``make bench-fuzz`` (= ``.venv/bin/python bench/fuzz/bench_fuzz.py build/fuzz
decoder:512 ...``); ``--json`` for one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ["Cost", "main", "measure"]

_EXECS = re.compile(r"^stat::number_of_executed_units:\s+(\d+)", re.MULTILINE)


@dataclass(frozen=True)
class Cost:
    """CPU cost of one target's executions.

    Attributes
    ----------
    target : str
        Target name.
    max_len : int
        ``-max_len`` of the run (bytes).
    executions : int
        Executions libFuzzer reports.
    cpu_s : float
        User + system CPU time of the fuzzer process (s).
    us_per_exec : float
        CPU time per execution (µs).
    """

    target: str
    max_len: int
    executions: int
    cpu_s: float
    us_per_exec: float


def measure(build_dir: Path, target: str, max_len: int, runs: int) -> Cost:
    """Run one target from its seeds and return its CPU cost per execution.

    Raises
    ------
    RuntimeError
        If the seed writer or the fuzzer fails (a finding included) or reports no executions.
    """
    tdir = build_dir / target
    with tempfile.TemporaryDirectory(prefix=f"bench_fuzz_{target}_") as tmp:
        corpus = Path(tmp) / "corpus"
        corpus.mkdir()
        seeded = subprocess.run([str(tdir / "seeds"), str(corpus)], capture_output=True,
                                text=True, check=False)
        if seeded.returncode != 0:
            raise RuntimeError(f"{target}: the seed writer failed: {seeded.stderr.strip()}")
        with open(Path(tmp) / "fuzz.log", "w+") as log:
            proc = subprocess.Popen(
                [str(tdir / "fuzz"), "-seed=1", f"-runs={runs}", "-len_control=0",
                 f"-max_len={max_len}", "-print_final_stats=1", f"-artifact_prefix={tmp}/",
                 str(corpus)],
                stdout=log, stderr=subprocess.STDOUT)
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            log.seek(0)
            text = log.read()
    if proc.returncode != 0:
        raise RuntimeError(f"{target}: the fuzzer exited with {proc.returncode} "
                           f"(a finding?): {text[-400:]}")
    found = _EXECS.search(text)
    if found is None or int(found.group(1)) == 0:
        raise RuntimeError(f"{target}: no executions reported")
    execs = int(found.group(1))
    cpu_s = usage.ru_utime + usage.ru_stime
    return Cost(target, max_len, execs, cpu_s, 1e6 * cpu_s / execs)


def _plan(pair: str) -> tuple[str, int]:
    name, sep, length = pair.partition(":")
    if not sep or not name or not length.isdigit() or int(length) < 1:
        raise argparse.ArgumentTypeError(f"expected TARGET:MAX_LEN, got {pair!r}")
    return name, int(length)


def main(argv: list[str] | None = None) -> int:
    """Measure the targets given and print a Markdown table (or JSON); 1 on a failure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build_dir", type=Path, help="directory with <target>/fuzz and /seeds")
    ap.add_argument("plan", nargs="+", type=_plan, metavar="TARGET:MAX_LEN")
    ap.add_argument("--runs", type=int, default=20000, help="executions per target (>= 100)")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    if args.runs < 100:
        print("error: --runs must be at least 100", file=sys.stderr)
        return 2
    costs = []
    for target, max_len in args.plan:
        print(f"bench-fuzz: {target} ({args.runs} runs)", file=sys.stderr)
        try:
            costs.append(measure(args.build_dir, target, max_len, args.runs))
        except (OSError, RuntimeError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
    if args.json:
        print(json.dumps({"runs": args.runs, "targets": [asdict(c) for c in costs]}))
        return 0
    print("| target | max_len | executions | CPU s | CPU µs / exec | exec / CPU s |")
    print("|---|---:|---:|---:|---:|---:|")
    for c in costs:
        print(f"| {c.target} | {c.max_len} | {c.executions:,} | {c.cpu_s:.1f} | "
              f"{c.us_per_exec:.0f} | {1e6 / c.us_per_exec:,.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
