import subprocess
import sys

import pytest
from sheetanim_gui.app import main

from sheetanim import __version__


def test_version_answers_without_opening_a_window(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"sheetanim-gui {__version__}"


def test_both_commands_answer_version():
    for module in ("sheetanim.cli", "sheetanim_gui.app"):
        code = f"import sys; from {module} import main; sys.exit(main(['--version']))"
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 0 and __version__ in done.stdout, done.stderr
