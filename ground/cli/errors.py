"""One error style for every `wnc` command.

* ``error: <one sentence naming the option and the accepted range>`` on stderr, nothing else;
* exit status 2 for a usage error (a bad option, file or combination), 1 for a failure at run
  time (a design that does not converge, a board that does not answer);
* with ``--json`` also ``{"error": {"message": ..., "exit_code": ...}}`` on stdout, so a script
  that parses stdout learns why;
* never a traceback, unless ``wnc --debug ...`` (then unexpected exceptions propagate).

Commands raise :func:`fail` (or let :class:`typer.BadParameter` and other click usage errors
through); :class:`WncGroup`, the root command class of ``wnc``, turns all of them, and any
unexpected exception, into that form. Usage from a command module::

    from ground.cli.errors import fail

    if not path.is_file():
        raise fail(f"--controller {path}: no such file")
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any

import typer
from typer.core import TyperGroup

__all__ = ["CliError", "WncGroup", "fail", "report"]

#: Exit status of a usage error (bad option, input file or combination).
USAGE = 2
#: Exit status of a failure at run time.
RUNTIME = 1


class CliError(Exception):
    """An error a user can act on: ``message`` is one sentence, ``exit_code`` 2 or 1.

    Parameters
    ----------
    message : str
        One sentence naming the problem (the option and the accepted range for usage errors).
    exit_code : int
        :data:`USAGE` (2) or :data:`RUNTIME` (1).
    """

    def __init__(self, message: str, exit_code: int = USAGE) -> None:
        super().__init__(message)
        self.message = message
        self.exit_code = exit_code


def fail(message: str, code: int = USAGE) -> CliError:
    """The exception to raise for a user-facing error (``raise fail("--tau must be ...")``).

    Parameters
    ----------
    message : str
        One sentence; the leading ``error: `` is added when it is printed.
    code : int
        Exit status: 2 usage, 1 run time.

    Returns
    -------
    CliError
    """
    return CliError(message, code)


def _one_line(message: str) -> str:
    lines = [line.strip() for line in str(message).strip().splitlines() if line.strip()]
    return "; ".join(lines) or "unknown error"


def report(message: str, code: int, as_json: bool) -> None:
    """Print an error in the one style (stderr line, and the JSON object with ``--json``).

    Parameters
    ----------
    message : str
        The sentence (newlines are joined with ``; ``).
    code : int
        Exit status it will end with.
    as_json : bool
        Also write ``{"error": {"message", "exit_code"}}`` on stdout.
    """
    text = _one_line(message)
    if as_json:
        sys.stdout.write(json.dumps({"error": {"message": text, "exit_code": code}}) + "\n")
        sys.stdout.flush()
    sys.stderr.write(f"error: {text}\n")
    sys.stderr.flush()


def _click_message(exc: typer.TyperException) -> str:
    """Click's usage message in lower-case first letter, without its trailing period."""
    text = _one_line(exc.format_message()).rstrip(".")
    return text[:1].lower() + text[1:]


class WncGroup(TyperGroup):
    """Root command class of ``wnc``: every error ends in :func:`report` and an exit status.

    ``--debug`` anywhere on the command line is removed before parsing and lets unexpected
    exceptions (programming errors) propagate with their traceback.
    """

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        """Run the command line; see the class docstring for the error handling.

        Parameters
        ----------
        args : sequence of str, optional
            Arguments (default ``sys.argv[1:]``).
        prog_name : str, optional
            Program name shown in usage messages.
        complete_var : str, optional
            Environment variable of the shell completion.
        standalone_mode : bool
            Exit the process with the status (``True``) or return it.
        **extra
            Passed on to click's ``make_context``.

        Returns
        -------
        int
            The exit status, when ``standalone_mode`` is false.
        """
        argv = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in argv
        argv = [a for a in argv if a != "--debug"]
        as_json = "--json" in argv
        code = 0
        try:
            rv = super().main(
                args=argv,
                prog_name=prog_name,
                complete_var=complete_var,
                standalone_mode=False,
                **extra,
            )
            code = rv if isinstance(rv, int) and not isinstance(rv, bool) else 0
        except CliError as exc:
            report(exc.message, exc.exit_code, as_json)
            code = exc.exit_code
        except typer.TyperException as exc:  # click's usage errors (bad option, missing value)
            code = int(getattr(exc, "exit_code", USAGE) or USAGE)
            report(_click_message(exc), code, as_json)
        except typer.Abort:
            report("aborted", RUNTIME, as_json)
            code = RUNTIME
        except Exception as exc:  # the one place that turns a programming error into a sentence
            if debug:
                raise
            report(
                f"{_one_line(str(exc)) or type(exc).__name__} ({type(exc).__name__}; "
                "`wnc --debug ...` shows the traceback)",
                RUNTIME,
                as_json,
            )
            code = RUNTIME
        if not standalone_mode:
            return code
        sys.exit(code)
