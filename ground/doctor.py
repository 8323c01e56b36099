"""Check that this machine can build and test WNC, the way the build uses each tool.

``make doctor`` (and ``make setup`` at its end) runs this module with the system Python, before
or after the ``.venv`` exists, so it uses the standard library only and keeps to syntax that an
older interpreter can still parse: a machine with Python 3.9 must be told so in a sentence, not
with a SyntaxError.

Every check compiles, links or runs a small probe exactly as the build would (a header that
exists is not enough: the MIPS cross compiler without its C library still finds the host's
``/usr/include`` and fails later with an unrelated message). A failing check names the Debian
packages that provide the item and are not installed, and the command that installs them.

Output, one line per check::

    ok       host C compiler (gcc): compiles, links and runs a probe (ASan+UBSan too)
    MISSING  MIPS cross compiler with its C library: ...; install: apt-get install ... PKG

Exit status: 0 when every check passed, 1 otherwise, 2 for a usage error.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CHECKS", "Check", "Context", "Result", "format_result", "main", "run_checks"]

#: Python the product needs (tomllib, typing features of 3.11).
MIN_PYTHON = (3, 11)
#: Seconds a single probe may take (a compiler or an emulator that hangs is a failure).
PROBE_TIMEOUT_S = 60.0
#: Status words of the report, padded to one width so the lines align.
STATUS_OK = "ok"
STATUS_MISSING = "MISSING"
STATUS_BROKEN = "BROKEN"
STATUS_SKIPPED = "skipped"
_STATUS_WIDTH = 8

_C_PROBE = "#include <stdio.h>\n#include <string.h>\n#include <math.h>\n" \
    "int main(void) { char b[8]; memset(b, 0, sizeof b);\n" \
    "  printf(\"wnc-probe %d\\n\", (int)sqrt(16.0) + (int)strlen(b)); return 0; }\n"
_AVR_PROBE = "#include <avr/io.h>\n#include <util/crc16.h>\n#include <string.h>\n" \
    "int main(void) { uint16_t c = _crc_ccitt_update(0xFFFFu, (uint8_t)PINB);\n" \
    "  char b[4]; memset(b, (int)c, sizeof b); return b[0]; }\n"
_SIMAVR_PROBE = "#include <sim_avr.h>\n#include <sim_elf.h>\n#include <avr_uart.h>\n" \
    "int main(void) { avr_t *a = avr_make_mcu_by_name(\"atmega328p\"); return a ? 0 : 1; }\n"
_PY_PROBE = "#include <Python.h>\nint wnc_probe(void) { return PY_MAJOR_VERSION; }\n"


@dataclass
class Context:
    """What the checks need to know about the build (passed by the Makefile).

    Attributes
    ----------
    root : Path
        Repository root.
    cc : str
        Host C compiler command (``$(CC)`` of the Makefile).
    python : str
        The system Python the ``.venv`` is made from (``$(PYTHON)``).
    venv : Path
        The virtual environment.
    optiboot_dir : Path
        Debian's optiboot bootloader sources (arduino-core-avr).
    setup_only : bool
        True at the end of ``make setup``: the cffi extensions are built later by ``make
        build``, so their check is skipped instead of failing.
    workdir : Path
        Scratch folder for the probes.
    """

    root: Path
    cc: str
    python: str
    venv: Path
    optiboot_dir: Path
    setup_only: bool
    workdir: Path


@dataclass
class Result:
    """Outcome of one check.

    Attributes
    ----------
    name : str
        What was checked, as a user would name it.
    status : str
        One of ``STATUS_OK``, ``STATUS_MISSING``, ``STATUS_BROKEN``, ``STATUS_SKIPPED``.
    detail : str
        What was done (ok) or what is wrong (otherwise), one sentence.
    fix : str
        The command that repairs it (empty when ok or skipped).
    """

    name: str
    status: str
    detail: str
    fix: str = ""

    @property
    def ok(self) -> bool:
        """True unless the check failed (a skipped check is not a failure)."""
        return self.status in (STATUS_OK, STATUS_SKIPPED)


@dataclass(frozen=True)
class Check:
    """One item of the report.

    Attributes
    ----------
    name : str
        Shown in the report.
    packages : tuple of str
        Debian packages that provide the item (all of them must be installed).
    probe : callable
        Does the work the build does, in miniature: returns None when the item works, else
        a one-line description of the failure.
    ok_detail : str
        Shown after ``ok``.
    fix : str
        Command to repair it when the packages are installed but the probe still fails
        (default: reinstall the packages).
    setup_skips : bool
        Skipped at the end of ``make setup`` (the item is built by ``make build``).
    """

    name: str
    packages: tuple[str, ...]
    probe: Callable[[Context], str | None]
    ok_detail: str
    fix: str = ""
    setup_skips: bool = False


# ---------------------------------------------------------------------------------------------
# Probe helpers


class _BlockedError(Exception):
    """A probe cannot run because an earlier item failed (reported there, not twice)."""


def _run(cmd: Sequence[str], cwd: Path | None = None) -> str | None:
    """Run a command; None on success, else its first error line (or why it could not run)."""
    try:
        proc = subprocess.run(
            list(cmd), cwd=None if cwd is None else str(cwd), capture_output=True, text=True,
            timeout=PROBE_TIMEOUT_S, check=False,
        )
    except FileNotFoundError:
        return f"'{cmd[0]}' is not on PATH"
    except subprocess.TimeoutExpired:
        return f"'{cmd[0]}' did not finish within {PROBE_TIMEOUT_S:.0f} s"
    if proc.returncode == 0:
        return None
    lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln.lower()] or lines
    first = errors[0] if errors else f"exit status {proc.returncode}"
    return f"'{Path(cmd[0]).name}' failed: {first[:200]}"


def _output(cmd: Sequence[str]) -> tuple[str | None, str]:
    """Run a command; (error or None, stdout)."""
    try:
        proc = subprocess.run(
            list(cmd), capture_output=True, text=True, timeout=PROBE_TIMEOUT_S, check=False
        )
    except FileNotFoundError:
        return f"'{cmd[0]}' is not on PATH", ""
    except subprocess.TimeoutExpired:
        return f"'{cmd[0]}' did not finish within {PROBE_TIMEOUT_S:.0f} s", ""
    if proc.returncode != 0:
        msg = (proc.stderr or proc.stdout).strip().splitlines()
        return f"'{Path(cmd[0]).name}' failed: {(msg[0] if msg else proc.returncode)}", ""
    return None, proc.stdout


def _write(ctx: Context, name: str, text: str) -> Path:
    path = ctx.workdir / name
    path.write_text(text)
    return path


def _compile_and_run(ctx: Context, cc: Sequence[str], flags: Sequence[str], name: str,
                     runner: Sequence[str] = ()) -> str | None:
    """Compile and link the C probe, run it (through ``runner``), check its output."""
    src = _write(ctx, name + ".c", _C_PROBE)
    exe = ctx.workdir / name
    err = _run([*cc, *flags, str(src), "-lm", "-o", str(exe)])
    if err:
        return err
    err, out = _output([*runner, str(exe)])
    if err:
        return err
    if "wnc-probe 4" not in out:
        return f"the probe built by {cc[0]} printed {out.strip()[:60]!r}"
    return None


# ---------------------------------------------------------------------------------------------
# Probes


def _probe_python(ctx: Context) -> str | None:
    err, out = _output([ctx.python, "-c",
                        "import sys, ensurepip, venv; print('%d.%d' % sys.version_info[:2])"])
    if err:
        return f"{ctx.python} cannot make a virtual environment ({err})"
    major, minor = (int(v) for v in out.strip().split("."))
    if (major, minor) < MIN_PYTHON:
        return (f"{ctx.python} is Python {major}.{minor}; WNC needs "
                f"{MIN_PYTHON[0]}.{MIN_PYTHON[1]} or newer (tomllib)")
    return None


def _probe_python_headers(ctx: Context) -> str | None:
    err, include = _output([ctx.python, "-c",
                            "import sysconfig; print(sysconfig.get_paths()['include'])"])
    if err:
        return err
    src = _write(ctx, "py_probe.c", _PY_PROBE)
    return _run([*shlex.split(ctx.cc), f"-I{include.strip()}", "-c", str(src),
                 "-o", str(ctx.workdir / "py_probe.o")])


def _probe_host_cc(ctx: Context) -> str | None:
    cc = shlex.split(ctx.cc)
    return (_compile_and_run(ctx, cc, ["-std=c99", "-O1"], "host_probe")
            or _compile_and_run(ctx, cc, ["-std=c99", "-g", "-fsanitize=address,undefined",
                                          "-fno-sanitize-recover=all"], "host_san_probe"))


def _probe_pkg_config(ctx: Context) -> str | None:
    return _run(["pkg-config", "--version"])


def _probe_avr(ctx: Context) -> str | None:
    src = _write(ctx, "avr_probe.c", _AVR_PROBE)
    for mcu in ("atmega328p", "atmega2560"):
        err = _run(["avr-gcc", f"-mmcu={mcu}", "-Os", "-DF_CPU=16000000UL", str(src),
                    "-o", str(ctx.workdir / f"avr_probe_{mcu}.elf")])
        if err:
            return err
    return _run(["avr-objcopy", "-O", "ihex", str(ctx.workdir / "avr_probe_atmega328p.elf"),
                 str(ctx.workdir / "avr_probe.hex")])


def _mips_probe(ctx: Context) -> Path:
    return ctx.workdir / "mips_probe"


def _probe_mips(ctx: Context) -> str | None:
    src = _write(ctx, "mips_probe.c", _C_PROBE)
    return _run(["mipsel-linux-gnu-gcc", "-O2", "-static", str(src), "-lm",
                 "-o", str(_mips_probe(ctx))])


def _probe_qemu(ctx: Context) -> str | None:
    exe = _mips_probe(ctx)
    if not exe.exists() and _probe_mips(ctx):
        raise _BlockedError("not run: needs the MIPS cross compiler for its probe (see that line)")
    err, out = _output(["qemu-mipsel", str(exe)])
    if err:
        return err
    return None if "wnc-probe 4" in out else f"the MIPS probe printed {out.strip()[:60]!r}"


def _probe_simavr(ctx: Context) -> str | None:
    if shutil.which("simavr") is None:
        return "'simavr' is not on PATH"
    err, cflags = _output(["pkg-config", "--cflags", "simavr"])
    if err:
        return f"pkg-config does not know simavr ({err})"
    err, libs = _output(["pkg-config", "--libs", "simavr"])
    if err:
        return err
    src = _write(ctx, "simavr_probe.c", _SIMAVR_PROBE)
    return _run([*shlex.split(ctx.cc), "-std=gnu99", *shlex.split(cflags), str(src),
                 *shlex.split(libs), "-lelf", "-o", str(ctx.workdir / "simavr_probe")])


def _probe_avrdude(ctx: Context) -> str | None:
    if shutil.which("avrdude") is None:
        return "'avrdude' is not on PATH"
    # avrdude prints its usage and exits 1 for -?; that it ran and named itself is the check.
    try:
        proc = subprocess.run(["avrdude", "-?"], capture_output=True, text=True,
                              timeout=PROBE_TIMEOUT_S, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"avrdude does not run ({exc})"
    return None if "avrdude" in (proc.stdout + proc.stderr).lower() else "avrdude printed no usage"


def _probe_optiboot(ctx: Context) -> str | None:
    src = ctx.optiboot_dir / "optiboot.c"
    if not src.is_file():
        return f"{src} does not exist"
    return _run(["avr-gcc", "-mmcu=atmega328p", "-DF_CPU=16000000L", "-DBAUD_RATE=115200",
                 f"-I{ctx.optiboot_dir}", "-E", str(src), "-o", str(ctx.workdir / "optiboot.i")])


def _venv_python(ctx: Context) -> Path:
    return ctx.venv / "bin" / "python"


def _pinned(ctx: Context) -> dict[str, str]:
    pins: dict[str, str] = {}
    lock = ctx.root / "requirements.lock"
    for line in lock.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, ver = line.split("==", 1)
            pins[name.strip()] = ver.strip()
    return pins


def _probe_venv(ctx: Context) -> str | None:
    vpy = _venv_python(ctx)
    if not vpy.exists():
        return f"{ctx.venv} does not exist"
    pins = _pinned(ctx)
    code = ("import sys, json, importlib.metadata as m\n"
            "pins = json.loads(sys.argv[1]); bad = []\n"
            "for n, v in pins.items():\n"
            "    try:\n        got = m.version(n)\n"
            "    except m.PackageNotFoundError:\n        got = None\n"
            "    if got != v: bad.append('%s %s (pinned %s)' % (n, got or 'absent', v))\n"
            "print('; '.join(bad))\n")
    import json  # stdlib, local: only this probe needs it

    err, out = _output([str(vpy), "-c", code, json.dumps(pins)])
    if err:
        return f"{vpy} does not run ({err})"
    if out.strip():
        return f"packages differ from requirements.lock: {out.strip()[:160]}"
    return None


def _probe_extensions(ctx: Context) -> str | None:
    vpy = _venv_python(ctx)
    if not vpy.exists():
        return f"{ctx.venv} does not exist"
    cores = sorted((ctx.root / "ground" / "protocol").glob("_wnc_core*.so"))
    nodes = sorted((ctx.root / "emulator" / "node").glob("_app_*.so"))
    if not cores:
        return "ground/protocol/_wnc_core*.so is not built"
    if not nodes:
        return "emulator/node/_app_*.so are not built"
    mods = ["ground.protocol." + cores[0].name.split(".")[0]]
    mods += ["emulator.node." + p.name.split(".")[0] for p in nodes]
    code = "import importlib, sys\nfor m in sys.argv[1:]: importlib.import_module(m)\n"
    try:
        proc = subprocess.run([str(vpy), "-c", code, *mods], cwd=str(ctx.root),
                              capture_output=True, text=True, timeout=PROBE_TIMEOUT_S,
                              check=False)
    except subprocess.TimeoutExpired:
        return "importing the extensions did not finish"
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return f"an extension does not import: {last[:160]}"
    return None


CHECKS: tuple[Check, ...] = (
    Check("Python >= 3.11 with venv", ("python3", "python3-venv"), _probe_python,
          "makes virtual environments"),
    Check("Python headers for the cffi extensions", ("python3-dev",), _probe_python_headers,
          "compiles against Python.h"),
    Check("host C compiler", ("gcc", "libc6-dev"), _probe_host_cc,
          "compiles, links and runs a probe, with ASan+UBSan too"),
    Check("pkg-config", ("pkg-config",), _probe_pkg_config, "runs"),
    Check("AVR compiler with avr-libc", ("gcc-avr", "avr-libc", "binutils-avr"), _probe_avr,
          "links probes for atmega328p and atmega2560, writes Intel hex"),
    Check("MIPS cross compiler with its C library",
          ("gcc-mipsel-linux-gnu", "libc6-dev-mipsel-cross"), _probe_mips,
          "links a static MIPS32 probe against the MIPS C library"),
    Check("qemu-mipsel", ("qemu-user",), _probe_qemu, "runs the MIPS probe"),
    Check("simavr headers and library", ("simavr", "libsimavr-dev", "libelf-dev", "pkg-config"),
          _probe_simavr, "links a probe against libsimavr (pkg-config flags)"),
    Check("avrdude", ("avrdude",), _probe_avrdude, "runs"),
    Check("Arduino bootloader sources (optiboot)", ("arduino-core-avr",), _probe_optiboot,
          "optiboot.c preprocesses"),
    Check(".venv with the pinned Python packages", (), _probe_venv,
          "every package of requirements.lock at its pinned version", fix="make setup"),
    Check("cffi extensions (C core binding, host firmware nodes)", (), _probe_extensions,
          "import in the .venv", fix="make build", setup_skips=True),
)


# ---------------------------------------------------------------------------------------------
# Package status and the report


def installed_packages(names: Sequence[str]) -> dict[str, bool] | None:
    """Return {package: installed?} from dpkg, or None when this is not a dpkg system."""
    if shutil.which("dpkg-query") is None:
        return None
    status: dict[str, bool] = {}
    for name in names:
        proc = subprocess.run(["dpkg-query", "-W", "-f=${Status}", name],
                              capture_output=True, text=True, check=False)
        status[name] = proc.returncode == 0 and "install ok installed" in proc.stdout
    return status


def _install_cmd(packages: Sequence[str]) -> str:
    sudo = "" if os.geteuid() == 0 else "sudo "
    return f"{sudo}apt-get install --no-install-recommends {' '.join(packages)}"


def run_check(check: Check, ctx: Context,
              status_of: Callable[[Sequence[str]], dict[str, bool] | None]
              = installed_packages) -> Result:
    """Run one check and explain a failure by the packages that are not installed.

    Parameters
    ----------
    check : Check
        The item.
    ctx : Context
        Build facts.
    status_of : callable
        Package status look-up (dpkg by default; tests pass a fake).

    Returns
    -------
    Result
        Never raises for a failing probe: the failure is the result.
    """
    if ctx.setup_only and check.setup_skips:
        return Result(check.name, STATUS_SKIPPED, f"built later by `{check.fix}`")
    try:
        problem = check.probe(ctx)
    except _BlockedError as exc:
        return Result(check.name, STATUS_SKIPPED, str(exc))
    except (OSError, ValueError) as exc:  # a probe must not take the report down
        problem = f"the probe could not run ({exc})"
    if problem is None:
        return Result(check.name, STATUS_OK, check.ok_detail)
    status = status_of(check.packages) if check.packages else {}
    if status is None:
        return Result(check.name, STATUS_MISSING, problem,
                      f"install the equivalents of the Debian packages {' '.join(check.packages)}")
    missing = [p for p in check.packages if not status.get(p, False)]
    if missing:
        return Result(check.name, STATUS_MISSING,
                      f"{', '.join(missing)} not installed ({problem})", _install_cmd(missing))
    fix = check.fix or _install_cmd(["--reinstall", *check.packages])
    return Result(check.name, STATUS_BROKEN, problem, fix)


def format_result(result: Result) -> str:
    """One report line: status, name, detail, and the fix for a failure.

    Parameters
    ----------
    result : Result
        Outcome of one check.

    Returns
    -------
    str
        ``STATUS  name: detail[; fix: command]``, without a newline.
    """
    line = f"{result.status:<{_STATUS_WIDTH}} {result.name}: {result.detail}"
    if result.fix:
        line += f"; fix: {result.fix}"
    return line


def run_checks(ctx: Context, checks: Sequence[Check] = CHECKS) -> list[Result]:
    """Run every check in order (later probes reuse the scratch files of earlier ones).

    Parameters
    ----------
    ctx : Context
        Build facts and the scratch folder.
    checks : sequence of Check
        The items (default: all of :data:`CHECKS`).

    Returns
    -------
    list of Result
        One per check, in order.
    """
    return [run_check(c, ctx) for c in checks]


def main(argv: Sequence[str] | None = None) -> int:
    """Command line of ``make doctor``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when every check passed, 1 otherwise.
    """
    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(prog="make doctor", description=__doc__.splitlines()[0])
    ap.add_argument("--cc", default=os.environ.get("CC", "gcc"), help="host C compiler")
    ap.add_argument("--python", default=sys.executable, help="system Python for the .venv")
    ap.add_argument("--venv", type=Path, default=root / ".venv")
    ap.add_argument("--optiboot-dir", type=Path,
                    default=Path("/usr/share/arduino/hardware/arduino/avr/bootloaders/optiboot"))
    ap.add_argument("--setup", action="store_true",
                    help="end of make setup: skip what make build makes; print failures only")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="wnc-doctor-") as tmp:
        ctx = Context(root=root, cc=args.cc, python=args.python, venv=args.venv,
                      optiboot_dir=args.optiboot_dir, setup_only=args.setup, workdir=Path(tmp))
        results = run_checks(ctx)
    failed = [r for r in results if not r.ok]
    for r in results:
        if not args.setup or not r.ok:
            print(format_result(r))
    if failed:
        print(f"doctor: {len(failed)} of {len(results)} checks failed; run the fix commands "
              "above, then `make setup` again", file=sys.stderr)
        return 1
    if args.setup:
        print(f"doctor: all {len(results)} checks ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
