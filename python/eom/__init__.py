"""Verified equation kernels for vehicle dynamics, from Python.

A :class:`Model` is a bundled generated kernel (``Model.bundled("freight_car_13dof")``)
or any ``.eom`` file compiled at run time (``Model.load("my.eom")``). Parameter sets
come from a dict of names, a TOML file or an array in ``param_names`` order; every
analysis validates them first with the kernel's own rules and raises ``ValueError`` with
its message. Matrices are numpy arrays; the analyses (modes, frequency response,
stability bands, studies, a Monte Carlo quantity) are the Rust ones the ``eom`` and
``freightcar`` tools run, on all cores where they are parallel.

>>> import eom
>>> car = eom.Model.bundled("freight_car_13dof")
>>> p = car.params("freightcar/data/loaded_100t.toml")          # doctest: +SKIP
>>> car.matrices(p).K.shape                                   # doctest: +SKIP
(13, 13)
"""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass
from typing import List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__all__ = ["Model", "Matrices", "Mode", "Band", "Crossing", "StabilityMap", "bundled_names"]
__version__: str = _native.__version__

ParamSource = Union[Mapping[str, float], str, "os.PathLike[str]", Sequence[float], np.ndarray]


def bundled_names() -> List[str]:
    """The names of the bundled models (``Model.bundled`` takes them)."""
    return list(_native.NativeModel.bundled_names())


@dataclass(frozen=True)
class Matrices:
    """M q'' + C q' + K q = B0 u + B1 u' at one parameter set (SI units of the model's
    coordinates and inputs)."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B0: np.ndarray
    B1: np.ndarray


@dataclass(frozen=True)
class Mode:
    """A damped mode: one of each complex-conjugate pair of roots, or a real root."""

    eigenvalue: complex
    frequency_hz: float
    damped_frequency_hz: float
    damping_ratio: float
    label: str


@dataclass(frozen=True)
class Crossing:
    """A root crossing the imaginary axis at ``speed`` (m/s)."""

    speed: float
    direction: str
    kind: str
    eigenvalue: complex
    frequency_hz: float
    body_share: float
    label: str


@dataclass(frozen=True)
class Band:
    """A speed range (m/s) in which the model is unstable; ``to`` is None when it does
    not close within the scan. ``cls`` is body hunting, truck hunting, oscillatory or
    divergence."""

    start: float
    to: Optional[float]
    cls: str
    frequency_hz: float


@dataclass(frozen=True)
class StabilityMap:
    """The result of a speed scan: its bands, every crossing, and the largest growth rate
    Re λ (1/s) of the roots that move at each grid speed."""

    bands: List[Band]
    crossings: List[Crossing]
    speeds: np.ndarray
    growth: np.ndarray


def _read(path: str) -> str:
    with open(path, encoding="utf-8") as fh:
        return fh.read()


def _band(row: Tuple[float, Optional[float], str, float]) -> Band:
    return Band(start=row[0], to=row[1], cls=row[2], frequency_hz=row[3])


class Model:
    """A model: its names and units, and its analyses at parameter values."""

    def __init__(self, native: "_native.NativeModel") -> None:
        self._m = native

    # ---- construction ---------------------------------------------------------------
    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "Model":
        """Compiles a ``.eom`` file at run time; a malformed model raises ``ValueError``
        with the located report (file:line:column and the fix)."""
        return cls(_native.NativeModel.load(os.fspath(path)))

    @classmethod
    def from_text(cls, text: str, file_name: str = "<text>.eom") -> "Model":
        """Compiles model text (``file_name`` names it in error reports)."""
        return cls(_native.NativeModel.from_text(file_name, text))

    @classmethod
    def bundled(cls, name: str) -> "Model":
        """A bundled generated kernel (see :func:`bundled_names`)."""
        return cls(_native.NativeModel.bundled(name))

    # ---- names ------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The model's name."""
        return self._m.name

    @property
    def param_names(self) -> List[str]:
        """Parameter names, in the order of a parameter array."""
        return list(self._m.param_names)

    @property
    def param_units(self) -> List[str]:
        """Parameter units as the model writes them."""
        return list(self._m.param_units)

    @property
    def coord_names(self) -> List[str]:
        """Coordinate names: the rows of the matrices."""
        return [c for c, _ in self._m.coords]

    @property
    def coord_units(self) -> List[str]:
        """Coordinate units (``m``, ``rad``)."""
        return [u for _, u in self._m.coords]

    @property
    def input_names(self) -> List[str]:
        """Input names: the columns of B0 and B1."""
        return list(self._m.inputs)

    @property
    def output_names(self) -> List[str]:
        """The model's ``output`` statements."""
        return [o for o, _ in self._m.outputs]

    def __repr__(self) -> str:
        return f"Model({self.name!r}: {len(self.coord_names)} coordinates, {len(self.param_names)} parameters, {len(self.input_names)} inputs)"

    # ---- parameters -------------------------------------------------------------------
    def params(self, source: ParamSource, base: Optional[Tuple["Model", Union[str, "os.PathLike[str]"]]] = None) -> np.ndarray:
        """A parameter array (``param_names`` order) from a dict of every parameter by
        name, a TOML file (a path), or a sequence of values. With ``base=(model, path)``
        the TOML file holds only this model's own parameters and the shared ones come from
        the base model's file (``creep.params("creep_loaded_100t.toml", base=(car,
        "loaded_100t.toml"))``). Unknown or missing names are ``KeyError``s naming them
        (``ValueError`` from a TOML file); a dict or array is validated by :meth:`validate`
        and by every analysis, a TOML file here."""
        names = self.param_names
        if base is not None:
            if not isinstance(source, (str, os.PathLike)):
                raise TypeError("a layered parameter set is read from a TOML file")
            base_model, base_path = base
            base_path, path = os.fspath(base_path), os.fspath(source)
            return np.array(self._m.values_from_toml_layered(base_model._m, _read(base_path), base_path, _read(path), path))
        if isinstance(source, Mapping):
            unknown = [k for k in source if k not in names]
            if unknown:
                hints = {k: difflib.get_close_matches(k, names, n=1) for k in unknown}
                shown = ", ".join(f"{k!r}" + (f" (did you mean {h[0]!r}?)" if h else "") for k, h in hints.items())
                raise KeyError(f"{self.name} has no parameter {shown}")
            missing = [n for n in names if n not in source]
            if missing:
                raise KeyError(f"missing parameters: {', '.join(missing)}")
            return np.array([float(source[n]) for n in names])
        if isinstance(source, (str, os.PathLike)):
            path = os.fspath(source)
            return np.array(self._m.values_from_toml(_read(path), path))
        values = np.asarray(source, dtype=float)
        if values.shape != (len(names),):
            raise ValueError(f"{self.name} takes {len(names)} parameter values, got shape {values.shape}")
        return values

    def validate(self, p: ParamSource) -> Optional[str]:
        """``None`` if the parameter set is valid, else the kernel's reason."""
        return self._m.validate(self._values(p))

    def _values(self, p: ParamSource) -> List[float]:
        return [float(x) for x in self.params(p)]

    # ---- analyses -----------------------------------------------------------------------
    def matrices(self, p: ParamSource) -> Matrices:
        """M, C, K (N×N) and B0, B1 (N×NU) at a validated parameter set."""
        n, nu = len(self.coord_names), len(self.input_names)
        m, c, k, b0, b1 = self._m.matrices(self._values(p))
        sq = lambda x: np.array(x, dtype=float).reshape(n, n)  # noqa: E731
        inp = lambda x: np.array(x, dtype=float).reshape(n, nu)  # noqa: E731
        return Matrices(M=sq(m), C=sq(c), K=sq(k), B0=inp(b0), B1=inp(b1))

    def modes(self, p: ParamSource) -> List[Mode]:
        """The damped modes, by frequency."""
        return [
            Mode(eigenvalue=complex(re, im), frequency_hz=f, damped_frequency_hz=fd, damping_ratio=z, label=label)
            for re, im, f, fd, z, label in self._m.modes(self._values(p))
        ]

    def frf(self, p: ParamSource, inputs: Sequence[str], rows: Sequence[str], frequencies_hz: Sequence[float]) -> np.ndarray:
        """H(j2πf) as a complex array of shape (len(rows), len(inputs), len(frequencies)):
        rows are coordinates or outputs, in their units per unit of the input."""
        pairs, h = self._m.frf(self._values(p), list(inputs), list(rows), [float(f) for f in frequencies_hz])
        out = np.empty((len(rows), len(inputs), len(frequencies_hz)), dtype=complex)
        for k, values in enumerate(h):
            out[k // len(inputs), k % len(inputs), :] = [complex(re, im) for re, im in values]
        return out

    def stability(
        self,
        p: ParamSource,
        speed: str,
        v_min: float = 0.0,
        v_max: float = 60.0,
        step: float = 0.5,
        tol: float = 0.01,
        body: Sequence[str] = (),
    ) -> StabilityMap:
        """Unstable bands over ``v_min..v_max`` m/s of the speed parameter ``speed``: the
        grid is bisected to ``tol`` at every change and each crossing polished. A band's
        class is body hunting when half its mode's kinetic energy is in ``body``."""
        bands, crossings, speeds, growth = self._m.stability(self._values(p), speed, v_min, v_max, step, tol, list(body))
        return StabilityMap(
            bands=[_band(b) for b in bands],
            crossings=[Crossing(s, d, k, complex(re, im), f, share, label) for s, d, k, re, im, f, share, label in crossings],
            speeds=np.array(speeds),
            growth=np.array(growth),
        )

    def study(self, sets: Union[np.ndarray, Sequence[Sequence[float]]], speed: str, v_min: float, v_max: float, body: Sequence[str] = ()) -> List[Union[List[Band], str]]:
        """The bands of many parameter sets (rows of ``sets``), in parallel: per set, its
        list of bands, or the reason it could not be analysed (a string)."""
        rows = [[float(x) for x in row] for row in np.asarray(sets, dtype=float)]
        out: List[Union[List[Band], str]] = []
        for bands, err in self._m.study(rows, speed, v_min, v_max, list(body)):
            out.append([_band(b) for b in bands] if err is None else err)
        return out

    def least_damping(self, sets: Union[np.ndarray, Sequence[Sequence[float]]]) -> np.ndarray:
        """The least damping ratio of each parameter set's damped modes (rigid-body roots
        left out), in parallel: a Monte Carlo's per-set quantity. Raises ``ValueError``
        naming the first set that is not valid (no NaN is returned)."""
        return self._least_damping_from(sets, 0)

    def _least_damping_from(self, sets: Union[np.ndarray, Sequence[Sequence[float]]], first: int) -> np.ndarray:
        """:meth:`least_damping` of rows numbered from ``first`` in error messages."""
        rows = [[float(x) for x in row] for row in np.asarray(sets, dtype=float)]
        out = np.empty(len(rows))
        for i, (z, err) in enumerate(self._m.least_damping(rows)):
            if err is not None:
                raise ValueError(f"parameter set {first + i}: {err}")
            out[i] = z
        return out

