"""one_blas_thread: every BLAS library loaded by then runs on one thread."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def test_every_loaded_blas_library_runs_on_one_thread():
    # A fresh interpreter: the limit is process-wide and stays, so other tests keep theirs.
    script = textwrap.dedent("""
        import numpy, scipy.spatial, cv2
        from threadpoolctl import threadpool_info
        from sheetanim.blas_threads import one_blas_thread
        one_blas_thread()
        blas = [i for i in threadpool_info() if i["user_api"] == "blas"]
        print(len(blas), sorted({i["num_threads"] for i in blas}))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert int(out[0]) >= 2  # numpy's and scipy's own OpenBLAS at least
    assert out[1:] == ["[1]"]

