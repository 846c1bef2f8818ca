import sys

from sheetanim_gui.app import main

sys.exit(main())
