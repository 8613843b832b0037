"""Studies that outgrow one machine: the same per-set analyses on a Dask cluster.

Rows of a parameter array are cut into chunks; each chunk is one task that builds the
model on its worker (from a bundled name or the model's text, both picklable, cached per
worker process) and runs the Rust analysis on the chunk, itself parallel on the worker's
cores. Results come back in the order of the rows, equal to a local run's (the same
code on the same values).

>>> from dask.distributed import Client                      # doctest: +SKIP
>>> client = Client("tcp://scheduler:8786")                  # or LocalCluster()  # doctest: +SKIP
>>> z = eom.distributed.least_damping(client, ("bundled", "freight_car_13dof_creep"), sets)  # doctest: +SKIP
"""

from __future__ import annotations

import functools
from typing import Any, List, Sequence, Tuple, Union

import numpy as np

from . import Band, Model

#: How a worker gets its model: ("bundled", name), ("text", eom_text) or ("file", path on
#: every worker).
ModelSpec = Tuple[str, str]


@functools.lru_cache(maxsize=8)
def _model(spec: ModelSpec) -> Model:
    kind, value = spec
    if kind == "bundled":
        return Model.bundled(value)
    if kind == "text":
        return Model.from_text(value)
    if kind == "file":
        return Model.load(value)
    raise ValueError(f"a model spec is ('bundled', name), ('text', eom_text) or ('file', path), not {spec!r}")


def _chunks(sets: np.ndarray, chunk: int) -> List[np.ndarray]:
    if chunk < 1:
        raise ValueError(f"chunk must be at least 1, got {chunk}")
    return [sets[i : i + chunk] for i in range(0, len(sets), chunk)]


def _least_damping_chunk(spec: ModelSpec, rows: np.ndarray, first: int) -> np.ndarray:
    return _model(spec)._least_damping_from(rows, first)


def _study_chunk(spec: ModelSpec, rows: np.ndarray, speed: str, v_min: float, v_max: float, body: Sequence[str]) -> List[Union[List[Band], str]]:
    return _model(spec).study(rows, speed, v_min, v_max, body)


def least_damping(client: Any, spec: ModelSpec, sets: Union[np.ndarray, Sequence[Sequence[float]]], chunk: int = 5000) -> np.ndarray:
    """:meth:`eom.Model.least_damping` of every row of ``sets``, chunked over the cluster
    of ``client`` (a ``dask.distributed.Client``). Raises ``ValueError`` naming an invalid
    set by its row in ``sets``, as the local call does."""
    sets = np.asarray(sets, dtype=float)
    parts = _chunks(sets, chunk)
    firsts = [i * chunk for i in range(len(parts))]
    # Scattered first: the chunks travel to the workers as data, not inside the task graph.
    futures = client.map(_least_damping_chunk, [spec] * len(parts), client.scatter(parts), firsts, pure=False)
    parts = client.gather(futures)
    return np.concatenate(parts) if parts else np.empty(0)


def study(
    client: Any,
    spec: ModelSpec,
    sets: Union[np.ndarray, Sequence[Sequence[float]]],
    speed: str,
    v_min: float,
    v_max: float,
    body: Sequence[str] = (),
    chunk: int = 64,
) -> List[Union[List[Band], str]]:
    """:meth:`eom.Model.study` of every row of ``sets`` over the cluster, in row order."""
    sets = np.asarray(sets, dtype=float)
    parts = _chunks(sets, chunk)
    futures = client.map(_study_chunk, [spec] * len(parts), client.scatter(parts), [speed] * len(parts), [v_min] * len(parts), [v_max] * len(parts), [list(body)] * len(parts), pure=False)
    out: List[Union[List[Band], str]] = []
    for part in client.gather(futures):
        out.extend(part)
    return out
