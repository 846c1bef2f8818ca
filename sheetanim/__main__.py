"""``python -m sheetanim``: the ``sheetanim`` command."""

import sys

from sheetanim.cli import main

sys.exit(main())
