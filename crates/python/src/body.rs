//! `Body`: a rigid body in an ideal fluid, from an ellipsoid (Lamb's coefficients) or
//! from explicit tensors.

use crate::errors::value_error;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_dynamics::{Body, Ellipsoid, Mat3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A rigid body in an ideal fluid: the mass tensor ``M``, inertia ``I`` and coupling
/// ``S`` of ``P = M·U + S·Ω``, ``L = I·Ω + Sᵀ·U`` (body frame).
///
/// ``Body(a, b, c, rho_s, rho_f)`` is a uniform ellipsoid with semiaxes ``a, b, c``
/// (along the body axes a, b, c) and solid and fluid densities; its added masses come
/// from Lamb's coefficients ``α = ⅔·abc·R_D(b², c², a²)`` and cyclic (``α + β + γ = 2``).
/// The defaults are the paper's body: ``M = diag(2.6455, 2.9464, 3.6059)``,
/// ``I = diag(0.4275, 0.6383, 0.6769)``, ``M_s = 2.0106``. Each parameter must be a number
/// in ``[1e-30, 1e30]`` (``ValueError`` otherwise).
#[pyclass(name = "Body", module = "kirchhoff", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyBody {
    /// The body.
    pub body: Body,
}

/// A 3×3 tensor from 3 numbers (its diagonal) or 3 rows of 3.
fn tensor(arg: &str, v: &Bound<'_, PyAny>) -> PyResult<Mat3> {
    if let Ok(m) = v.extract::<[[f64; 3]; 3]>() {
        return Ok(m);
    }
    if let Ok(d) = v.extract::<[f64; 3]>() {
        return Ok([[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]);
    }
    Err(value_error(format!(
        "{arg}: expected 3 numbers (the diagonal) or 3 rows of 3 numbers"
    )))
}

/// A 3×3 tensor as Python sees it: a tuple of three rows.
type Rows = ((f64, f64, f64), (f64, f64, f64), (f64, f64, f64));

fn rows(m: &Mat3) -> Rows {
    let r = |i: usize| (m[i][0], m[i][1], m[i][2]);
    (r(0), r(1), r(2))
}

impl PyBody {
    /// The mode named `name` for this body (`ValueError` naming `arg` otherwise).
    pub fn mode(&self, arg: &str, name: &str) -> PyResult<Mode> {
        Mode::parse(name, &self.body).map_err(|e| value_error(format!("{arg}: {e}")))
    }
}

#[pymethods]
impl PyBody {
    #[new]
    #[pyo3(signature = (a = Ellipsoid::PAPER.a, b = Ellipsoid::PAPER.b, c = Ellipsoid::PAPER.c, rho_s = Ellipsoid::PAPER.rho_s, rho_f = Ellipsoid::PAPER.rho_f))]
    // (the defaults as Python shows them; a test checks that they are the paper's body)
    #[pyo3(text_signature = "(a=1.0, b=0.8, c=0.6, rho_s=1.0, rho_f=1.0)")]
    fn new(a: f64, b: f64, c: f64, rho_s: f64, rho_f: f64) -> PyResult<Self> {
        let body = Body::ellipsoid(Ellipsoid {
            a,
            b,
            c,
            rho_s,
            rho_f,
        })
        .map_err(|e| value_error(e.to_string()))?;
        Ok(Self { body })
    }

    /// A body from explicit tensors: ``m`` and ``i`` as 3 numbers (a diagonal tensor) or
    /// 3×3 (symmetric), ``s`` 3×3 (default 0), such that ``[[M, S], [Sᵀ, I]]`` is
    /// symmetric positive definite. Such a body has no ``m_s``: its tables have no
    /// ``r_over_ms``.
    #[staticmethod]
    #[pyo3(signature = (m, i, s = None))]
    fn from_tensors(
        m: &Bound<'_, PyAny>,
        i: &Bound<'_, PyAny>,
        s: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let s = match s {
            Some(s) => tensor("s", s)?,
            None => [[0.0; 3]; 3],
        };
        let body = Body::from_tensors(tensor("m", m)?, tensor("i", i)?, s)
            .map_err(|e| value_error(e.to_string()))?;
        Ok(Self { body })
    }

    /// The mass tensor ``M`` (3×3, rows).
    #[getter]
    fn m(&self) -> Rows {
        rows(self.body.m())
    }

    /// The inertia tensor ``I`` (3×3, rows).
    #[getter]
    fn i(&self) -> Rows {
        rows(self.body.i())
    }

    /// The coupling tensor ``S`` (3×3, rows; zero for an ellipsoid).
    #[getter]
    fn s(&self) -> Rows {
        rows(self.body.s())
    }

    /// The solid mass ``M_s = ρ_s·(4π/3)·abc`` of an ellipsoid, ``None`` for tensors.
    #[getter]
    fn m_s(&self) -> Option<f64> {
        self.body.solid_mass()
    }

    /// Lamb's coefficients ``(α, β, γ)`` of an ellipsoid (sum 2), ``None`` for tensors.
    #[getter]
    fn alpha_beta_gamma(&self) -> Option<(f64, f64, f64)> {
        self.body.lamb_abg().map(|v| (v[0], v[1], v[2]))
    }

    /// The ellipsoid ``{a, b, c, rho_s, rho_f}``, ``None`` for a body from tensors.
    #[getter]
    fn ellipsoid<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(e) = self.body.ellipsoid_params() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        for (k, v) in [
            ("a", e.a),
            ("b", e.b),
            ("c", e.c),
            ("rho_s", e.rho_s),
            ("rho_f", e.rho_f),
        ] {
            d.set_item(k, v)?;
        }
        Ok(Some(d))
    }

    /// The names of the six planar modes for this body, in the paper's order
    /// (``T_a, T_b, T_c, F_bc, F_cb, F_ac`` for the paper's body).
    #[getter]
    fn modes(&self) -> Vec<&'static str> {
        Mode::ALL.iter().map(|m| m.label(&self.body)).collect()
    }

    /// The open interval of ``r = P·P/E`` where ``mode`` exists: ``(0, 2M_i)`` for
    /// tumbling, ``(2M_i, 2M_k)`` for flutter.
    fn existence(&self, mode: &str) -> PyResult<(f64, f64)> {
        Ok(self.mode("mode", mode)?.existence(&self.body))
    }

    fn __repr__(&self) -> String {
        match self.body.ellipsoid_params() {
            Some(e) => format!(
                "Body(a={:?}, b={:?}, c={:?}, rho_s={:?}, rho_f={:?})",
                e.a, e.b, e.c, e.rho_s, e.rho_f
            ),
            None => format!(
                "Body.from_tensors(m={:?}, i={:?}, s={:?})",
                self.body.m(),
                self.body.i(),
                self.body.s()
            ),
        }
    }
}
