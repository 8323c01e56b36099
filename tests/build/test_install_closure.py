"""Every system file the builds read comes from a package the bootstrap installs.

``make setup`` installs the Makefile's ``APT_PACKAGES`` with ``--no-install-recommends``. A file
the build takes from a system directory (a header, a library, a crt object, a tool) must therefore
belong to a package of that list or of its Depends/Pre-Depends closure; otherwise a brand-new
machine lacks it, while this one, which keeps what anyone installed, passes. That is how the MIPS
C library (libc6-dev-mipsel-cross, only a Recommends of the cross compiler) went missing.

The files are collected from the toolchains themselves, with the build's own flags (read from
make): ``-M`` dependency output of the real sources, the linker's ``--trace`` for the libraries
and start files, pkg-config's files, and the tools on PATH. Owners come from ``dpkg -S``; the
closure follows apt's choice (the first alternative of an OR group, the first provider of a
virtual package), as a fresh install would.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(
    shutil.which("dpkg") is None or shutil.which("apt-cache") is None,
    reason="needs Debian's dpkg and apt-cache (the bootstrap is Debian's)",
)

_C_MAIN = "#include <math.h>\nint main(void) { return (int)sqrt(0.0); }\n"
_PROBLEM_LIMIT = 20


def make_var(name: str) -> str:
    """Value of a variable of the build (``make -s print-NAME``)."""
    proc = subprocess.run(
        ["make", "-s", "--no-print-directory", f"print-{name}"], cwd=ROOT,
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return proc.stdout.strip()


def _flags(name: str) -> list[str]:
    return shlex.split(make_var(name))


def _run(cmd: Sequence[str], tmp: Path | None = None) -> str:
    # The compiler's own temporaries go to the scratch folder, not /tmp, so that they are not
    # mistaken for system files.
    env = None if tmp is None else {**os.environ, "TMPDIR": str(tmp)}
    proc = subprocess.run(list(cmd), cwd=ROOT, capture_output=True, text=True, check=False,
                          env=env)
    assert proc.returncode == 0, f"{' '.join(cmd[:3])} ... failed:\n{proc.stderr[-2000:]}"
    return proc.stdout + proc.stderr


def _dep_files(output: str) -> set[str]:
    """Prerequisites of ``-M`` rules (targets dropped, line continuations joined)."""
    text = output.replace("\\\n", " ")
    files: set[str] = set()
    for line in text.splitlines():
        if ":" in line:
            files.update(line.split(":", 1)[1].split())
    return files


def _trace_files(output: str) -> set[str]:
    """Absolute paths in the linker's ``--trace`` output (``-lm (/usr/lib/.../libm.so)``)."""
    return set(re.findall(r"(/[^\s():]+)", output))


@dataclass(frozen=True)
class Probe:
    """One build step in miniature: what it is, and the command that lists its system files."""

    what: str
    cmd: tuple[str, ...]
    parse: str  # "deps" (-M output) or "trace" (linker --trace output)


def _sources(*patterns: str) -> list[str]:
    out: list[str] = []
    for pat in patterns:
        out += sorted(str(p.relative_to(ROOT)) for p in ROOT.glob(pat))
    return out


def build_probes(tmp: Path) -> list[Probe]:
    """Every toolchain the build uses, with the build's flags.

    Parameters
    ----------
    tmp : Path
        Scratch folder (link probes write their outputs there).
    """
    main_c = tmp / "main.c"
    main_c.write_text(_C_MAIN)
    fuzz_c = tmp / "fuzz.c"  # libFuzzer brings its own main()
    fuzz_c.write_text("#include <stddef.h>\n#include <stdint.h>\n"
                      "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) "
                      "{ return (int)(n && d[0]); }\n")
    cc = shlex.split(make_var("CC"))
    core = _sources("firmware/core/*.c")
    app = _sources("firmware/app/*.c")
    tests_c = _sources("tests/c/test_*.c")
    cfg = f"-I{make_var('FW_BUILD')}/quadrotor"
    avr_cc = make_var("CORE_AVR_CC")
    mips_cc = make_var("CORE_MIPS_CC")
    py_inc = sysconfig.get_paths()["include"]
    py_probe = tmp / "py.c"
    py_probe.write_text("#include <Python.h>\n")
    optiboot = make_var("OPTIBOOT_DIR")
    trace = "-Wl,--trace"
    return [
        Probe("host core tests (ASan+UBSan)",
              (*cc, *_flags("CORE_SAN_CFLAGS"), "-M", "-MG", *core, *tests_c), "deps"),
        Probe("host sanitizer link",
              (*cc, "-fsanitize=address,undefined", str(main_c), "-lm", trace,
               "-o", str(tmp / "host")), "trace"),
        Probe("simavr harness (bootsim, libwnchil, simavr_run)",
              (*cc, *_flags("HIL_CFLAGS"), "-M", "-MG", "hil/simavr/bootsim.c",
               "hil/simavr/wnc_hil.c", "tests/c/simavr_run.c"), "deps"),
        Probe("simavr harness link",
              (*cc, str(main_c), *_flags("HIL_LIBS"), trace, "-o", str(tmp / "sim")), "trace"),
        Probe("cffi extension headers", (*cc, f"-I{py_inc}", "-M", "-MG", str(py_probe)), "deps"),
        Probe("AVR firmware images",
              (avr_cc, "-mmcu=atmega328p", *_flags("FW_AVR_CFLAGS"), cfg, "-M", "-MG", *app,
               "firmware/avr/bsp_avr.c", *core), "deps"),
        Probe("AVR core tests in simavr",
              (avr_cc, "-mmcu=atmega328p", "-DWT_SUITE=1", *_flags("CORE_AVR_CFLAGS"),
               *_flags("CORE_TEST_INC"), *_flags("SIMAVR_CFLAGS"), "-M", "-MG", *core, *tests_c),
              "deps"),
        Probe("AVR link (atmega328p, atmega2560)",
              (avr_cc, "-mmcu=atmega2560", str(main_c), "-lm", trace,
               "-o", str(tmp / "avr.elf")), "trace"),
        Probe("optiboot bootloader source",
              (avr_cc, "-mmcu=atmega328p", "-DF_CPU=16000000L", "-DBAUD_RATE=115200",
               f"-I{optiboot}", "-M", "-MG", f"{optiboot}/optiboot.c"), "deps"),
        Probe("qemu-mipsel core tests",
              (mips_cc, *_flags("CORE_MIPS_CFLAGS"), "-M", "-MG", *core, *tests_c), "deps"),
        Probe("qemu-mipsel static link",
              (mips_cc, "-static", str(main_c), "-lm", trace, "-o", str(tmp / "mips")), "trace"),
        Probe("PIC32 images",
              (mips_cc, *_flags("PIC32_CFLAGS"), cfg, "-M", "-MG", "firmware/pic32/bsp_pic32.c",
               "firmware/pic32/string.c", *app, *core), "deps"),
        Probe("fuzzers (clang, libFuzzer)",
              (make_var("FUZZ_CC"), *_flags("FUZZ_WARN"), *_flags("FUZZ_SAN"),
               *_flags("FUZZ_INC"), "-M", "-MG", "tests/fuzz/fuzz_decoder.c", *core), "deps"),
        Probe("fuzzer link (libFuzzer and sanitizer runtimes)",
              (make_var("FUZZ_CC"), "-fsanitize=fuzzer,address,undefined",
               str(fuzz_c), trace, "-o", str(tmp / "fuzz")), "trace"),
        Probe("PIC32 image link (libgcc)",
              (mips_cc, *_flags("PIC32_ARCH"), "-nostdlib", "-static", "-no-pie",
               "-Wl,--unresolved-symbols=ignore-all", str(main_c), "-lgcc", trace,
               "-o", str(tmp / "pic32.elf")), "trace"),
    ]  # fmt: skip


def tool_files() -> dict[str, str]:
    """Programs the build and the tests run, and pkg-config's description of simavr."""
    files: dict[str, str] = {}
    tools = [make_var("CC"), make_var("CORE_AVR_CC"), make_var("CORE_MIPS_CC"), "avr-objcopy",
             "avr-size", "avr-nm", "mipsel-linux-gnu-objcopy", "mipsel-linux-gnu-size",
             "qemu-mipsel", "avrdude", "pkg-config", "simavr", "make", make_var("FUZZ_CC"),
             make_var("FUZZ_PROFDATA"), make_var("FUZZ_COV")]
    for tool in tools:
        path = shutil.which(shlex.split(tool)[0])
        assert path is not None, f"{tool} is not on PATH (make doctor says how to install it)"
        files[path] = f"tool {tool}"
    pcdir = _run(["pkg-config", "--variable=pcfiledir", "simavr"]).strip()
    files[f"{pcdir}/simavr.pc"] = "pkg-config simavr"
    boards = tomllib.loads((ROOT / "hil" / "data" / "boards.toml").read_text())
    for name, board in boards.items():
        for key in ("bootloader_source", "bootloader_hex"):
            if key in board:
                files[board[key]] = f"{name} bootloader (hil/data/boards.toml {key})"
    return files


def collect_system_files(tmp: Path) -> dict[str, str]:
    """Map every system file the builds read to the build step that reads it."""
    files: dict[str, str] = {}
    for probe in build_probes(tmp):
        out = _run(probe.cmd, tmp)
        found = _dep_files(out) if probe.parse == "deps" else _trace_files(out)
        for f in found:
            path = os.path.normpath(f if os.path.isabs(f) else ROOT / f)
            if _is_system(path, tmp):
                files.setdefault(path, probe.what)
    files.update(tool_files())
    return files


def _is_system(path: str, tmp: Path) -> bool:
    # The interpreter the .venv was made from is the user's choice (PYTHON=...); when it is not
    # Debian's (/usr), its headers are its own installer's business, not the apt list's.
    base = () if sys.base_prefix == "/usr" else (sys.base_prefix,)
    local = (str(ROOT), str(tmp), sys.prefix, *base)
    return not any(path == p or path.startswith(p + os.sep) for p in local)


def _variants(path: str) -> list[str]:
    """The names dpkg may have recorded for a file (symlinks resolved, /usr-merge both ways)."""
    names = [path, os.path.realpath(path)]
    for name in list(names):
        for short in ("/bin/", "/sbin/", "/lib/", "/lib32/", "/lib64/", "/libx32/"):
            if name.startswith("/usr" + short):
                names.append(name[len("/usr"):])
            elif name.startswith(short):
                names.append("/usr" + name)
    return list(dict.fromkeys(names))


def file_owners(paths: Iterable[str]) -> dict[str, set[str]]:
    """``dpkg -S`` owners (architecture qualifiers dropped) of each path under any of its names."""
    paths = list(paths)
    queries = sorted({v for p in paths for v in _variants(p)})
    proc = subprocess.run(["dpkg", "-S", *queries], capture_output=True, text=True, check=False)
    owned: dict[str, set[str]] = {}
    for line in proc.stdout.splitlines():
        if line.startswith("diversion ") or ": " not in line:
            continue
        pkgs, name = line.split(": ", 1)
        owned.setdefault(name.strip(), set()).update(
            p.strip().split(":")[0] for p in pkgs.split(",")
        )
    return {p: set().union(*(owned.get(v, set()) for v in _variants(p))) for p in paths}


@dataclass(frozen=True)
class _Graph:
    """Package -> its Depends/Pre-Depends as OR groups (providers listed after a virtual name)."""

    deps: dict[str, list[list[str]]]
    virtual: frozenset[str]


@cache
def _dependency_graph(roots: tuple[str, ...]) -> _Graph:
    out = subprocess.run(
        ["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests",
         "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances", *roots],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    deps: dict[str, list[list[str]]] = {}
    virtual: set[str] = set()
    current: str | None = None
    group: list[str] = []
    for raw in out.splitlines():
        if not raw.startswith(" "):
            name = raw.strip()
            current = name.strip("<>").split(":")[0]
            if name.startswith("<"):
                virtual.add(current)
            deps.setdefault(current, [])
            group = []
        elif current is None:
            continue
        elif raw.startswith("    "):  # a provider of the virtual package just named
            if deps[current]:
                deps[current][-1].append(raw.strip().split(":")[0])
        else:
            rel = raw.strip()
            kind, _, name = rel.lstrip("|").partition(": ")
            if kind not in ("Depends", "PreDepends"):
                continue
            if name.startswith("<"):
                virtual.add(name.strip("<>").split(":")[0])
            group.append(name.strip("<>").split(":")[0])
            if not rel.startswith("|"):  # "|" means: or the next line
                deps[current].append(group)
                group = []
    return _Graph(deps, frozenset(virtual))


def install_closure(packages: Sequence[str]) -> set[str]:
    """Packages a ``--no-install-recommends`` install of ``packages`` brings in.

    apt takes the first alternative of an OR group (a virtual package: its first provider), so
    only that one is followed: a file from another alternative would be missing on a new machine.
    """
    graph = _dependency_graph(tuple(sorted(set(packages))))
    seen: set[str] = set()
    todo = list(packages)
    while todo:
        pkg = todo.pop()
        if pkg in seen:
            continue
        seen.add(pkg)
        for group in graph.deps.get(pkg, []):
            choice = next((p for p in group if p not in graph.virtual), None)
            if choice is not None:
                todo.append(choice)
    return seen


def closure_problems(files: dict[str, str], packages: Sequence[str]) -> list[str]:
    """One sentence per system file whose package the bootstrap would not install."""
    closure = install_closure(packages)
    owners = file_owners(files)
    problems: list[str] = []
    for path, what in sorted(files.items()):
        pkgs = owners[path]
        if not pkgs:
            problems.append(f"{path} (read by: {what}) belongs to no Debian package: it was "
                            "installed by hand, so a new machine lacks it")
        elif not pkgs & closure:
            problems.append(f"{path} (read by: {what}) comes from {', '.join(sorted(pkgs))}, "
                            "which is neither in APT_PACKAGES nor in its Depends closure: add "
                            f"{sorted(pkgs)[0]} to APT_PACKAGES")
    return problems


@pytest.fixture(scope="module")
def system_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return collect_system_files(tmp_path_factory.mktemp("closure"))


def test_every_system_file_comes_from_the_install_list(system_files: dict[str, str]) -> None:
    packages = make_var("APT_PACKAGES").split()
    assert len(system_files) > 100, "the probes found suspiciously few files"
    problems = closure_problems(system_files, packages)
    assert not problems, "\n".join(problems[:_PROBLEM_LIMIT])


def test_leaving_out_the_mips_c_library_is_caught(system_files: dict[str, str]) -> None:
    """The check that would have caught the fresh-machine failure names the package."""
    packages = [p for p in make_var("APT_PACKAGES").split() if p != "libc6-dev-mipsel-cross"]
    problems = closure_problems(system_files, packages)
    assert problems, "leaving libc6-dev-mipsel-cross out went unnoticed"
    assert all("libc6-dev-mipsel-cross" in p for p in problems), problems[:3]
    assert any("/usr/mipsel-linux-gnu/include/" in p for p in problems)
    assert any("libc.a" in p for p in problems)


def test_closure_follows_only_the_first_alternative() -> None:
    """A Recommends is not followed, and neither is a second alternative."""
    closure = install_closure(["gcc-mipsel-linux-gnu"])
    assert "gcc-12-mipsel-linux-gnu" in closure
    assert "libc6-dev-mipsel-cross" not in closure  # only a Recommends
