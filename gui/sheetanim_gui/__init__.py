"""sheetanim's desktop application (PySide6).

The model sheet, its skeleton, strokes and colours, a motion preview and export, on top of the same
library API as the ``sheetanim`` command. Start it with ``sheetanim-gui``.
"""

__version__ = "0.1.0"
