//! Co-simulation algorithms: how a macro step moves values between the components.
//! Each is one type implementing [`CoSimAlgorithm`]; the ordering analysis they rely on
//! (dependency order, algebraic loops) is in [`crate::algorithm`].

use super::ExecError;
use super::stage::Stage;
use crate::algorithm::{self, Algorithm};
use crate::instance::StepOutcome;
use crate::system::System;

/// How one attempt at (a part of) a macro step ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepResult {
    /// Every active component completed its step.
    Done,
    /// Component `.0` discarded its step (the execution may retry with smaller steps).
    Discarded(usize),
    /// Component `.0` asked to end the simulation.
    Terminate(usize),
    /// Component `component` returned a non-finite Real output at `time`.
    NonFinite { component: usize, time: f64 },
}

/// A co-simulation algorithm: set up from the system, one sweep of the initialization
/// fixed point, and one (part of a) macro step.
pub trait CoSimAlgorithm {
    /// Prepares for `system`: computes orders, reports loops (errors or warnings).
    fn setup(&mut self, system: &System, warnings: &mut Vec<String>) -> Result<(), ExecError>;

    /// The component order of initialization (and of stepping, for sequential algorithms).
    fn order(&self) -> &[usize];

    /// One sweep of the initialization fixed point: every component sets its inputs and
    /// publishes its outputs, in [`CoSimAlgorithm::order`].
    fn initialize(&mut self, stage: &mut Stage) -> Result<(), ExecError> {
        for &ci in self.order() {
            stage.exchange_for_initialization(ci)?;
        }
        Ok(())
    }

    /// Sub-step `part` of `parts` of macro step `n` (one part unless a step is retried).
    fn do_step(
        &mut self,
        stage: &mut Stage,
        n: u64,
        part: u64,
        parts: u64,
    ) -> Result<StepResult, ExecError>;
}

/// The algorithm for a configured [`Algorithm`].
pub fn for_kind(kind: Algorithm) -> Box<dyn CoSimAlgorithm> {
    match kind {
        Algorithm::GaussSeidel => Box::new(GaussSeidel::default()),
        Algorithm::Jacobi => Box::new(Jacobi::default()),
    }
}

/// Gauss–Seidel: components step one after another in dependency order, each setting its
/// inputs from the freshest outputs (already-stepped components show `t_{n+1}` values).
/// Algebraic loops are errors.
#[derive(Debug, Default)]
pub struct GaussSeidel {
    order: Vec<usize>,
}

impl CoSimAlgorithm for GaussSeidel {
    fn setup(&mut self, system: &System, _warnings: &mut Vec<String>) -> Result<(), ExecError> {
        if let Some(l) = algorithm::algebraic_loops(system).into_iter().next() {
            return Err(ExecError::AlgebraicLoop(l));
        }
        self.order = algorithm::gauss_seidel_order(system);
        Ok(())
    }

    fn order(&self) -> &[usize] {
        &self.order
    }

    fn do_step(
        &mut self,
        stage: &mut Stage,
        n: u64,
        part: u64,
        parts: u64,
    ) -> Result<StepResult, ExecError> {
        let t_n = stage.time_at(n);
        for &ci in &self.order {
            if !stage.is_active(ci, n) {
                continue;
            }
            let dt = stage.sub_step(ci, n, parts);
            let t = t_n + part as f64 * dt;
            stage.set_inputs(ci, t)?;
            match stage.do_step(ci, t, dt)? {
                StepOutcome::Completed => {}
                StepOutcome::Discarded => return Ok(StepResult::Discarded(ci)),
                StepOutcome::Terminate => {
                    stage.get_outputs(ci, t)?;
                    return Ok(StepResult::Terminate(ci));
                }
            }
            if !stage.get_outputs(ci, t)? {
                return Ok(StepResult::NonFinite {
                    component: ci,
                    time: t + dt,
                });
            }
        }
        Ok(StepResult::Done)
    }
}

/// Jacobi: every active component sets its inputs from the values at `t_n`, then all
/// step, then all publish. The one-step delay breaks algebraic loops (warnings only), but
/// doubles the coupling delay: the stiff SEA systems need h ≤ 0.5 ms with it.
#[derive(Debug, Default)]
pub struct Jacobi {
    /// Gauss–Seidel order, used by the initialization sweep only.
    order: Vec<usize>,
}

impl CoSimAlgorithm for Jacobi {
    fn setup(&mut self, system: &System, warnings: &mut Vec<String>) -> Result<(), ExecError> {
        for l in algorithm::algebraic_loops(system) {
            warnings.push(format!("{l}; Jacobi breaks it with a one-step delay"));
        }
        self.order = algorithm::gauss_seidel_order(system);
        Ok(())
    }

    fn order(&self) -> &[usize] {
        &self.order
    }

    fn do_step(
        &mut self,
        stage: &mut Stage,
        n: u64,
        part: u64,
        parts: u64,
    ) -> Result<StepResult, ExecError> {
        let t_n = stage.time_at(n);
        for ci in 0..stage.len() {
            if stage.is_active(ci, n) {
                stage.set_inputs(ci, t_n)?;
            }
        }
        let mut outcome = StepResult::Done;
        for ci in 0..stage.len() {
            if !stage.is_active(ci, n) {
                continue;
            }
            let dt = stage.sub_step(ci, n, parts);
            let t = t_n + part as f64 * dt;
            match stage.do_step(ci, t, dt)? {
                StepOutcome::Completed => {}
                StepOutcome::Discarded => return Ok(StepResult::Discarded(ci)),
                StepOutcome::Terminate => outcome = StepResult::Terminate(ci),
            }
        }
        for ci in 0..stage.len() {
            if stage.is_active(ci, n) && !stage.get_outputs(ci, t_n)? {
                return Ok(StepResult::NonFinite {
                    component: ci,
                    time: t_n + stage.sub_step(ci, n, 1),
                });
            }
        }
        Ok(outcome)
    }
}
