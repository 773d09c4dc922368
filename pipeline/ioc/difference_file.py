"""The feature differences ΔΦ_{d,k} = Φ_{d,k} − Φ_d of PI-IRL written block by block to a file, and read back
memory-mapped.

PI-IRL's likelihood sums over every ΔΦ at each of its optimiser's evaluations, so the fit needs all of them at
once; a study's are several hundred MB (D × K × F × 8 bytes). Mapped from a file, they are pages the kernel
reads in and drops as it needs (the page cache), not memory the process holds: a table read take by take
never has every take's Φ in memory. The bytes are :func:`~pipeline.ioc.feature_differences` of each block, so
those of the blocks' concatenation, and :meth:`DifferenceFile.magnitude` the bits of ``pi_irl``'s RMS of Φ over it.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.ioc.difference_scale import running_sum
from pipeline.ioc.pi_irl import feature_differences


class DifferenceFile:
    """ΔΦ of the demonstrations added in order (:meth:`add`, Φ (D, K+1, F) with sample 0 the demonstration),
    stored as raw float64 in a new file in ``folder``; :meth:`array` maps them, (D, K, F), once every block is in.
    The file is the caller's to remove (with its folder)."""

    def __init__(self, folder: str | Path) -> None:
        fd, name = tempfile.mkstemp(suffix=".f8", dir=folder)
        self.path = Path(name)
        self._file = os.fdopen(fd, "wb")  # kept open across add(), closed by array()
        self.demos = 0
        self._shape: tuple[int, int] | None = None
        self._value_squares: np.ndarray | None = None

    def add(self, phi: np.ndarray) -> None:
        """Append the differences of Φ (D, K+1, F), whose demonstrations come after those added before."""
        phi = np.asarray(phi, dtype=np.float64)
        if phi.ndim != 3 or phi.shape[1] < 2 or phi.shape[2] < 1:
            raise InputError(f"phi: expected shape (D, K+1, F) with K ≥ 1 samples, F ≥ 1 features, got {phi.shape}")
        if self._shape is not None and phi.shape[1:] != (self._shape[0] + 1, self._shape[1]):
            raise InputError(f"phi: blocks of {phi.shape[1:]} samples × features after {self._shape}")
        if not len(phi):
            return
        self._shape = (phi.shape[1] - 1, phi.shape[2])
        feature_differences(phi).tofile(self._file)
        # Σ Φ² row after row as numpy's mean over the whole array adds them: pi_irl's magnitude to the bit
        self._value_squares = running_sum(self._value_squares, phi.reshape(-1, phi.shape[2]) ** 2)
        self.demos += len(phi)

    def array(self) -> np.ndarray | None:
        """The differences (D, K, F), read-only and memory-mapped; None when no demonstration was added."""
        self._file.close()
        if self._shape is None:
            return None
        return np.memmap(self.path, dtype=np.float64, mode="r", shape=(self.demos, *self._shape))

    def magnitude(self) -> np.ndarray | None:
        """(F,) the RMS of Φ over every sample added (the demonstrations' included), as ``pi_irl`` computes it."""
        if self._value_squares is None or self._shape is None:
            return None
        return np.sqrt(self._value_squares / (self.demos * (self._shape[0] + 1)))
