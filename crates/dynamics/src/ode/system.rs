//! The two interfaces an integration is driven through: the right-hand side
//! [`OdeSystem`] and the [`Observer`] called after every accepted step.

use super::Step;

/// Right-hand side `y' = f(t, y)`.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, y)` into `dydt`.
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]);
}

impl<F, const N: usize> OdeSystem<N> for F
where
    F: Fn(f64, &[f64; N], &mut [f64; N]),
{
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]) {
        self(t, y, dydt)
    }
}

/// What an [`Observer`] wants after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Go on integrating.
    Continue,
    /// End the integration at the end of this step.
    Stop,
}

/// Called after every accepted step.
pub trait Observer<const N: usize> {
    /// Inspect the step (dense output available); return [`Control::Stop`] to end.
    fn on_step(&mut self, step: &Step<'_, N>) -> Control;
}

impl<F, const N: usize> Observer<N> for F
where
    F: FnMut(&Step<'_, N>) -> Control,
{
    #[inline(always)]
    fn on_step(&mut self, step: &Step<'_, N>) -> Control {
        self(step)
    }
}
