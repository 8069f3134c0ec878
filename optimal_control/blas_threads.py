"""One BLAS thread for the small dense algebra of a control step (threadpoolctl).

The real-time iterations (:mod:`optimal_control.rti`, :mod:`optimal_control.boxqp`) multiply and
factorise matrices of a few hundred rows. At that size OpenBLAS's second thread costs more than it
gains, and waking it after the simulator has run between two control instants stalls the step:
measured on the 2-core VM at N = 50, 7.7 ms median and 123 ms at the 99th percentile with the
default two threads against 5.3 ms and 9.3 ms with one. :class:`SingleBlasThread` sets every
loaded BLAS library (numpy's and scipy's OpenBLAS) to one thread for the duration of a ``with``
block and restores the previous counts, at about 2 µs a library (``threadpoolctl``'s own
context manager takes about 40 µs).
"""
from __future__ import annotations


class SingleBlasThread:
    """``with SingleBlasThread():`` one BLAS thread inside the block (module docstring)."""

    def __init__(self):
        import scipy.linalg.lapack  # noqa: F401 — load scipy's BLAS too, so that it is controlled
        from threadpoolctl import ThreadpoolController

        self._libs = [lib for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas"]
        self._saved: list[int] = []

    def __enter__(self):
        self._saved = [lib.num_threads for lib in self._libs]
        for lib, n in zip(self._libs, self._saved):
            if n != 1:
                lib.set_num_threads(1)
        return self

    def __exit__(self, *exc):
        for lib, n in zip(self._libs, self._saved):
            if n != 1:
                lib.set_num_threads(n)
        return False


__all__ = ["SingleBlasThread"]
