"""Project error types.

Every piece of bad input is refused at function entry with an :class:`InputError` that names
the argument, the file and line where the problem lies (when there is one), and what was
expected, so a user can fix the input without reading a traceback.
"""

from __future__ import annotations

from os import PathLike


class SheetanimError(Exception):
    """Base class of every error sheetanim raises on purpose."""


class InputError(SheetanimError, ValueError):
    """Bad input: an argument, a file or a line in a file that is not what was expected.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    argument : str, optional
        Name of the offending argument.
    path : str or PathLike, optional
        File the bad input came from.
    line : int, optional
        1-based line number within ``path``.
    """

    def __init__(
        self,
        message: str,
        *,
        argument: str | None = None,
        path: str | PathLike | None = None,
        line: int | None = None,
    ) -> None:
        self.message = message
        self.argument = argument
        self.path = None if path is None else str(path)
        self.line = line
        super().__init__(self._format())

    def _format(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path if self.line is None else f"{self.path}, line {self.line}"
            where += ": "
        arg = f"{self.argument}: " if self.argument else ""
        return f"{where}{arg}{self.message}"
