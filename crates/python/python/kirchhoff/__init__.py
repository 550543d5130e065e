"""kirchhoff: stability maps of a rigid body in an ideal fluid (the Kirchhoff equations).

The Rust engine of the ``kirchhoff`` command line, called in process. Conventions (read
once): the state is ``x = (P, L)`` in the body frame, axes ``a, b, c``; the ratio is
``r = P·P/E``; planar modes are ``T_a, T_b, T_c`` (tumbling) and ``F_bc, F_cb, F_ac``
(fluttering); Jacobi functions use the parameter ``m = k²``; ``Tr C`` is the trace of the
out-of-plane monodromy, stable iff ``−1 ≤ Tr C ≤ 3``, ``mu = ln|ℓ|`` the growth per period
and ``lambda = mu/τ`` the exponent.

>>> import kirchhoff, polars as pl
>>> zm = kirchhoff.zones()                        # the paper's eleven-zone diagram
>>> pl.from_arrow(zm.zones).filter(~pl.col("fine_window"))
>>> kirchhoff.floquet(kirchhoff.Body(), "T_c", 3.9231).stability

Tables (``Table``) leave through the Arrow PyCapsule interface: ``pyarrow.table(t)``,
``polars.from_arrow(t)`` and ``duckdb.sql("SELECT … FROM t")`` read them without a copy.
"""

from kirchhoff._kirchhoff import (
    GIT_COMMIT,
    Body,
    FloquetResult,
    Spec,
    Table,
    ZoneMap,
    __version__,
    floquet,
    floquet_many,
    sweep,
    zones,
)

__all__ = [
    "GIT_COMMIT",
    "Body",
    "FloquetResult",
    "Spec",
    "Table",
    "ZoneMap",
    "__version__",
    "floquet",
    "floquet_many",
    "sweep",
    "zones",
]
