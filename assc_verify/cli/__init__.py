"""Command line: ``assc-verify report | crosscheck | trajectory | simulate | stability | robustness | audit | ...``.

A thin layer over the library: :mod:`~assc_verify.cli.parser` reads the arguments, one module of
:mod:`~assc_verify.cli.commands` per command resolves its inputs and calls the library, and
:mod:`~assc_verify.cli.format` prints the result as text or JSON; :mod:`~assc_verify.cli.app` runs a command
and turns what goes wrong into one line and an exit code.  No module here computes or chooses an engine.

Exit codes (:mod:`~assc_verify.cli.exits`): 0 success (and, for ``crosscheck``, agreement), 1 a check that
ran and found a disagreement, 2 bad input (one line on stderr), 70 an internal error (one line;
``ASSC_VERIFY_DEBUG=1`` shows the traceback), 74 the output cannot be written (a full disk, a closed standard
output), 130 interrupted, 141 standard output closed by its reader (``| head``: quietly, as other tools do),
143 terminated (SIGTERM).
"""

from assc_verify.cli.app import main

__all__ = ["main"]
