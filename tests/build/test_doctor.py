"""``make doctor`` (ground/doctor.py): a line per item, the missing package, its install command."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from ground import doctor

ROOT = Path(__file__).resolve().parents[2]
MIPS = next(c for c in doctor.CHECKS if c.name.startswith("MIPS cross compiler"))


def _ctx(tmp_path: Path, setup_only: bool = False) -> doctor.Context:
    return doctor.Context(root=ROOT, cc="gcc", python=sys.executable, venv=ROOT / ".venv",
                          optiboot_dir=tmp_path, setup_only=setup_only, workdir=tmp_path)


def _failing(ctx: doctor.Context) -> str | None:
    return "'mipsel-linux-gnu-gcc' failed: bits/libc-header-start.h: No such file or directory"


def _status(missing: set[str]):
    def status_of(names: Sequence[str]) -> dict[str, bool]:
        return {n: n not in missing for n in names}
    return status_of


def test_missing_package_is_named_with_its_install_command(tmp_path: Path) -> None:
    check = dataclasses.replace(MIPS, probe=_failing)
    result = doctor.run_check(check, _ctx(tmp_path), _status({"libc6-dev-mipsel-cross"}))
    line = doctor.format_result(result)
    assert not result.ok
    assert line.startswith("MISSING  MIPS cross compiler with its C library: ")
    assert "libc6-dev-mipsel-cross not installed" in line
    assert line.endswith("apt-get install --no-install-recommends libc6-dev-mipsel-cross")
    assert "gcc-mipsel-linux-gnu" not in line.split("fix:")[1]  # only what is missing
    assert "\n" not in line


def test_installed_but_broken_suggests_a_reinstall(tmp_path: Path) -> None:
    check = dataclasses.replace(MIPS, probe=_failing)
    result = doctor.run_check(check, _ctx(tmp_path), _status(set()))
    assert result.status == doctor.STATUS_BROKEN
    assert "--reinstall gcc-mipsel-linux-gnu libc6-dev-mipsel-cross" in result.fix
    assert "bits/libc-header-start.h" in result.detail


def test_not_a_dpkg_system_names_the_debian_packages(tmp_path: Path) -> None:
    check = dataclasses.replace(MIPS, probe=_failing)
    result = doctor.run_check(check, _ctx(tmp_path), lambda names: None)
    assert "libc6-dev-mipsel-cross" in result.fix and not result.ok


def test_extensions_are_skipped_at_the_end_of_setup(tmp_path: Path) -> None:
    ext = next(c for c in doctor.CHECKS if c.setup_skips)
    result = doctor.run_check(ext, _ctx(tmp_path, setup_only=True))
    assert result.ok and result.status == doctor.STATUS_SKIPPED
    assert "make build" in doctor.format_result(result)


def test_a_probe_that_raises_is_a_failure_not_a_crash(tmp_path: Path) -> None:
    def boom(ctx: doctor.Context) -> str | None:
        raise OSError("disk full")
    result = doctor.run_check(dataclasses.replace(MIPS, probe=boom), _ctx(tmp_path),
                              _status(set()))
    assert not result.ok and "disk full" in result.detail


def test_every_package_the_doctor_names_is_in_the_install_list() -> None:
    listed = set(subprocess.run(["make", "-s", "--no-print-directory", "print-APT_PACKAGES"],
                                cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout.split())
    named = {p for c in doctor.CHECKS for p in c.packages}
    assert named <= listed, f"doctor names packages the bootstrap lacks: {named - listed}"


@pytest.mark.skipif(not Path("/usr/bin/dpkg-query").exists(), reason="needs dpkg")
def test_this_machine_passes_with_one_line_per_check() -> None:
    proc = subprocess.run(["make", "-s", "--no-print-directory", "doctor"], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    lines = proc.stdout.splitlines()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert len(lines) == len(doctor.CHECKS)
    for line, check in zip(lines, doctor.CHECKS, strict=True):
        assert line.startswith(f"ok       {check.name}: "), line
