"""sheetanim: turn a character model sheet and a motion into hand-drawn 2D animation.

The pipeline is the one of the SheetAnim paper:

    Heena Gupta and Parag Chaudhuri. "SheetAnim - From Model Sheets to 2D Hand-drawn
    Character Animation". In Proceedings of GRAPP 2018 (VISIGRAPP 2018), SciTePress, 2018.

The modules cite its sections and equations as "SheetAnim 5.2" or "SheetAnim section 5.2":
section 4 is mesh-sketch registration (4.1 pose matching, 4.2 shape fitting;
:mod:`sheetanim.registration`), 5 animation generation (5.1 mesh boundary curves,
:mod:`sheetanim.render`; 5.2 synthesis in the given stroke style, :mod:`sheetanim.strokes`;
5.3 colour and other details, :mod:`sheetanim.appearance`), 6 enhancing the animation
(6.1 temporal smoothing, 6.2 skeleton editing).
"""

from sheetanim.errors import InputError, SheetanimError

__all__ = ["InputError", "SheetanimError", "__version__"]
__version__ = "0.1.0"
