"""Derive the cffi ``cdef`` of the binding from the C core's public headers.

Hand-maintained cdefs drift from the headers silently; this module instead runs the C
preprocessor over ``firmware/core/wnc_*.h`` (with the same include paths and defines as the
extension build), keeps only the declarations that come from those headers, parses them with
pycparser (the C parser cffi itself uses) and prints them back as a cdef:

* typedefs, enums and structs are emitted with all their fields — cffi's API mode then checks
  every field offset and the struct size against the real header at compile time;
* ``static inline`` function definitions become plain prototypes (callable through API mode);
* the ``WNC_STATIC_ASSERT`` typedefs are dropped (they carry no API);
* object-like integer macros named ``WNC_*`` become ``#define NAME ...`` (value read at compile
  time by cffi).

Why hand-written: cffi has no header importer (its docs recommend exactly this: preprocess and
trim), and pycparser cannot parse system headers, so only the core's own declarations are parsed,
with the standard integer types pre-declared.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

from pycparser import c_ast, c_generator, c_parser

__all__ = ["cdef_from_headers", "host_cc", "install_extension", "integer_macros",
           "preprocess_core_headers"]  # fmt: skip

# Types cffi knows natively; declared for pycparser only, never emitted.
_BUILTIN_TYPES = (
    "int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t", "int64_t", "uint64_t",
    "size_t", "ssize_t", "intptr_t", "uintptr_t",
)  # fmt: skip
_LINEMARKER = re.compile(r'^# (\d+) "([^"]*)"')
_OBJECT_MACRO = re.compile(r"^#define (WNC_\w+) (.+)$")
_INTEGER_EXPR = re.compile(r"^[\w\s()+\-*/<>|&~^]+$")


def host_cc() -> list[str]:
    """Host C compiler command: ``$CC`` (the Makefile exports it), else ``gcc``."""
    return shlex.split(os.environ.get("CC") or "gcc")


def install_extension(built: Path, package_dir: Path) -> Path:
    """Install a compiled extension into ``package_dir`` by rename, never by overwriting.

    A running process has the old extension mapped, and writing into that file in place crashes
    it (SIGSEGV in whatever C call comes next).

    Parameters
    ----------
    built : pathlib.Path
        The extension as ``FFI.compile`` wrote it.
    package_dir : pathlib.Path
        Folder of the package the extension belongs to.

    Returns
    -------
    pathlib.Path
        Path of the installed extension.
    """
    import shutil

    target = package_dir / built.name
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    shutil.copy2(built, tmp)
    os.replace(tmp, target)
    return target


def _run_cpp(headers: Sequence[Path], include_dirs: Sequence[Path], flags: Sequence[str]) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "all_headers.c"
        src.write_text("".join(f'#include "{h.resolve()}"\n' for h in headers))
        cmd = [*host_cc(), "-E", "-std=c99", *flags, *(f"-I{d}" for d in include_dirs), str(src)]
        return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def preprocess_core_headers(
    headers: Sequence[Path], include_dirs: Sequence[Path], flags: Sequence[str] = ()
) -> str:
    """Preprocess ``headers`` and keep only the lines that come from files in their directory.

    Parameters
    ----------
    headers : sequence of pathlib.Path
        Public headers of the core (all in one directory).
    include_dirs : sequence of pathlib.Path
        ``-I`` directories (the core, the generated MAVLink headers).
    flags : sequence of str
        Extra preprocessor flags (``-D...``), the same as the extension build.

    Returns
    -------
    str
        Preprocessed C declarations from the core's headers only.
    """
    core_dir = str(Path(headers[0]).resolve().parent)
    keep = False
    out: list[str] = []
    for line in _run_cpp(headers, include_dirs, flags).splitlines():
        marker = _LINEMARKER.match(line)
        if marker:
            path = marker.group(2)
            keep = str(Path(path).resolve().parent) == core_dir if path[:1] != "<" else False
            continue
        if keep and line.strip():
            out.append(line)
    return "\n".join(out) + "\n"


def integer_macros(
    headers: Sequence[Path], include_dirs: Sequence[Path], flags: Sequence[str] = ()
) -> list[str]:
    """Names of the object-like ``WNC_*`` macros with an integer-expression value.

    Parameters
    ----------
    headers, include_dirs, flags
        As for :func:`preprocess_core_headers`.

    Returns
    -------
    list of str
        Macro names, sorted (function-like, empty and string macros excluded).
    """
    names = []
    for line in _run_cpp(headers, include_dirs, ["-dM", *flags]).splitlines():
        m = _OBJECT_MACRO.match(line)
        if m and _INTEGER_EXPR.match(m.group(2)) and not m.group(2).strip().startswith("WNC_H"):
            names.append(m.group(1))
    return sorted(names)


class _ToCdef(c_generator.CGenerator):
    """Prints declarations; turns function definitions into prototypes."""

    def visit_FuncDef(self, n: c_ast.FuncDef) -> str:
        decl = n.decl
        decl.storage = [s for s in decl.storage if s != "static"]
        decl.funcspec = [s for s in decl.funcspec if s != "inline"]
        return self.visit(decl) + ";\n"


def cdef_from_headers(
    headers: Sequence[Path], include_dirs: Sequence[Path], flags: Sequence[str] = ()
) -> str:
    """The cdef of the core's public API, derived from its headers.

    Parameters
    ----------
    headers, include_dirs, flags
        As for :func:`preprocess_core_headers`.

    Returns
    -------
    str
        Text for ``cffi.FFI.cdef``.
    """
    text = preprocess_core_headers(headers, include_dirs, flags)
    preamble = "".join(f"typedef int {t};\n" for t in _BUILTIN_TYPES)
    ast = c_parser.CParser().parse(preamble + text, filename="<wnc headers>")
    gen = _ToCdef()
    parts = []
    for node in ast.ext[len(_BUILTIN_TYPES) :]:
        if isinstance(node, c_ast.Typedef) and node.name.startswith("wnc_static_assert_"):
            continue
        if isinstance(node, c_ast.FuncDef):
            parts.append(gen.visit(node))
        else:
            parts.append(gen.visit(node) + ";\n")
    macros = integer_macros(headers, include_dirs, flags)
    parts.extend(f"#define {name} ...\n" for name in macros)
    return "".join(parts)
