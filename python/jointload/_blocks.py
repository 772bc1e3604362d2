"""One block of samples through a chain's batched method: what `jointload.xarray` calls once
for numpy-backed inputs (`run`) and what each dask task calls on its chunk (`run_block`).

It imports nothing but numpy, so that a dask worker that runs it needs only jointload (and
dask) installed, not xarray.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from jointload._jointload import Chain

# What to take from the result: an attribute, or a method and its keyword arguments.
Fetch = tuple[str, "Mapping[str, Any] | None"]


def broadcast_batch(arrays: Sequence[np.ndarray], core_ndims: Sequence[int]) -> list[np.ndarray]:
    """The arrays with their leading (batch) axes broadcast to one shape.

    `xarray.apply_ufunc` puts the batch dimensions first and the per-sample ones last, but an
    input that lacks a batch dimension comes with fewer (or size-1) leading axes; the chain's
    methods want every input with theta's batch shape. Arrays that already have it are
    passed as they are (no copy).
    """
    leading = [a.shape[: a.ndim - k] for a, k in zip(arrays, core_ndims)]
    batch = np.broadcast_shapes(*leading)
    return [
        a if lead == batch else np.broadcast_to(a, batch + a.shape[a.ndim - k :])
        for a, k, lead in zip(arrays, core_ndims, leading)
    ]


def run(
    *arrays: np.ndarray,
    chain: Chain,
    method: str,
    names: Sequence[str],
    core_ndims: Sequence[int],
    options: Mapping[str, Any],
    fetch: Sequence[Fetch],
) -> Any:
    """`chain.<method>(**inputs, **options)` on one block, and the outputs `fetch` names (see
    `take`).

    `arrays` are the block's inputs, named by `names`, each with `core_ndims` per-sample axes
    last. Returns one array, or a tuple of them when `fetch` names several.
    """
    given = dict(zip(names, broadcast_batch(arrays, core_ndims)))
    result = getattr(chain, method)(**given, **options)
    out = tuple(take(result, method, name, kw) for name, kw in fetch)
    return out[0] if len(out) == 1 else out


def run_block(*blocks: Any, **kwargs: Any) -> Any:
    """`run` on one dask task's inputs: each per-sample axis comes as a list of its one block
    (dask's ``concatenate=False``), unwrapped here without a copy."""
    arrays = []
    for block in blocks:
        while isinstance(block, list):
            if len(block) != 1:
                raise ValueError(f"expected one block along each per-sample axis, found {len(block)}")
            block = block[0]
        arrays.append(block)
    return run(*arrays, **kwargs)


def take(result: Any, method: str, name: str, kw: Mapping[str, Any] | None) -> Any:
    """One output of a method's result: the result itself when `name` is the method's own
    name (`moment_arms` returns the array), else its attribute `name`, called with `kw` when
    it is a method."""
    if name == method:
        return result
    value = getattr(result, name)
    return value if kw is None else value(**kw)
