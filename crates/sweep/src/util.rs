//! Small shared pieces of the command line: vectors, body arguments, JSON helpers.

use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::{Body, Ellipsoid};

/// Parses `x,y,z` into three finite numbers; errors name the argument.
pub fn parse_vec3(arg: &str, s: &str) -> Result<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(usage(format!(
            "{arg}: expected three comma-separated numbers like 1,0.5,-2, got '{s}'"
        )));
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .map_err(|_| usage(format!("{arg}: '{p}' is not a number (in '{s}')")))?;
        if !o.is_finite() {
            return Err(usage(format!("{arg}: '{p}' is not finite (in '{s}')")));
        }
    }
    Ok(v)
}

/// Checks a positive finite value; the error names the argument.
pub fn positive(arg: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(usage(format!(
            "{arg}: must be a finite number > 0, got {v}"
        )))
    }
}

/// The ellipsoid arguments shared by subcommands (defaults: the paper's body).
#[derive(clap::Args, Clone, Debug)]
pub struct BodyArgs {
    /// Semiaxis a.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub a: f64,
    /// Semiaxis b.
    #[arg(long, default_value_t = 0.8, allow_hyphen_values = true)]
    pub b: f64,
    /// Semiaxis c.
    #[arg(long, default_value_t = 0.6, allow_hyphen_values = true)]
    pub c: f64,
    /// Solid density.
    #[arg(long = "rho-s", default_value_t = 1.0, allow_hyphen_values = true)]
    pub rho_s: f64,
    /// Fluid density.
    #[arg(long = "rho-f", default_value_t = 1.0, allow_hyphen_values = true)]
    pub rho_f: f64,
}

impl BodyArgs {
    /// Builds the body; errors name the flag.
    pub fn body(&self) -> Result<Body> {
        for (flag, v) in [
            ("--a", self.a),
            ("--b", self.b),
            ("--c", self.c),
            ("--rho-s", self.rho_s),
            ("--rho-f", self.rho_f),
        ] {
            positive(flag, v)?;
        }
        Body::ellipsoid(Ellipsoid {
            a: self.a,
            b: self.b,
            c: self.c,
            rho_s: self.rho_s,
            rho_f: self.rho_f,
        })
        .map_err(|e| usage(e.to_string()))
    }
}

/// Body parameters as provenance metadata (JSON).
pub fn body_json(body: &Body) -> serde_json::Value {
    let mut o = serde_json::json!({
        "M": body.m(),
        "I": body.i(),
        "S": body.s(),
    });
    if let Some(e) = body.ellipsoid_params() {
        o["ellipsoid"] = serde_json::json!({
            "a": e.a, "b": e.b, "c": e.c, "rho_s": e.rho_s, "rho_f": e.rho_f
        });
    }
    if let Some(ms) = body.solid_mass() {
        o["M_s"] = ms.into();
    }
    o
}

/// A float as JSON, `null` when not finite.
pub fn jnum(v: f64) -> serde_json::Value {
    if v.is_finite() {
        v.into()
    } else {
        serde_json::Value::Null
    }
}
