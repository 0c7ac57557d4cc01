"""Running a command: the arguments parsed, the command run, and whatever goes wrong turned into one line on
stderr and an exit code (:mod:`assc_verify.cli.exits`); SIGTERM stops a command as Ctrl-C does."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from assc_verify import interrupt
from assc_verify.cli.commands import (
    audit,
    claims,
    codegen,
    crosscheck,
    experiment,
    make_urdf,
    report,
    robots,
    robustness,
    simulate,
    stability,
    trajectory,
    validate_params,
)
from assc_verify.cli.exits import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_PIPE,
    EXIT_TERMINATED,
)
from assc_verify.cli.format import one_line
from assc_verify.cli.parser import build_parser, cli_option, refuse_empty_paths
from assc_verify.errors import AsscError, OptionError, Terminated

COMMANDS: dict[str, ModuleType] = {
    "report": report,
    "crosscheck": crosscheck,
    "trajectory": trajectory,
    "simulate": simulate,
    "experiment": experiment,
    "codegen": codegen,
    "stability": stability,
    "audit": audit,
    "validate-params": validate_params,
    "robustness": robustness,
    "claims": claims,
    "robots": robots,
    "make-urdf": make_urdf,
}
"""Command name -> the module that runs it (``run(args) -> exit code``)."""


def stdout_to_devnull() -> None:
    """After a failed write, point fd 1 at /dev/null so that the interpreter's final flush stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - nothing more to do
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``assc-verify`` console script."""
    if sys.stderr is None:  # started with standard error closed (2>&-): print() would send its lines to stdout
        sys.stderr = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115 - for the life of the process
    if sys.stdout is None:  # started with standard output closed (>&-): every result would be lost
        print("assc-verify: error: standard output is closed; nothing could be printed", file=sys.stderr)
        return EXIT_OUTPUT
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # bad arguments (one line, exit 2) or --help (exit 0)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    command = args.command or "assc-verify"
    restore = on_sigterm_raise()
    shown_warning = warnings.showwarning

    def one_line_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
        if issubclass(category, UserWarning) and category.__module__.startswith("assc_verify"):
            print(f"assc-verify {command}: warning: {one_line(str(message))}", file=sys.stderr)
        else:
            shown_warning(message, category, *_, **__)

    warnings.showwarning = one_line_warning
    quiet = bool(getattr(args, "quiet", False))
    stop_listening = announce_compilations() if not quiet else (lambda: None)
    interrupt.reset()
    restore_sigint = interrupt.interrupt_on_sigint()
    json_only = bool(getattr(args, "json", False))
    if json_only:  # stdout holds the JSON alone: anything else printed there (a user's print) goes to stderr
        from assc_verify.cli import format as fmt

        fmt.RESULTS.append(sys.stdout)
        sys.stdout = sys.stderr
    try:
        try:
            code = _run(parser, args)
        finally:
            if json_only:
                sys.stdout = fmt.RESULTS.pop()
        sys.stdout.flush()
        if interrupt.signalled():  # a Ctrl-C that a library swallowed on the way (CasADi, a solver): still a stop
            return _stopped(command)
        return code
    except BrokenPipeError:
        stdout_to_devnull()
        return EXIT_PIPE
    except AsscError as exc:
        if interrupt.signalled():  # what a signal's interrupt turned into on its way up
            return _stopped(command)
        if isinstance(exc, OptionError):
            exc = exc.renamed(cli_option(parser, command, exc.option))
        print(f"assc-verify {command}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # Terminated (SIGTERM) among them
        if not interrupt.genuine(exc):  # raised by code, not by a signal: a user's law, candidate or module
            what = f"raised {type(exc).__name__}"
            print(f"assc-verify {command}: error: {_raised_by(exc, what)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        return _stopped(command)
    except SystemExit as exc:  # the commands return their codes: a sys.exit() below them is a user's code's
        what = f"called sys.exit({exc.code!r})"
        print(f"assc-verify {command}: error: {_raised_by(exc, what)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        if interrupt.signalled():
            return _stopped(command)
        stdout_to_devnull()
        print(f"assc-verify {command}: error: cannot write: {one_line(exc)}", file=sys.stderr)
        return EXIT_OUTPUT
    except Exception as exc:  # noqa: BLE001 - one line instead of a traceback, which a debug switch shows
        if interrupt.signalled():  # CasADi turns a KeyboardInterrupt in its calls into NotImplementedError
            return _stopped(command)
        if os.environ.get("ASSC_VERIFY_DEBUG"):
            raise
        print(
            f"assc-verify {command}: internal error: {exc.__class__.__name__}: {one_line(exc)[:300]} "
            "(ASSC_VERIFY_DEBUG=1 shows the traceback; please report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        restore()
        restore_sigint()
        stop_listening()
        warnings.showwarning = shown_warning


def _stopped(command: str) -> int:
    """One line and the documented exit for a stop the user asked for: 143 after SIGTERM, else 130."""
    if interrupt.signalled(signal.SIGTERM):
        print(f"assc-verify {command}: terminated (SIGTERM)", file=sys.stderr)
        return EXIT_TERMINATED
    print(f"assc-verify {command}: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


def _raised_by(exc: BaseException, what: str) -> str:
    """'FILE:LINE what (not a signal): ...': where the exception was raised, the deepest frame outside the
    library (a user's file), for an exception that user code chose instead of the command's own exit."""
    import traceback

    import assc_verify

    library = str(Path(assc_verify.__file__).resolve().parent)
    frames = traceback.extract_tb(exc.__traceback__)
    theirs = [f for f in frames if not str(Path(f.filename).resolve()).startswith(library)]
    where = f"{theirs[-1].filename}:{theirs[-1].lineno}" if theirs else (
        f"{frames[-1].filename}:{frames[-1].lineno}" if frames else "code"
    )  # fmt: skip
    return f"{where} {what}, which is not the command's to decide (no signal arrived): a user's code, stopped"


def announce_compilations() -> Callable[[], None]:
    """A line on stderr before each long compilation (a first use of a large closed loop), with its estimate."""
    from assc_verify.compiled import on_compile

    def say(name: str, size: int, seconds: float, folder: Path) -> None:
        if seconds >= 5.0:
            print(
                f"compiling {name} ({size / 1e6:.1f} MB of C, first use): about {seconds:.0f} s on a 2-core machine; "
                f"cached afterwards in {folder}",
                file=sys.stderr,
                flush=True,
            )

    return on_compile(say)


def on_sigterm_raise() -> Callable[[], None]:
    """SIGTERM raises :class:`Terminated` in this process while a command runs, so that it cleans up as after
    Ctrl-C (workers stopped, staging folders removed); returns what restores the previous handler.

    A process forked meanwhile (a worker) inherits the handler; there it does what SIGTERM does by default.
    """
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    me = os.getpid()

    def handler(signum: int, frame: Any) -> None:
        if os.getpid() != me:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        interrupt.note(signum)
        raise Terminated()

    # The handler raises in whatever the main thread runs; inside a garbage-collector callback or a __del__
    # (a library's, Dask's among them) Python swallows the exception ("Exception ignored in ...") and the
    # command would run on.  Such a swallowed Terminated is delivered again 10 ms later, from a timer thread (a
    # signal raised from here would be handled here, and swallowed again), once the callback has returned.
    previous_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        if isinstance(info.exc_value, Terminated):
            again = threading.Timer(0.01, os.kill, (me, signal.SIGTERM))
            again.daemon = True
            again.start()
            return
        previous_hook(info)

    previous = signal.signal(signal.SIGTERM, handler)
    sys.unraisablehook = unraisable

    def restore() -> None:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = previous_hook

    return restore


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    if args.version:
        from assc_verify import __version__

        print(f"assc-verify {__version__}")
        return EXIT_OK
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    refuse_empty_paths(args)
    if not getattr(args, "part", None):
        return COMMANDS[args.command].run(args)
    # the user's own claims join every part of the library that reads the registry, for this command only (main()
    # may be called again in the same process: a notebook, a test session)
    from assc_verify.claims.registry import load_part, register_part, unregister_part, user_parts
    from assc_verify.errors import OptionError

    before = user_parts()
    seen: dict[str, str] = {}
    try:
        for spec in args.part:
            name = load_part(spec).name
            if name in seen:  # the second would replace the first without a word
                raise OptionError("--part", spec, f"declares the part {name!r}, as {seen[name]} does: give each once")
            seen[name] = spec
        return COMMANDS[args.command].run(args)
    finally:
        for name in set(user_parts()) - set(before):
            unregister_part(name)
        for part in before.values():
            register_part(part)
