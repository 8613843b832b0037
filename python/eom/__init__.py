"""Verified equation kernels for vehicle dynamics, from Python.

A :class:`Model` is a bundled generated kernel (``Model.bundled("freight_car_13dof")``)
or any ``.eom`` file compiled at run time (``Model.load("my.eom")``). Parameter sets
come from a dict of names, a TOML file or an array in ``param_names`` order; every
analysis validates them once with the kernel's own rules and raises ``ValueError`` with
its message. Results are numpy arrays made in Rust (no Python object per element); the
analyses — matrices and their exact parameter derivatives, static deflection, undamped
and damped modes, frequency, time and track responses, stability bands, studies, design
optimisation, a Monte Carlo quantity — are the Rust ones the ``eom`` and ``freightcar``
tools run, with the same defaults, on all cores where they are parallel; a model loaded
from a file or text exports to Rust, C and FMI as ``eom export`` does.

>>> import eom
>>> car = eom.Model.bundled("freight_car_13dof")
>>> p = car.params("freightcar/data/loaded_100t.toml")          # doctest: +SKIP
>>> car.matrices(p).K.shape                                   # doctest: +SKIP
(13, 13)
"""

from __future__ import annotations

import difflib
import enum
import os
from dataclasses import dataclass, field, fields
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Type, TypeVar, Union

import numpy as np

from . import _native

__all__ = [
    "Model",
    "Direction",
    "RootKind",
    "BandClass",
    "CycleKind",
    "Bound",
    "ConstraintState",
    "DesignVariable",
    "ConstraintRow",
    "SCAN_DEFAULTS",
    "Matrices",
    "Mode",
    "UndampedModes",
    "Static",
    "TimeResponse",
    "Friction",
    "DescribingResponse",
    "TrackResponse",
    "Band",
    "Crossing",
    "StabilityMap",
    "QuasiBand",
    "QuasiMap",
    "LimitCycle",
    "LimitCycles",
    "Optimum",
    "bundled_names",
]
__version__: str = _native.__version__

#: The speed scan every analysis takes when not told otherwise, the same numbers as the
#: ``eom`` tool's defaults (one constant in the Rust library: ``ScanSpec::DEFAULT``).
SCAN_DEFAULTS = _native.SCAN_DEFAULTS
_V_MIN, _V_MAX, _STEP, _TOL = SCAN_DEFAULTS.v_min, SCAN_DEFAULTS.v_max, SCAN_DEFAULTS.step, SCAN_DEFAULTS.tol


class Direction(str, enum.Enum):
    """Which way a root crosses the imaginary axis as the speed rises (compares equal to
    its value, the word the tools print)."""

    DESTABILISING = "destabilising"
    STABILISING = "stabilising"


class RootKind(str, enum.Enum):
    """How a root crosses: a complex pair, or a real root through zero."""

    OSCILLATORY = "oscillatory"
    REAL = "real"


class BandClass(str, enum.Enum):
    """What kind of instability a band is."""

    BODY_HUNTING = "body hunting"
    TRUCK_HUNTING = "truck hunting"
    OSCILLATORY = "oscillatory"
    DIVERGENCE = "divergence"


class CycleKind(str, enum.Enum):
    """A limit cycle where the growth rate rises through zero with speed (onset), or falls (end)."""

    ONSET = "onset"
    END = "end"


class Bound(str, enum.Enum):
    """The bound a design variable sits at."""

    LOWER = "lower"
    UPPER = "upper"


class ConstraintState(str, enum.Enum):
    """A constraint at the optimum: beyond its limit, at it, or neither."""

    VIOLATED = "violated"
    ACTIVE = "active"
    INACTIVE = "inactive"


def _enum(cls: Type[enum.Enum], native: Any) -> Any:
    """The Python enumeration member of a native one (None stays None)."""
    return None if native is None else cls(native.value)


_T = TypeVar("_T")


def _record(record: Type[_T], native: Any, /, **given: Any) -> _T:
    """A dataclass (or named tuple) from a native record, field by field by name
    (``given`` overrides): nothing is read by position."""
    names = getattr(record, "_fields", None) or [f.name for f in fields(record)]  # type: ignore[arg-type]
    return record(**{name: given[name] if name in given else getattr(native, name) for name in names})

ParamSource = Union[Mapping[str, float], str, "os.PathLike[str]", Sequence[float], np.ndarray]


def bundled_names() -> List[str]:
    """The names of the bundled models (``Model.bundled`` takes them)."""
    return list(_native.NativeModel.bundled_names())


def _frequencies(freqs: Union[float, Sequence[float], np.ndarray]) -> List[float]:
    """Frequencies in Hz as a list: one number is one frequency; anything but a number or a
    1-D sequence of numbers is named (``float(np.float64)`` in a loop said "'numpy.float64'
    object is not iterable")."""
    try:
        a = np.asarray(freqs, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"frequencies are numbers in Hz, one or a 1-D sequence; got {freqs!r} ({e})") from None
    if a.ndim > 1:
        raise ValueError(f"frequencies are numbers in Hz, one or a 1-D sequence; got an array of shape {a.shape}")
    return [float(f) for f in a.reshape(-1)]


def _name_list(names: Union[str, Sequence[str]]) -> List[str]:
    """A list of names, where one name given as a plain string is one name: ``body="psi"``
    means ``["psi"]``, not the letters ``p``, ``s``, ``i``."""
    return [names] if isinstance(names, str) else [str(n) for n in names]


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
class UndampedModes:
    """Undamped natural modes, lowest first: frequencies (Hz, negative for a negative
    stiffness eigenvalue), M-normalised shapes (one row per mode) and labels."""

    frequency_hz: np.ndarray
    shapes: np.ndarray
    labels: List[str]


@dataclass(frozen=True)
class Static:
    """The steady load Q0 of the model's ``load`` statements and the static deflection
    K q = Q0, per coordinate."""

    load: np.ndarray
    deflection: np.ndarray


@dataclass(frozen=True)
class TimeResponse:
    """A time history from rest: times (s), coordinates, rates and accelerations (one row
    per time), and the model's outputs y = C_q q + C_v q' + C_a q'' + D u (one row per time)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    outputs: np.ndarray


@dataclass(frozen=True)
class Friction:
    """The model's Coulomb friction elements: each one's label (its sliding combination),
    magnitude F (N or N*m) and the rows dq = dDelta/dq (NF x N) and du = dDelta/du (NF x NU);
    element k adds -F[k]*sgn(dq[k].q' + du[k].u')*dq[k] to the generalized forces."""

    labels: List[str]
    magnitude: np.ndarray
    dq: np.ndarray
    du: np.ndarray


@dataclass(frozen=True)
class DescribingResponse:
    """The describing-function (harmonically linearised) response to a sine of
    ``amplitude`` in ``input``: ``h`` per unit of the amplitude (rows x frequencies,
    complex), and per friction element (rows, in ``labels`` order) and frequency whether it
    slips, the amplitude of its sliding combination (0 when stuck) and of its force (4F/pi
    slipping, the holding force stuck)."""

    input: str
    amplitude: float
    frequencies_hz: np.ndarray
    h: np.ndarray
    labels: List[str]
    slipping: np.ndarray
    relative_amplitude: np.ndarray
    force_amplitude: np.ndarray


@dataclass(frozen=True)
class TrackResponse:
    """Responses of every output to an FRA track class at one speed: RMS per output and
    one-sided PSDs ((unit)²/Hz, one row per output) on the frequency grid."""

    outputs: List[str]
    frequencies_hz: np.ndarray
    rms: np.ndarray
    psd: np.ndarray


class DesignVariable(NamedTuple):
    """A design variable of :meth:`Model.optimize`: its bounds, base and optimum values,
    d(speed)/d(variable) at the optimum, and the bound it sits at there (``None``: inside).
    A named tuple: its fields read by name, or in this order by position."""

    name: str
    lower: float
    upper: float
    base: float
    optimum: float
    d_speed: float
    at_bound: Optional[Bound]


class ConstraintRow(NamedTuple):
    """A constraint of :meth:`Model.optimize`: its limit and sense (``at_least``: the value
    must be at least the limit), its value at the base design and at the optimum, and its
    state there. A named tuple, as :class:`DesignVariable`."""

    name: str
    unit: str
    limit: float
    at_least: bool
    base: float
    optimum: float
    state: ConstraintState


@dataclass(frozen=True)
class Optimum:
    """What :meth:`Model.optimize` found: the hunting speeds (m/s; ``None``: stable to the
    top of the scan) at the base design and at the optimum, the class of the optimum's
    first band, feasibility, the design variables, the constraints, the cost evaluations,
    and the optimum's full parameter array — the report ``eom optimize`` prints."""

    objective: str
    base_speed: Optional[float]
    optimum_speed: Optional[float]
    band: Optional[BandClass]
    feasible: bool
    design: List[DesignVariable]
    constraints: List[ConstraintRow]
    evaluations: int
    params: np.ndarray


@dataclass(frozen=True)
class Crossing:
    """A root crossing the imaginary axis at ``speed`` (m/s)."""

    speed: float
    direction: Direction
    kind: RootKind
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
    cls: BandClass
    frequency_hz: float


@dataclass(frozen=True)
class StabilityMap:
    """The result of a speed scan: its bands, every crossing, and the largest growth rate
    Re λ (1/s) of the roots that move at each grid speed."""

    bands: List[Band]
    crossings: List[Crossing]
    speeds: np.ndarray
    growth: np.ndarray


@dataclass(frozen=True)
class QuasiBand:
    """A speed range (m/s) in which an oscillation of the stated amplitude grows (``start``
    None: already at the lowest speed; ``to`` None: still at the highest), the frequency
    of its mode at the onset and the friction elements locked in it."""

    start: Optional[float]
    to: Optional[float]
    frequency_hz: float
    locked: List[str]


@dataclass(frozen=True)
class QuasiMap:
    """Stability with friction harmonically linearised at ``amplitude`` of ``of``: its
    bands, the largest growth rate (1/s, -inf where no mode moves ``of``) at each grid
    speed, and ``(speed, why)`` for each mode that could not be followed to its friction
    (left out of the growth rates)."""

    amplitude: float
    of: str
    bands: List[QuasiBand]
    speeds: np.ndarray
    growth: np.ndarray
    unresolved: List[Tuple[float, str]]


@dataclass(frozen=True)
class LimitCycle:
    """One limit cycle: ``amplitude`` of the reference coordinate at ``speed`` (m/s),
    ``frequency`` (Hz), ``kind`` ("onset": the growth rate rises through zero with speed;
    "end": it falls), ``stable`` (the growth rate falls as the amplitude grows; None if
    unknown), on branch ``branch``. ``laws_in_mode``: each law of a coordinate other than
    the reference, solved with the mode, as parameter → (its coordinate's amplitude in
    the mode, its value there)."""

    branch: int
    amplitude: float
    speed: float
    frequency: float
    kind: CycleKind
    stable: Optional[bool]
    laws_in_mode: Dict[str, Tuple[float, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class LimitCycles:
    """The bifurcation diagram: the linear critical speed (the laws at rest, friction
    omitted; None if stable over the scan), every limit cycle by branch, the nonlinear
    critical speed (the lowest cycle; None if none) and ``(amplitude, speed, why)`` for
    each mode that could not be followed."""

    of: str
    amplitudes: List[float]
    linear_critical: Optional[float]
    cycles: List[LimitCycle]
    unresolved: List[Tuple[float, float, str]]

    @property
    def nonlinear_critical(self) -> Optional[LimitCycle]:
        """The limit cycle of lowest speed."""
        return min(self.cycles, key=lambda c: c.speed) if self.cycles else None


def _read(path: str) -> str:
    """A parameter file's text, read no further than the limit the Rust side keeps (a
    path such as ``/dev/zero`` is refused, not read until memory runs out)."""
    limit = _native.MAX_SOURCE_BYTES
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"{path}: cannot read: it is larger than {limit >> 20} MiB, the most a model or parameter file may hold")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: cannot read: it is not UTF-8 text (byte {e.start} is not)") from None


def _band(native: Any) -> Band:
    return _record(Band, native, cls=_enum(BandClass, native.cls))


def _crossing(native: Any) -> Crossing:
    return _record(Crossing, native, direction=_enum(Direction, native.direction), kind=_enum(RootKind, native.kind))


class Model:
    """A model: its names and units, and its analyses at parameter values."""

    def __init__(self, native: "_native.NativeModel") -> None:
        self._m = native
        # The names never change: read once (each read from the native model builds a list).
        self._param_names = list(native.param_names)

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
        return list(self._param_names)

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
        names = self._param_names
        if base is not None:
            if not isinstance(source, (str, os.PathLike)):
                raise TypeError("a layered parameter set is read from a TOML file")
            base_model, base_path = base
            base_path, path = os.fspath(base_path), os.fspath(source)
            return self._m.values_from_toml_layered(base_model._m, _read(base_path), base_path, _read(path), path)
        if isinstance(source, Mapping):
            named = [k for k in source if not isinstance(k, str)]
            if named:
                raise TypeError(f"a parameter set maps parameter names (strings) to values; got the key {named[0]!r} ({type(named[0]).__name__})")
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
            return self._m.values_from_toml(_read(path), path)
        values = np.asarray(source, dtype=float)
        if values.shape != (len(names),):
            raise ValueError(f"{self.name} takes {len(names)} parameter values, got shape {values.shape}")
        return values

    def validate(self, p: ParamSource) -> Optional[str]:
        """``None`` if the parameter set is valid, else the kernel's reason."""
        return self._m.validate(self._array(p))

    # ---- analyses -----------------------------------------------------------------------
    def matrices(self, p: ParamSource) -> Matrices:
        """M, C, K (N×N) and B0, B1 (N×NU) at a validated parameter set."""
        return _record(Matrices, self._m.matrices(self._array(p)))

    def matrices_many(self, sets: Union[np.ndarray, Sequence[Sequence[float]]]) -> Matrices:
        """:meth:`matrices` of each row of ``sets`` (parameter arrays), stacked on a first
        axis: ``M`` is S×N×N, ``B0`` S×N×NU, built on Rust buffers in one call (a Monte
        Carlo loop's matrices without a Python call per set). Raises ``ValueError`` naming
        the first set that is not valid."""
        return _record(Matrices, self._m.matrices_many(self._rows(sets)))

    def derivative(self, p: ParamSource, param: str) -> Matrices:
        """The exact derivatives ∂M/∂p, ∂C/∂p, ∂K/∂p, ∂B0/∂p, ∂B1/∂p of parameter ``param``."""
        return _record(Matrices, self._m.derivative(self._array(p), param))

    def static(self, p: ParamSource) -> Static:
        """The static deflection under the model's steady loads (``load`` statements)."""
        return _record(Static, self._m.statics(self._array(p)))

    def modes(self, p: ParamSource) -> List[Mode]:
        """The damped modes, by frequency."""
        return [_record(Mode, m) for m in self._m.modes(self._array(p))]

    def undamped_modes(self, p: ParamSource) -> UndampedModes:
        """The undamped natural modes (Cholesky of M and a symmetric eigenproblem)."""
        return _record(UndampedModes, self._m.undamped_modes(self._array(p)))

    def frf(self, p: ParamSource, inputs: Union[str, Sequence[str]], rows: Union[str, Sequence[str]], frequencies_hz: Union[float, Sequence[float]]) -> np.ndarray:
        """H(j2πf) as a complex array of shape (len(rows), len(inputs), len(frequencies)):
        rows are coordinates or outputs, in their units per unit of the input. Linear: a
        model's friction elements are omitted (``describing_frf`` gives their describing
        function)."""
        return self._m.frf(self._array(p), _name_list(inputs), _name_list(rows), _frequencies(frequencies_hz))

    def friction(self, p: ParamSource) -> Friction:
        """The friction elements at a parameter set (none for most models)."""
        return _record(Friction, self._m.friction(self._array(p)))

    def describing_frf(self, p: ParamSource, input: str, amplitude: float, rows: Union[str, Sequence[str]], frequencies_hz: Union[float, Sequence[float]]) -> DescribingResponse:
        """The response to ``amplitude``*sin(2*pi*f*t) in ``input`` with every friction element
        replaced by its describing function (as ``eom frf --amplitude``): c_eq = 4F/(pi*w*X) at
        its own relative amplitude X, solved self-consistently; stuck elements are rigid."""
        freqs = _frequencies(frequencies_hz)
        names = _name_list(rows)
        r = self._m.describing_frf(self._array(p), input, float(amplitude), names, freqs)
        labels = self.friction(p).labels
        return _record(DescribingResponse, r, input=input, amplitude=float(amplitude), frequencies_hz=np.asarray(freqs, dtype=float), labels=labels)

    def time(
        self,
        p: ParamSource,
        signal: str = "step",
        input: Optional[str] = None,
        amplitude: float = 1.0,
        rise: float = 0.01,
        frequency: float = 1.0,
        speed: float = 10.0,
        depth: float = 0.010,
        length: float = 2.0,
        wheels: Optional[str] = None,
        duration: float = 2.0,
        dt: float = 0.001,
        every: int = 1,
        initial: Optional[Mapping[str, float]] = None,
        laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]] = None,
    ) -> TimeResponse:
        """The time response from rest (Newmark average acceleration; friction elements
        stick-slip exact, as ``eom time``) to a half-cosine
        ``"step"`` of ``amplitude`` over ``rise`` s or a ``"sine"`` at ``frequency`` Hz in one
        input (default: the first), or to a dipped rail ``"joint"`` of ``depth`` m over
        ``length`` m passed at ``speed`` m/s under ``wheels`` (``"z1@0:left,z2@0:right,…"``,
        as ``eom time --wheels``). Every ``every``-th step and the last are kept (memory
        follows the kept steps; at most 2e7 values). ``signal="free"``: no input, the free
        motion from the displacement ``initial`` (by coordinate name); each amplitude law
        (``laws`` as for :meth:`limit_cycles`, read from ``p`` when it is a TOML file) by
        its instantaneous law. The defaults are ``eom time``'s."""
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"every is a whole number of steps, at least 1; got {every!r}")
        if initial is not None and not isinstance(initial, Mapping):
            raise TypeError(f"initial is a mapping of coordinate names to displacements, e.g. {{'x': 0.01}}; got {initial!r}")
        rows = self._law_rows(p, laws)
        start = [(str(k), float(x)) for k, x in (initial or {}).items()]
        r = self._m.time(self._array(p), signal, input, amplitude, rise, frequency, (speed, depth, length), wheels, duration, dt, int(every), start, rows)
        return _record(TimeResponse, r)

    def track(self, p: ParamSource, wheels: str, track_class: int = 4, speed: float = 20.0, frequencies_hz: Optional[Sequence[float]] = None) -> TrackResponse:
        """The response of every output to FRA track class ``track_class`` at ``speed`` m/s
        under ``wheels`` (as ``eom track --wheels``); default grid 400 points from 0.2 to
        30 Hz, log-spaced, as ``eom track``'s. Friction elements are statistically
        linearised (c = sqrt(2/pi)*F/sigma_v, iterated to consistency), as there."""
        freqs = np.geomspace(0.2, 30.0, 400) if frequencies_hz is None else np.asarray(_frequencies(frequencies_hz))
        r = self._m.track(self._array(p), wheels, track_class, speed, [float(f) for f in freqs])
        return _record(TrackResponse, r, outputs=self.output_names, frequencies_hz=np.asarray(freqs))

    def stability(
        self,
        p: ParamSource,
        speed: Optional[str] = None,
        v_min: float = _V_MIN,
        v_max: float = _V_MAX,
        step: float = _STEP,
        tol: float = _TOL,
        body: Union[str, Sequence[str]] = (),
    ) -> StabilityMap:
        """Unstable bands over ``v_min..v_max`` m/s of the speed parameter ``speed`` (default:
        the model's only parameter in m/s): the grid is bisected to ``tol`` at every change
        and each crossing polished. A band's class is body hunting when half its mode's
        kinetic energy is in ``body``. The defaults are ``eom stability``'s; ``v_min = 0`` is
        refused only by a model that divides by the speed."""
        r = self._m.stability(self._array(p), speed, v_min, v_max, step, tol, _name_list(body))
        return _record(StabilityMap, r, bands=[_band(b) for b in r.bands], crossings=[_crossing(c) for c in r.crossings])

    def quasi_stability(
        self,
        p: ParamSource,
        of: str,
        amplitude: float,
        speed: Optional[str] = None,
        v_min: float = _V_MIN,
        v_max: float = _V_MAX,
        step: float = _STEP,
        tol: float = _TOL,
        laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]] = None,
    ) -> QuasiMap:
        """Where an oscillation of ``amplitude`` (m or rad) in coordinate ``of`` grows,
        each friction element replaced by its describing function 4F/(pi w X) at its
        relative amplitude X in the mode and each amplitude-dependent parameter (``laws``,
        else those of a TOML ``p``) at its table's value (``eom stability --amplitude A
        --of COORD``)."""
        r = self._m.quasi_stability(self._array(p), speed, of, amplitude, v_min, v_max, step, tol, self._law_rows(p, laws))
        return _record(QuasiMap, r, bands=[_record(QuasiBand, b) for b in r.bands], unresolved=[(u.speed, u.why) for u in r.unresolved])

    def laws(
        self, source: Union[str, "os.PathLike[str]"], base: Optional[Tuple["Model", Union[str, "os.PathLike[str]"]]] = None
    ) -> Dict[str, Tuple[str, List[Tuple[float, float]]]]:
        """The amplitude-dependent parameters of a TOML parameter file (a parameter given
        as a table: ``[lambda]`` with ``of``, ``unit``, ``interpolation``, ``table``), by
        name: ``(coordinate, [(amplitude, value)])``. ``base`` as for :meth:`params`."""
        path = os.fspath(source)
        if base is not None:
            base_model, base_path = base
            base_path = os.fspath(base_path)
            rows = self._m.laws_from_toml_layered(base_model._m, _read(base_path), base_path, _read(path), path)
        else:
            rows = self._m.laws_from_toml(_read(path), path)
        return {name: (of, [(a, v) for a, v in table]) for name, of, table in rows}

    def limit_cycles(
        self,
        p: ParamSource,
        amplitudes: Sequence[float],
        of: Optional[str] = None,
        laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]] = None,
        speed: Optional[str] = None,
        v_min: float = _V_MIN,
        v_max: float = _V_MAX,
        step: float = _STEP,
        tol: float = _TOL,
    ) -> LimitCycles:
        """The bifurcation diagram at ``amplitudes`` (increasing, > 0) of coordinate ``of``
        (default: the laws' coordinate): friction elements at their describing functions,
        each amplitude-dependent parameter at its table value (``eom stability
        --amplitudes``). ``laws`` by parameter name: ``(coordinate, [(amplitude, value)])``
        (read from ``p`` when it is a TOML file and ``laws`` is not given)."""
        rows = self._law_rows(p, laws)
        amps = [float(a) for a in amplitudes]
        r = self._m.limit_cycles(self._array(p), rows, of, amps, speed, v_min, v_max, step, tol)
        cycles = [
            _record(LimitCycle, c, kind=_enum(CycleKind, c.kind), laws_in_mode={m.parameter: (m.amplitude, m.value) for m in c.laws_in_mode})
            for c in r.cycles
        ]
        return _record(LimitCycles, r, cycles=cycles, unresolved=[(u.amplitude, u.speed, u.why) for u in r.unresolved])

    def study(
        self,
        sets: Union[np.ndarray, Sequence[Sequence[float]]],
        speed: Optional[str] = None,
        v_min: float = _V_MIN,
        v_max: float = _V_MAX,
        body: Union[str, Sequence[str]] = (),
    ) -> List[Union[List[Band], str]]:
        """The bands of many parameter sets (rows of ``sets``), in parallel: per set, its
        list of bands, or the reason it could not be analysed (a string)."""
        out: List[Union[List[Band], str]] = []
        for bands, err in self._m.study(self._rows(sets), speed, v_min, v_max, _name_list(body)):
            out.append([_band(b) for b in bands] if err is None else err)
        return out

    def least_damping(self, sets: Union[np.ndarray, Sequence[Sequence[float]]]) -> np.ndarray:
        """The least damping ratio of each parameter set's damped modes (rigid-body roots
        left out), in parallel: a Monte Carlo's per-set quantity. Raises ``ValueError``
        naming the first set that is not valid (no NaN is returned)."""
        return self._least_damping_from(sets, 0)

    def _least_damping_from(self, sets: Union[np.ndarray, Sequence[Sequence[float]]], first: int) -> np.ndarray:
        """:meth:`least_damping` of rows numbered from ``first`` in error messages."""
        values, errors = self._m.least_damping(self._rows(sets))
        if errors:
            i, err = errors[0]
            raise ValueError(f"parameter set {first + i}: {err}")
        return values

    def optimize(
        self,
        p: ParamSource,
        vars: Union[str, Sequence[str]],
        speed: Optional[str] = None,
        v_min: float = _V_MIN,
        v_max: float = _V_MAX,
        step: float = _STEP,
        operating: Optional[Tuple[float, float]] = None,
        zeta: float = 0.0,
        body: Union[str, Sequence[str]] = (),
        starts: int = 8,
        iters: int = 40,
        rms_max: Optional[float] = None,
        rms_output: Optional[str] = None,
        rms_class: int = 4,
        rms_speed: float = 25.0,
        wheels: Optional[str] = None,
        amplitude: Optional[float] = None,
        of: Optional[str] = None,
        amplitudes: Optional[Sequence[float]] = None,
        laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]] = None,
    ) -> Optimum:
        """Maximises the hunting speed (the first band that opens in the scan) over the
        design variables ``vars`` (``"NAME"``: ¼ to 4 × the base value, or
        ``"NAME=LO:HI"``), with every mode stable over ``operating`` (m/s), the body modes
        damped to ``zeta`` there, and with ``rms_max`` the RMS of ``rms_output`` on track
        class ``rms_class`` at ``rms_speed`` under ``wheels`` limited — ``eom optimize``,
        with its defaults. With ``amplitude`` and ``of`` it maximises instead the onset of
        growth of an oscillation of that amplitude in coordinate ``of``, friction
        harmonically linearised and each law (``laws``, else those of a TOML ``p``) at its
        table's value there (friction magnitudes are then design variables). With
        ``amplitudes`` it maximises the nonlinear critical speed (the lowest onset over
        them, ``laws`` as for :meth:`limit_cycles`, read from ``p`` when it is a TOML file)."""
        over = None
        if amplitudes is not None:
            if amplitude is not None:
                raise ValueError("give amplitude or amplitudes, not both")
            over = (of, [float(a) for a in amplitudes], self._law_rows(p, laws))
        elif (amplitude is None) != (of is None):
            raise ValueError("amplitude and of go together: the amplitude of which coordinate")
        rms = None
        if rms_max is not None:
            if rms_output is None or wheels is None:
                raise ValueError("rms_max limits an output on a track: give rms_output and wheels")
            rms = (rms_output, float(rms_max), int(rms_class), float(rms_speed), wheels)
        at = None if amplitude is None else (of, float(amplitude), self._law_rows(p, laws))
        r = self._m.optimize(self._array(p), _name_list(vars), speed, v_min, v_max, step, operating, zeta, _name_list(body), starts, iters, rms, at, over)
        design = [_record(DesignVariable, d, at_bound=_enum(Bound, d.at_bound)) for d in r.design]
        constraints = [_record(ConstraintRow, c, state=_enum(ConstraintState, c.state)) for c in r.constraints]
        return _record(Optimum, r, band=_enum(BandClass, r.band), design=design, constraints=constraints)

    # ---- export ---------------------------------------------------------------------------
    def export_rust(self, out: Union[str, "os.PathLike[str]"]) -> List[str]:
        """Writes the Rust kernel to ``out`` and its equation listing beside it (``eom
        export rust``); never over a file the generator did not write."""
        return list(self._m.export_rust(os.fspath(out)))

    def export_c(self, out: Union[str, "os.PathLike[str]"], p: Optional[ParamSource] = None, laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]] = None) -> List[str]:
        """Writes ``NAME.h`` and the kernel as static and shared C libraries into the
        directory ``out`` (``eom export c``), the parameter set ``p`` (validated) as the
        header's ``NAME_DEFAULTS`` and its amplitude laws (``laws``, else those of a TOML
        ``p``) as ``NAME_LAWk_*``. Builds with cargo (a Rust toolchain must be installed)."""
        name = os.fspath(p) if isinstance(p, (str, os.PathLike)) else "given to export_c"
        rows = None if p is None else self._law_rows(p, laws)
        return list(self._m.export_c(os.fspath(out), None if p is None else self._array(p), name, rows))

    def export_fmu(self, out: Union[str, "os.PathLike[str]"], p: Optional[ParamSource] = None, laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]] = None) -> str:
        """Writes an FMI 2.0 FMU (Model Exchange and Co-Simulation) to ``out`` (``eom export
        fmu``), the parameter set ``p`` (validated) as its start values; without one they
        start at 0 and the FMU's initialisation refuses them until set. Its amplitude laws
        (``laws``, else those of a TOML ``p``) follow their instantaneous laws in the
        simulation."""
        rows = None if p is None else self._law_rows(p, laws)
        return self._m.export_fmu(os.fspath(out), None if p is None else self._array(p), rows)

    # ---- arrays ---------------------------------------------------------------------------
    def _law_rows(self, p: Optional[ParamSource], laws: Optional[Mapping[str, Tuple[str, Sequence[Tuple[float, float]]]]]) -> List[Tuple[str, str, List[Tuple[float, float]]]]:
        """``laws`` (or, if None, those of ``p`` when it is a TOML file) as rows for the native side."""
        if laws is None:
            laws = self.laws(p) if isinstance(p, (str, os.PathLike)) else {}
        return [(name, c, [(float(a), float(v)) for a, v in table]) for name, (c, table) in laws.items()]

    def _array(self, p: ParamSource) -> np.ndarray:
        # An array of the right shape goes as it is (the native side validates its values).
        if type(p) is np.ndarray and p.dtype == np.float64 and p.shape == (len(self._param_names),) and p.flags.c_contiguous:
            return p
        return np.ascontiguousarray(self.params(p), dtype=float)

    def _rows(self, sets: Union[np.ndarray, Sequence[Sequence[float]]]) -> np.ndarray:
        rows = np.ascontiguousarray(sets, dtype=float)
        if rows.ndim != 2 or rows.shape[1] != len(self._param_names):
            raise ValueError(f"{self.name} takes sets of {len(self._param_names)} parameter values, one per row; got shape {rows.shape}")
        return rows
