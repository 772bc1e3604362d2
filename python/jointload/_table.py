"""The container of `InverseDynamics.contributions_table`: pandas when present, else numpy.

The native method computes the (samples, columns) values; this only wraps them, so that
pandas stays optional (it is imported here, at call time, never by `import jointload`).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray


def tabulate(values: NDArray[np.float64], columns: Sequence[str]) -> Any:
    """A pandas DataFrame of `values` (N, K) with these K column names (index: the flat sample
    number, named "sample"); without pandas, a numpy structured array (N,) with one float64
    field per column. Neither copies `values`."""
    try:
        import pandas as pd  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        pd = None
    if pd is not None:
        frame = pd.DataFrame(values, columns=list(columns), copy=False)
        frame.index.name = "sample"
        return frame
    dtype = np.dtype([(name, np.float64) for name in columns])
    return np.ascontiguousarray(values).view(dtype).reshape(values.shape[0])
