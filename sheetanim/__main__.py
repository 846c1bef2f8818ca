import sys

from sheetanim.cli import main

sys.exit(main())
