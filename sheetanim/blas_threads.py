"""One BLAS thread for a process in which sheetanim runs numpy on several threads at once.

OpenBLAS's pthreads thread pool, as built into numpy's and scipy's wheels (0.3.31 here), is
not safe for concurrent callers: two Python threads each running a large product that
OpenBLAS splits over its own threads can wait for each other forever (seen in the GUI: the
preview's stroke thread and an export job both in skinning's ``einsum``, one spinning in
OpenBLAS's ``inner_thread``, the other blocked on a mutex in ``dgemm_thread_tt``). sheetanim's
threads already fill the cores, so one BLAS thread costs nothing and removes the deadlock.

The limit is left in place, not restored: restoring from one of several threads that each
set it would raise it again while another thread still computes.
"""

from __future__ import annotations


def one_blas_thread() -> None:
    """Limit every BLAS library loaded so far (numpy's, scipy's, OpenCV's) to one thread.

    Call before starting threads that run numpy. Libraries loaded later keep their default,
    so the modules that bring their own BLAS are imported first. About 0.5 ms.
    """
    import scipy.linalg  # noqa: F401  (loads scipy's OpenBLAS so the limit reaches it)
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")
