"""Type stubs of the native module ``kirchhoff._kirchhoff`` (re-exported by ``kirchhoff``)."""

import os
from collections.abc import Iterable, Sequence
from typing import Any, Literal, TypedDict, final

__version__: str
GIT_COMMIT: str
__all__ = [
    "__version__",
    "GIT_COMMIT",
    "Body",
    "FloquetResult",
    "Table",
    "Spec",
    "ZoneMap",
    "floquet",
    "floquet_many",
    "_time_floquet",
    "zones",
    "sweep",
    "Atlas",
    "atlas",
    "LyapunovResult",
    "EnsembleSpec",
    "trajectory",
    "lyapunov",
    "solve_ic",
    "ensemble",
    "pure",
    "poincare",
    "kernel",
    "set_kernel",
]

_Tensor = Sequence[float] | Sequence[Sequence[float]]
_Rows = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]

@final
class Body:
    """A rigid body in an ideal fluid: ``M``, ``I``, ``S`` of ``P = M·U + S·Ω``, ``L = I·Ω + Sᵀ·U``."""

    def __new__(
        cls,
        a: float = 1.0,
        b: float = 0.8,
        c: float = 0.6,
        rho_s: float = 1.0,
        rho_f: float = 1.0,
    ) -> Body: ...
    @staticmethod
    def from_tensors(m: _Tensor, i: _Tensor, s: Sequence[Sequence[float]] | None = None) -> Body: ...
    @property
    def m(self) -> _Rows: ...
    @property
    def i(self) -> _Rows: ...
    @property
    def s(self) -> _Rows: ...
    @property
    def m_s(self) -> float | None: ...
    @property
    def alpha_beta_gamma(self) -> tuple[float, float, float] | None: ...
    @property
    def ellipsoid(self) -> dict[str, float] | None: ...
    @property
    def modes(self) -> list[str]: ...
    def existence(self, mode: str) -> tuple[float, float]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class FloquetResult:
    """The Floquet stability of one planar mode at one ``r = P·P/E`` (``kirchhoff floquet --json``).

    When the mode does not exist at ``ratio`` (``exists`` is ``False``), every computed
    field (``k`` … ``rhs_evals``) is ``None``, as the command line answers ``exists: false``."""

    @property
    def mode(self) -> str: ...
    @property
    def r(self) -> float: ...
    @property
    def r_over_ms(self) -> float | None: ...
    @property
    def ratio(self) -> float: ...
    @property
    def ratio_over_ms(self) -> float | None: ...
    @property
    def energy(self) -> float: ...
    @property
    def exists(self) -> bool: ...
    @property
    def exists_for(self) -> tuple[float, float]: ...
    @property
    def family(self) -> str: ...
    @property
    def k(self) -> float | None: ...
    @property
    def m(self) -> float | None: ...
    @property
    def period(self) -> float | None: ...
    @property
    def trace(self) -> float | None: ...
    @property
    def multipliers(self) -> list[complex] | None: ...
    @property
    def cubic_roots(self) -> list[complex] | None: ...
    @property
    def mu(self) -> float | None: ...
    @property
    def lambda_(self) -> float | None: ...
    @property
    def stability(self) -> str | None: ...
    @property
    def det_residual(self) -> float | None: ...
    @property
    def first_integral_drift(self) -> float | None: ...
    @property
    def closure_error(self) -> float | None: ...
    @property
    def segments(self) -> int | None: ...
    @property
    def symmetry_fold(self) -> int | None: ...
    @property
    def trace_tolerance(self) -> float | None: ...
    @property
    def steps(self) -> int | None: ...
    @property
    def rejected_steps(self) -> int | None: ...
    @property
    def rhs_evals(self) -> int | None: ...
    @property
    def rtol(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class Table:
    """An Arrow table of the engine, read through ``__arrow_c_stream__`` without a copy."""

    def __arrow_c_stream__(self, requested_schema: object | None = None) -> object: ...
    @property
    def num_rows(self) -> int: ...
    @property
    def num_columns(self) -> int: ...
    @property
    def column_names(self) -> list[str]: ...
    @property
    def metadata(self) -> dict[str, str]: ...
    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame`` (``pyarrow.table(t).to_pandas()``; ``ImportError`` without
        pandas and pyarrow). pandas ≥ 3 also reads a table as ``pd.DataFrame.from_arrow(t)``."""
    def to_polars(self) -> Any:
        """A ``polars.DataFrame`` without a copy (``ImportError`` without polars)."""
    def __len__(self) -> int: ...

@final
class Spec:
    """A sweep or zone spec (TOML), with the name it is reported under."""

    def __new__(cls, text: str, name: str = "<string>") -> Spec: ...
    @staticmethod
    def read(path: str | os.PathLike[str]) -> Spec: ...
    @staticmethod
    def paper() -> Spec: ...
    @property
    def text(self) -> str: ...
    @property
    def path(self) -> str: ...

@final
class ZoneMap:
    """The zone diagram of one body: the sweep, the boundaries, the zones."""

    @property
    def zones(self) -> Table: ...
    @property
    def boundaries(self) -> Table: ...
    @property
    def stability(self) -> Table: ...
    @property
    def warnings(self) -> list[str]: ...

def floquet(
    body: Body, mode: str, ratio: float, energy: float = 1.0, rtol: float = 1e-10
) -> FloquetResult:
    """The Floquet stability of planar ``mode`` at ``ratio = r = P·P/E`` (not the paper's
    axis label ``P·P/(E·M_s)``) and energy ``E``: ``kirchhoff floquet --json``, bitwise.
    Stable iff ``−1 ≤ Tr C ≤ 3``; ``mu = ln|ℓ|`` per period, ``lambda_ = mu/τ``. Outside
    the mode's existence range: ``exists = False`` and no computed fields (not an error)."""
def floquet_many(
    body: Body,
    modes: str | Iterable[str],
    ratios: Iterable[float],
    energy: float = 1.0,
    rtol: float = 1e-10,
    threads: int = 0,
) -> Table:
    """``floquet()`` at every ``(modes[n], ratios[n])`` in SIMD lanes on a pool of ``threads``
    threads (0 = all cores): a table of the ``stability.parquet`` schema, one row per point
    (``status = "absent"`` outside the mode's existence range)."""

def kernel() -> dict[str, Any]:
    """The batched Floquet kernel in use: ``name`` (``"avx2-fma"``, ``"avx512"``, …),
    ``choice`` (``"measured"``, ``"override"`` or ``"only"``), ``candidates`` (the kernels
    this CPU can serve) and ``timings`` (``{name: ns per point}`` of the calibration)."""

def set_kernel(name: str) -> None:
    """Fixes the batched Floquet kernel by name before the first batched call (the
    numbers never depend on it; ``ValueError`` names the kernels this CPU can serve)."""

_SpecArg = Spec | str | os.PathLike[str] | dict[str, Any]
_Grid = float | dict[str, Any]

def zones(
    spec: _SpecArg | None = None,
    threads: int = 0,
    min_width: float | None = None,
    *,
    body: Body | dict[str, _Grid] | None = None,
    ratio: dict[str, Any] | None = None,
    modes: str | Sequence[str] | None = None,
    energy: float | None = None,
    tolerances: dict[str, float] | None = None,
    name: str | None = None,
) -> ZoneMap:
    """The stability diagram of ``kirchhoff zones`` (default: the paper's eleven zones, in
    order of ``r = P·P/E``); the tables bitwise those of the command line. Instead of
    ``spec``, its keys as keywords (``body=Body(c=0.5)``, ``ratio={"existence": 150}``, …;
    left out: the paper's zone spec's), bitwise the tables of the same spec file."""

def sweep(spec: _SpecArg, threads: int = 0) -> Table:
    """The Floquet sweep of ``kirchhoff sweep``: every body, mode and ratio of the spec."""

@final
class Atlas:
    """A stability atlas: the five tables of ``kirchhoff atlas`` (``atlas-*.parquet``)."""

    @property
    def bodies(self) -> Table: ...
    @property
    def zones(self) -> Table: ...
    @property
    def boundaries(self) -> Table: ...
    @property
    def curves(self) -> Table: ...
    @property
    def events(self) -> Table: ...
    @property
    def classes(self) -> dict[str, str]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def notes(self) -> list[str]: ...

def atlas(
    spec: _SpecArg | None = None,
    threads: int = 0,
    curves: bool = True,
    *,
    b_over_a: _Grid | None = None,
    c_over_b: _Grid | None = None,
    density_ratio: _Grid | None = None,
    tensors: dict[str, _Grid] | None = None,
    families: dict[str, dict[str, Any]] | None = None,
    body: Body | dict[str, _Grid] | None = None,
    ratio: dict[str, Any] | None = None,
    modes: str | Sequence[str] | None = None,
    energy: float | None = None,
    tolerances: dict[str, float] | None = None,
    name: str | None = None,
) -> Atlas:
    """The stability atlas of ``kirchhoff atlas``: every body's zone diagram (``r = P·P/E``)
    and the families' boundary curves; the tables bitwise those of the command line. Instead
    of ``spec``, the ``[atlas]`` keys (``b_over_a``, …, ``families``) and the base spec's
    keys as keywords."""

@final
class LyapunovResult:
    """The largest Lyapunov exponent of one trajectory (``kirchhoff lyapunov --json``).

    ``lambda_max = λ(t_end)`` in 1/time (scales with the momenta: ``(P, L) → s(P, L)``
    multiplies it by ``s``); ``spread_last_half`` is ``max − min`` of the running estimate
    over ``t ≥ t_end/2``; ``running`` the running estimate (columns ``t``, ``lambda``).
    """

    @property
    def lambda_max(self) -> float | None: ...
    @property
    def spread_last_half(self) -> float | None: ...
    @property
    def lambda_at_half(self) -> float | None: ...
    @property
    def t_end(self) -> float: ...
    @property
    def interval(self) -> float: ...
    @property
    def rtol(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def figure(self) -> str | None: ...
    @property
    def figure_label(self) -> str | None: ...
    @property
    def initial_state(self) -> list[float]: ...
    @property
    def final_state(self) -> list[float]: ...
    @property
    def running(self) -> Table: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class EnsembleSpec:
    """An ensemble spec (TOML: ``t_end``, ``[targets]``, ``[[member]]`` …), parsed and checked."""

    def __new__(cls, text: str, name: str = "<string>") -> EnsembleSpec: ...
    @staticmethod
    def read(path: str | os.PathLike[str]) -> EnsembleSpec: ...
    @property
    def text(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def name(self) -> str: ...

_Vec3 = Sequence[float]
_Slots = str | Sequence[float | str]

class _IcTargets(TypedDict):
    p_dot_p: float | None
    energy: float | None
    l_dot_p: float | None

class _IcUnknown(TypedDict):
    name: str
    sign: Literal["any", "+", "-"]

class _IcInvariants(TypedDict):
    energy: float
    p_dot_p: float
    l_dot_p: float
    r: float | None
    """``r = P·P/E`` (not the paper's axis label ``P·P/(E·M_s)``)."""
    r_over_ms: float | None
    ratio: float | None
    """The old name of ``r``, kept."""
    ratio_over_ms: float | None

class _IcSolution(TypedDict):
    p: list[float]
    l: list[float]
    values: dict[str, float | None]
    invariants: _IcInvariants
    residuals: dict[str, float | None]
    args: str
    """The solution as the command line's ``--p … --l …`` arguments."""

class _IcReport(TypedDict):
    """What ``kirchhoff ic`` prints: the targets, the unknowns, every solution, the body."""

    targets: _IcTargets
    unknowns: list[_IcUnknown]
    solutions: list[_IcSolution]
    body: dict[str, Any]

def trajectory(
    body: Body,
    p: _Vec3 | None = None,
    l: _Vec3 | None = None,
    t_end: float | None = None,
    *,
    figure: str | None = None,
    rtol: float = 1e-12,
    samples: int = 10001,
    body_frame: bool = False,
) -> Table:
    """A sampled trajectory of ``Ṗ = P × Ω``, ``L̇ = L × Ω + P × U`` from ``(p, l)`` or a
    caption preset ``figure``: the table of ``kirchhoff trajectory`` (``t``, ``p_a`` … ``l_c``,
    ``energy``, ``p_dot_p``, ``l_dot_p``; ``q_w`` … ``z`` with ``body_frame``)."""

def lyapunov(
    body: Body,
    p: _Vec3 | None = None,
    l: _Vec3 | None = None,
    t_end: float | None = None,
    *,
    figure: str | None = None,
    interval: float = 1.0,
    rtol: float = 1e-10,
) -> LyapunovResult:
    """The largest Lyapunov exponent (Benettin, renormalised every ``interval``) of one
    trajectory: ``kirchhoff lyapunov --json``."""

def solve_ic(
    body: Body,
    *,
    p: _Slots | None = None,
    l: _Slots | None = None,
    p_dir: _Vec3 | None = None,
    l_dir: _Vec3 | None = None,
    p_dot_p: float | None = None,
    energy: float | None = None,
    l_dot_p: float | None = None,
) -> _IcReport:
    """Initial conditions on the manifold of fixed ``P·P``, ``E``, ``L·P``: the unknown
    components of ``p``/``l`` are marked ``"?"``, ``"+?"``, ``"-?"`` (``kirchhoff ic``)."""

def pure(
    body: Body,
    axis: str,
    ratio: float | None = None,
    *,
    range: tuple[float, float, int] | None = None,
    p: float = 1.0,
) -> Any:
    """The pure mode about ``axis`` at ``L/P = ratio``: the dict of ``kirchhoff pure --json``;
    with ``range=(start, stop, n)`` the table of ``kirchhoff pure --range … --out``."""

def poincare(
    body: Body,
    p: _Vec3 | None = None,
    l: _Vec3 | None = None,
    t_end: float | None = None,
    *,
    figure: str | None = None,
    plane: str = "l_a=0",
    direction: str = "rising",
    rtol: float = 1e-12,
) -> Table:
    """The crossings of ``plane`` (``"COORDINATE=VALUE"``) by one trajectory: the table of
    ``kirchhoff poincare --out``."""

def ensemble(spec: EnsembleSpec | str | os.PathLike[str], threads: int = 0) -> Table:
    """Every member of an ensemble spec integrated (and its Lyapunov exponent) on a pool of
    ``threads`` threads: the long table of ``kirchhoff ensemble``, one row per sample."""

def _time_floquet(
    body: Body,
    mode: str,
    ratio: float,
    energy: float = 1.0,
    rtol: float = 1e-10,
    repeat: int = 7,
    number: int = 1000,
) -> list[float]:
    """For the benchmarks: ``repeat`` timings of the Rust call ``floquet()`` wraps, each the
    mean seconds per call over ``number`` calls."""
