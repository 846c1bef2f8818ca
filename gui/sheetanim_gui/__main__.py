"""``python -m sheetanim_gui``: the desktop application."""

import sys

from sheetanim_gui.app import main

sys.exit(main())
