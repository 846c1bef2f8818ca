"""sheetanim: turn a character model sheet and a motion into hand-drawn 2D animation."""

from sheetanim.errors import InputError, SheetanimError

__all__ = ["InputError", "SheetanimError", "__version__"]
__version__ = "0.1.0"
