"""kirchhoff: stability maps of a rigid body in an ideal fluid (the Kirchhoff equations).

The Rust engine of the ``kirchhoff`` command line, called in process. Conventions (read
once): the state is ``x = (P, L)`` in the body frame, axes ``a, b, c``; the ratio is
``r = P·P/E``; planar modes are ``T_a, T_b, T_c`` (tumbling) and ``F_bc, F_cb, F_ac``
(fluttering); Jacobi functions use the parameter ``m = k²``; ``Tr C`` is the trace of the
out-of-plane monodromy, stable iff ``−1 ≤ Tr C ≤ 3``, ``mu = ln|ℓ|`` the growth per period
and ``lambda = mu/τ`` the exponent. (The paper's figure axis is labelled ``P·P/(E·M_s)``,
but the numbers it prints and its zone limits are ``P·P/E``: that is ``r`` here; tables
also carry ``r / M_s`` as ``r_over_ms``.) The equations are ``Ṗ = P × Ω``,
``L̇ = L × Ω + P × U`` with ``P = M·U + S·Ω``, ``L = I·Ω + Sᵀ·U``; their invariants are
``E = ½(U·P + Ω·L)``, ``P·P`` and ``L·P``.

>>> import kirchhoff, polars as pl
>>> zm = kirchhoff.zones()                        # the paper's eleven-zone diagram
>>> pl.DataFrame(zm.zones).filter(~pl.col("fine_window"))
>>> kirchhoff.floquet(kirchhoff.Body(), "T_c", 3.9231).stability
>>> at = kirchhoff.atlas("tests/browser/atlas.toml")  # every body's zones (kirchhoff atlas)
>>> pl.DataFrame(at.bodies).group_by("class").len()
>>> t = kirchhoff.trajectory(kirchhoff.Body(), figure="tcflipreg", t_end=500.0)
>>> kirchhoff.lyapunov(kirchhoff.Body(), figure="tcflipchao", t_end=1000.0).lambda_max

Tables (``Table``) leave through the Arrow PyCapsule interface: ``pyarrow.table(t)``,
``polars.DataFrame(t)`` and ``duckdb.sql("SELECT … FROM t")`` read them without a copy;
``t.to_pandas()``, ``t.to_polars()`` (or, with pandas ≥ 3, ``pd.DataFrame.from_arrow(t)``)
convert them.
"""

from kirchhoff._kirchhoff import (
    GIT_COMMIT,
    Atlas,
    Body,
    EnsembleSpec,
    FloquetResult,
    LyapunovResult,
    Spec,
    Table,
    ZoneMap,
    __version__,
    atlas,
    ensemble,
    floquet,
    floquet_many,
    kernel,
    lyapunov,
    poincare,
    pure,
    set_kernel,
    solve_ic,
    sweep,
    trajectory,
    zones,
)

__all__ = [
    "GIT_COMMIT",
    "Atlas",
    "Body",
    "EnsembleSpec",
    "FloquetResult",
    "LyapunovResult",
    "Spec",
    "Table",
    "ZoneMap",
    "__version__",
    "atlas",
    "ensemble",
    "floquet",
    "floquet_many",
    "kernel",
    "lyapunov",
    "poincare",
    "pure",
    "set_kernel",
    "solve_ic",
    "sweep",
    "trajectory",
    "zones",
]
