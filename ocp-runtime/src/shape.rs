//! The shape of a step as a type: two control points ([`TwoPoint`]), or `N` of them with
//! `N − 2` interior points eliminated inside the step ([`Interior`]). A solver picks the
//! shape once per solve from the runtime [`Scheme`](crate::Scheme) value
//! ([`with_step_shape!`]) and is monomorphised for it: its sweeps over the grid do not branch
//! on the scheme.

use crate::discretisation::{Discretisation, StageUpdate, StageValues, StepJet, StepRows};
use crate::error::ModelError;
#[cfg(feature = "alloc")]
use crate::inertia::Inertia;
use crate::state::State;
use crate::system::System;

/// One step shape: its linearisation and its first-order rows at given stage values.
pub(crate) trait StepShape {
    /// Interior control points of a step.
    const INTERIOR: usize;

    /// The condensed step jet into `jet`, the stages' [`StageUpdate`] into `update` (left
    /// alone by two-point steps) and the step's rows, with the stage floors when `floors`.
    fn linearise<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &StageValues<D>,
        out: (&mut StepJet<D>, &mut StageUpdate<D>),
        floors: bool,
    ) -> Result<StepRows<D>, ModelError>;

    /// The step jet with the stage equations solved from `stages` (updated).
    fn solved_jet<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &mut StageValues<D>,
    ) -> Result<StepJet<D>, ModelError>;

    /// The inertia of the interior Hessian `H_ii` at `stages` (see
    /// [`Discretisation::interior_inertia`]).
    #[cfg(feature = "alloc")]
    fn interior_inertia<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &StageValues<D>,
    ) -> Result<Option<Inertia>, ModelError>;

    /// The step's rows from first derivatives of `L` only.
    #[cfg_attr(not(feature = "alloc"), allow(dead_code))]
    fn rows<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &StageValues<D>,
    ) -> Result<StepRows<D>, ModelError>;
}

/// The two-point schemes (midpoint, trapezoidal): `L_d` is the step action itself.
pub(crate) struct TwoPoint;

/// A scheme with `N` control points per step, `N − 2` of them interior (`P = 2(N − 2)`
/// parts of `d` in the interior system).
pub(crate) struct Interior<const N: usize, const P: usize>;

impl StepShape for TwoPoint {
    const INTERIOR: usize = 0;

    // Inlined into the loop over the steps (here and in `rows`), the jet is built where it is
    // stored: called, it comes back by value and is copied there.
    #[inline(always)]
    fn linearise<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        (y0, y1): (&State<D>, &State<D>),
        _: &StageValues<D>,
        (jet, _): (&mut StepJet<D>, &mut StageUpdate<D>),
        _: bool,
    ) -> Result<StepRows<D>, ModelError> {
        *jet = disc.two_point_jet(y0, y1)?;
        Ok(StepRows::ends(jet.d1, jet.d2))
    }

    fn solved_jet<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        (y0, y1): (&State<D>, &State<D>),
        _: &mut StageValues<D>,
    ) -> Result<StepJet<D>, ModelError> {
        disc.two_point_jet(y0, y1)
    }

    #[cfg(feature = "alloc")]
    fn interior_inertia<S: System<D, M>, const D: usize, const M: usize>(
        _: &Discretisation<'_, S, D, M>,
        _: (&State<D>, &State<D>),
        _: &StageValues<D>,
    ) -> Result<Option<Inertia>, ModelError> {
        Ok(Some(Inertia::default()))
    }

    #[inline(always)]
    fn rows<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        (y0, y1): (&State<D>, &State<D>),
        _: &StageValues<D>,
    ) -> Result<StepRows<D>, ModelError> {
        let (d1, d2) = disc.two_point_rows(y0, y1)?;
        Ok(StepRows::ends(d1, d2))
    }
}

impl<const N: usize, const P: usize> StepShape for Interior<N, P> {
    const INTERIOR: usize = N - 2;

    fn linearise<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &StageValues<D>,
        out: (&mut StepJet<D>, &mut StageUpdate<D>),
        floors: bool,
    ) -> Result<StepRows<D>, ModelError> {
        disc.linearise_interior::<N, P>(ends, stages, out, floors)
    }

    fn solved_jet<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &mut StageValues<D>,
    ) -> Result<StepJet<D>, ModelError> {
        disc.condensed_jet::<N, P>(ends, stages)
    }

    #[cfg(feature = "alloc")]
    fn interior_inertia<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &StageValues<D>,
    ) -> Result<Option<Inertia>, ModelError> {
        disc.interior_inertia_of::<N>(ends, stages)
    }

    fn rows<S: System<D, M>, const D: usize, const M: usize>(
        disc: &Discretisation<'_, S, D, M>,
        ends: (&State<D>, &State<D>),
        stages: &StageValues<D>,
    ) -> Result<StepRows<D>, ModelError> {
        disc.interior_rows::<N>(ends, stages)
    }
}

/// Evaluates `$body` with the type `$shape` bound to the [`StepShape`] of `$scheme`.
macro_rules! with_step_shape {
    ($scheme:expr, $shape:ident => $body:expr) => {
        match $scheme.interior_points() {
            0 => {
                type $shape = $crate::shape::TwoPoint;
                $body
            }
            1 => {
                type $shape = $crate::shape::Interior<3, 2>;
                $body
            }
            2 => {
                type $shape = $crate::shape::Interior<4, 4>;
                $body
            }
            _ => {
                type $shape = $crate::shape::Interior<5, 6>;
                $body
            }
        }
    };
}
pub(crate) use with_step_shape;
