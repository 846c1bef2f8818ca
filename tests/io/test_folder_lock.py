"""The folder lock: a live holder named and refused, a dead one's lock taken over."""

import os
import signal
import subprocess
import sys

import pytest

from sheetanim.errors import InputError
from sheetanim.io.folder_lock import LOCK_NAME, folder_lock

HOLD = ("import sys, time\n"
        "from sheetanim.io.folder_lock import folder_lock\n"
        "with folder_lock(sys.argv[1]):\n"
        "    print('held', flush=True)\n"
        "    time.sleep(60)\n")


def test_a_live_holder_is_named_and_a_dead_ones_lock_is_taken_over(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match=f"process {holder.pid} .*is using this folder"):
            with folder_lock(tmp_path):
                pass
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    # Killed without clean-up: its lock file stays, naming it, but nobody holds it.
    assert (tmp_path / LOCK_NAME).read_text().split()[0] == str(holder.pid)
    with folder_lock(tmp_path) as path:
        assert path.read_text().split()[0] == str(os.getpid())
    assert not (tmp_path / LOCK_NAME).exists()


def test_one_process_cannot_hold_a_folder_twice(tmp_path):
    with folder_lock(tmp_path), pytest.raises(InputError, match=f"process {os.getpid()}"):
        with folder_lock(tmp_path):
            pass
    with folder_lock(tmp_path):  # released: free again
        pass


def test_an_unreadable_holder_record_still_refuses(tmp_path):
    with folder_lock(tmp_path) as path:
        path.write_text("²\n")  # not a pid: no process named
        with pytest.raises(InputError, match="another process is using"):
            with folder_lock(tmp_path):
                pass
