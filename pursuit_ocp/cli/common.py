"""What every console script shares: one-line usage errors and the bad-input exit code.

Only the modules of :mod:`pursuit_ocp.cli` print and exit (contract section 3:
0 ok, 1 margin violated or missed, 2 bad input or usage, 3 solver failed).
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["EXIT_BAD_INPUT", "OneLineParser", "fail"]

#: Exit code of every command for bad input or usage (one line on stderr).
EXIT_BAD_INPUT = 2


class OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line and exit 2, like every other bad input (every CLI uses it)."""

    def error(self, message):  # noqa: D401 - argparse's hook
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def fail(prog: str, message: str) -> int:
    """Print ``"<prog>: <message>"`` on stderr and return :data:`EXIT_BAD_INPUT`.

    Parameters
    ----------
    prog : str
        The command's name, e.g. ``'pursuit-solve'``.
    message : str
        One line: the file, the key path and what was expected.
    """
    print(f"{prog}: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT
