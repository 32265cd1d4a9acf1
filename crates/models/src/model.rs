//! The model interface every model implements, so one driver runs any of them.

use std::collections::BTreeMap;

use motile_mesh::QuadMesh;
use motile_mesh::io::Field;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// A time-dependent model on a mesh, advanced one step at a time by the [`crate::driver`].
///
/// Time is `steps_taken() · tau()`, computed from the integer step count so that it does not
/// drift and a restarted run sees exactly the same times.
pub trait Model {
    /// Short name, as on the command line (`"schnakenberg"`).
    fn name(&self) -> &'static str;
    /// The mesh (current coordinates for moving-domain models).
    fn mesh(&self) -> &QuadMesh;
    /// The time step τ.
    fn tau(&self) -> f64;
    /// Steps taken since the initial data.
    fn steps_taken(&self) -> usize;
    /// The model time `steps_taken() · tau()`.
    fn time(&self) -> f64 {
        self.steps_taken() as f64 * self.tau()
    }
    /// Number of scalar unknowns per step (all species and components).
    fn num_dofs(&self) -> usize;
    /// Advances one step.
    ///
    /// # Errors
    /// A [`ModelError`] with the step and time; the model's state is then unspecified, but
    /// nothing on disk is touched by the model.
    fn step(&mut self) -> Result<(), ModelError>;
    /// Named nodal fields for output (`u`, `v`, …).
    fn fields(&self) -> Vec<Field<'_>>;
    /// Diagnostics of the last step, one CSV row: `(name, value)` in a fixed order. The names
    /// are the same before the first step (the driver writes the CSV header from them); the
    /// values then may be NaN.
    fn diagnostics(&self) -> Vec<(&'static str, f64)>;
    /// Model-specific entries of `summary.json` (for example the homogeneous steady states).
    fn summary(&self) -> serde_json::Map<String, serde_json::Value> {
        serde_json::Map::new()
    }
    /// Everything needed to continue the run exactly (bit for bit) from this step.
    fn save_state(&self) -> ModelState;
    /// Restores a state saved by [`Model::save_state`] of a model built from the same
    /// configuration.
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] if the state does not belong to this model or mesh.
    fn restore_state(&mut self, state: &ModelState) -> Result<(), ModelError>;
}

/// A model's state as named vectors: what a checkpoint stores.
///
/// `f64` values are written by `serde_json` in their shortest round-trip form and read back
/// with its exact parser (the workspace enables `float_roundtrip`; the default parser may be
/// one unit in the last place off), so a checkpoint read back is bit-for-bit the state saved.
/// JSON has no NaN: `serde_json` writes it (and infinities) as `null`, which is read back as
/// NaN, so a state saved before the first step (diagnostics not yet computed) can be restored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelState {
    /// [`Model::name`] of the model that saved it.
    pub model: String,
    /// Steps taken.
    pub step: usize,
    /// Named vectors (fields, history of the time stepper, mesh coordinates, …).
    #[serde(deserialize_with = "vectors_with_nan")]
    pub vectors: BTreeMap<String, Vec<f64>>,
}

/// Reads the vectors of a [`ModelState`], `null` entries as NaN.
fn vectors_with_nan<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, Vec<f64>>, D::Error> {
    let raw = BTreeMap::<String, Vec<Option<f64>>>::deserialize(d)?;
    Ok(raw
        .into_iter()
        .map(|(k, v)| (k, v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()))
        .collect())
}

impl ModelState {
    /// A named vector that must be there, with the expected length.
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] if it is missing or has another length.
    pub fn vector(&self, name: &str, len: usize) -> Result<&[f64], ModelError> {
        let v = self
            .vectors
            .get(name)
            .ok_or_else(|| ModelError::Checkpoint {
                reason: format!("the checkpoint has no vector '{name}'"),
            })?;
        if v.len() != len {
            return Err(ModelError::Checkpoint {
                reason: format!("vector '{name}' has {} entries, expected {len}", v.len()),
            });
        }
        Ok(v)
    }
    /// A named vector as [`ModelState::vector`] that must also be finite (a field).
    ///
    /// # Errors
    /// As [`ModelState::vector`], and [`ModelError::Checkpoint`] naming the first non-finite
    /// entry.
    pub fn finite_vector(&self, name: &str, len: usize) -> Result<&[f64], ModelError> {
        let v = self.vector(name, len)?;
        match v.iter().position(|x| !x.is_finite()) {
            None => Ok(v),
            Some(i) => Err(ModelError::Checkpoint {
                reason: format!("vector '{name}' has the non-finite entry {} at {i}", v[i]),
            }),
        }
    }

    /// Checks that the history stored by [`ModelState::insert_stepper`] under `prefix` is there
    /// with vectors of length `n`, without restoring it: a model checks everything before it
    /// changes anything, so that a refused state leaves it as it was.
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] for missing or mis-sized vectors.
    pub fn check_stepper(&self, prefix: &str, n: usize) -> Result<(), ModelError> {
        for part in ["mu", "mu_old", "ku", "f_old"] {
            self.vector(&format!("{prefix}.{part}"), n)?;
        }
        Ok(())
    }

    /// Stores the history of an IMEX stepper under `prefix` (`prefix.mu`, `prefix.mu_old`,
    /// `prefix.ku`, `prefix.f_old`).
    pub fn insert_stepper<S: motile_solvers::LinearSolver>(
        &mut self,
        prefix: &str,
        stepper: &motile_solvers::ImexStepper<S>,
    ) {
        let state = stepper.state();
        self.vectors.insert(format!("{prefix}.mu"), state.mu);
        self.vectors
            .insert(format!("{prefix}.mu_old"), state.mu_old);
        self.vectors.insert(format!("{prefix}.ku"), state.ku);
        self.vectors.insert(format!("{prefix}.f_old"), state.f_old);
    }

    /// Restores into `stepper` the history stored by [`ModelState::insert_stepper`], at this
    /// state's step; `n` is the length of each vector and `tau` the time step (for errors).
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] for missing or mis-sized vectors, [`ModelError::Solver`] if
    /// the stepper refuses the state (another scheme or time step).
    pub fn restore_stepper<S: motile_solvers::LinearSolver>(
        &self,
        prefix: &str,
        stepper: &mut motile_solvers::ImexStepper<S>,
        n: usize,
        tau: f64,
    ) -> Result<(), ModelError> {
        let mut saved = stepper.state();
        saved.steps = self.step;
        saved.mu = self.vector(&format!("{prefix}.mu"), n)?.to_vec();
        saved.mu_old = self.vector(&format!("{prefix}.mu_old"), n)?.to_vec();
        saved.ku = self.vector(&format!("{prefix}.ku"), n)?.to_vec();
        saved.f_old = self.vector(&format!("{prefix}.f_old"), n)?.to_vec();
        stepper
            .restore(&saved)
            .map_err(|source| ModelError::Solver {
                step: self.step,
                time: self.step as f64 * tau,
                source,
            })
    }

    /// Checks that the state was saved by `model`.
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] otherwise.
    pub fn expect_model(&self, model: &str) -> Result<(), ModelError> {
        if self.model == model {
            Ok(())
        } else {
            Err(ModelError::Checkpoint {
                reason: format!("the checkpoint is of model '{}', not '{model}'", self.model),
            })
        }
    }
}
