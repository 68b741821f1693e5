"""Work arrays carved out of one preallocated buffer (the compiled steps allocate nothing):
``take_vector`` and ``take_matrix`` return a view of ``work[start:]`` and the index after it."""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def take_vector(work, start, size):
    """The vector work[start:start + size] and the index after it (work arrays carved out of
    one preallocated buffer: no allocation in a step)."""
    return work[start:start + size], start + size


@njit(cache=True)
def take_matrix(work, start, rows, cols):
    """The rows x cols matrix laid out in work[start:] and the index after it."""
    stop = start + rows * cols
    return work[start:stop].reshape((rows, cols)), stop


