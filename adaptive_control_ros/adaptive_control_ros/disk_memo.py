"""An on-disk memo of start-up computations that need a costly import: the sampled-data limit's
smallest inertia (laws.sampled_data), whose Nelder-Mead refine needs scipy.optimize (0.35-0.6 s
of CPU to import; every controller process reaches it while it checks its gains). A process
that finds the result stored skips the import and the search.

A result is stored once per key, in ``__pycache__/disk_memo`` beside this file (as numba caches
the compiled kernels beside theirs): ``<kind>-<sha256>.npz`` of its arrays, exact bytes. The key
is the sha256 of the computation's whole input (the caller passes it: Pinocchio's serialisation
of the model and the arguments) and of the code version: the computation's source files and the
versions of numpy, scipy and pinocchio. An unreadable entry is recomputed; a directory that
cannot be written only costs the saving.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import pinocchio as pin
import scipy  # the package alone, for its version (numba's BLAS support loads scipy.linalg anyway)

MEMO_DIR = Path(__file__).resolve().parent / "__pycache__" / "disk_memo"


def _code_version(sources: Iterable[Path]) -> bytes:
    parts = [Path(s).read_bytes() for s in sources]
    parts += [v.encode() for v in (np.__version__, scipy.__version__, pin.__version__)]
    return b"\0".join(parts)


def memo(kind: str, key: Iterable[bytes | str], sources: Iterable[Path],
         compute: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """``compute()`` (a dict of arrays), or the result it gave for the same ``key`` and code
    (``sources`` and library versions) in an earlier process."""
    digest = hashlib.sha256(_code_version(sources))
    for part in key:
        digest.update(b"\0" + (part.encode() if isinstance(part, str) else bytes(part)))
    path = MEMO_DIR / f"{kind}-{digest.hexdigest()}.npz"
    try:
        with np.load(path, allow_pickle=False) as stored:
            return {name: stored[name] for name in stored.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
        pass
    result = compute()
    try:
        MEMO_DIR.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=MEMO_DIR, suffix=".tmp")
    except OSError:
        return result  # no writable directory: computed in every process
    try:
        with os.fdopen(fd, "wb") as out:
            np.savez(out, **result)
        os.replace(tmp, path)  # atomic: a concurrent reader never sees half an entry
    except OSError:
        Path(tmp).unlink(missing_ok=True)
    return result
