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
    /// Advances one step: afterwards [`Model::steps_taken`] must be one more (the driver
    /// refuses a step that does not count itself, which would otherwise loop forever).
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
    /// The mesh and parameters this model's states belong to (what [`Model::save_state`]
    /// records and [`Model::restore_state`] checks), so that a checkpoint can be checked
    /// before anything is changed ([`crate::driver::check_resumable`]). `None`, the default,
    /// for a model that records none.
    fn fingerprint(&self) -> Option<&Fingerprint> {
        None
    }
    /// Everything needed to continue the run exactly (bit for bit) from this step, with the
    /// [`Fingerprint`] of the mesh and parameters it belongs to.
    fn save_state(&self) -> ModelState;
    /// Restores a state saved by [`Model::save_state`] of a model built from the same
    /// configuration, step count included ([`Model::steps_taken`] is then `state.step`, which
    /// [`crate::driver::resume`] checks).
    ///
    /// The state's [`Fingerprint`] must be this model's: a state saved on another mesh (even
    /// one with as many vertices) or with other parameters is refused, naming what differs. A
    /// state without a fingerprint (a checkpoint written before motile recorded them) is
    /// restored without that check.
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] if the state does not belong to this model, mesh or
    /// parameters, or lacks a vector; the model is then unchanged.
    fn restore_state(&mut self, state: &ModelState) -> Result<(), ModelError>;
}

/// A model's state as named vectors: what a checkpoint stores.
///
/// `f64` values are written by `serde_json` in their shortest round-trip form and read back
/// with its exact parser (the workspace enables `float_roundtrip`; the default parser may be
/// one unit in the last place off), so a checkpoint read back is bit-for-bit the state saved.
/// JSON has no NaN: `serde_json` writes it (and infinities) as `null`, which is read back as
/// NaN, so a state saved before the first step (diagnostics not yet computed) can be restored.
///
/// The [`Fingerprint`] records the mesh and the parameters of the model that saved the state,
/// so that [`Model::restore_state`] can refuse a state of another run. It is optional in the
/// file (`#[serde(default)]`): a checkpoint written before it existed still reads, with `None`,
/// and is restored unchecked (the CLI's `--resume` compares the configurations first anyway).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelState {
    /// [`Model::name`] of the model that saved it.
    pub model: String,
    /// Steps taken.
    pub step: usize,
    /// The mesh and parameters of the model that saved it; `None` in a checkpoint written
    /// before fingerprints were recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingerprint: Option<Fingerprint>,
    /// Named vectors (fields, history of the time stepper, mesh coordinates, …).
    #[serde(deserialize_with = "vectors_with_nan")]
    pub vectors: BTreeMap<String, Vec<f64>>,
}

/// What a [`ModelState`] belongs to: the model's mesh and its resolved parameters.
///
/// The mesh is recorded by its sizes, [`QuadMesh::connectivity_key`] (the cells) and a hash of
/// the bits of its reference and current coordinates ([`Fingerprint::coordinates_key`]): a
/// checkpoint restored on a mesh with the same number of vertices but other cells, or the same
/// cells with moved vertices, would continue a run that never was. The parameters are stored
/// as they are (a JSON value, keys as in the configuration: `params.gamma`, `time.tau`,
/// `numerics.solver.method`, …), so that a refusal can name the parameter and both values; it
/// is a few hundred bytes next to the state's vectors. Both hashes are FNV-1a over 64-bit
/// words, the same in every run and on every machine (no `RandomState`). A model builds its
/// fingerprint once, from the mesh it is built on: a moving-domain model keeps that one, its
/// current coordinates being part of its state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Cells of the mesh.
    pub cells: usize,
    /// [`QuadMesh::connectivity_key`] of the mesh.
    pub connectivity: u64,
    /// [`Fingerprint::coordinates_key`] of the mesh.
    pub coordinates: u64,
    /// The resolved parameters: everything the steps depend on but the mesh and the state
    /// (for motile's models: `params`, `time.tau`, `time.scheme` and `numerics` of the
    /// configuration; not the initial data, which the state replaces, nor the end time or the
    /// output).
    pub parameters: serde_json::Value,
}

/// The parameters the fingerprints of motile's models record: `params`, `time.tau`,
/// `time.scheme` and `numerics` of the configuration, under those keys.
#[derive(Serialize)]
pub(crate) struct RunParameters<'a, P: Serialize, N: Serialize> {
    /// The model's parameters (`params`).
    pub params: &'a P,
    /// The time step and scheme (`time.tau`, `time.scheme`).
    pub time: TimeStep,
    /// Quadrature and solvers (`numerics`).
    pub numerics: &'a N,
}

/// The part of the time configuration that the steps depend on.
#[derive(Serialize)]
pub(crate) struct TimeStep {
    /// τ.
    pub tau: f64,
    /// The IMEX scheme.
    pub scheme: motile_solvers::ImexScheme,
}

/// FNV-1a over 64-bit words (as [`QuadMesh::connectivity_key`]).
fn fnv_words(words: impl IntoIterator<Item = u64>) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    words
        .into_iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, w| (h ^ w).wrapping_mul(PRIME))
}

impl Fingerprint {
    /// The fingerprint of a model on `mesh` with `parameters` (any serialisable value: a
    /// struct or a `serde_json::json!` object whose keys name the parameters in errors).
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] if `parameters` cannot be represented as JSON (a map with
    /// non-string keys, a non-finite float).
    pub fn new(mesh: &QuadMesh, parameters: &impl Serialize) -> Result<Self, ModelError> {
        let parameters = serde_json::to_value(parameters).map_err(|e| ModelError::Checkpoint {
            reason: format!("cannot record the parameters: {e}"),
        })?;
        if let Some((key, _)) = leaves(&parameters).into_iter().find(|(_, v)| v.is_null()) {
            // serde_json writes a non-finite float as null: it could not be compared.
            return Err(ModelError::Checkpoint {
                reason: format!("cannot record the parameters: {key} is not a finite number"),
            });
        }
        Ok(Self {
            vertices: mesh.num_vertices(),
            cells: mesh.num_cells(),
            connectivity: mesh.connectivity_key(),
            coordinates: Self::coordinates_key(mesh),
            parameters,
        })
    }

    /// A hash of the bits of the mesh's reference and current coordinates (FNV-1a over their
    /// `f64::to_bits`, after the number of vertices): stable across runs and machines, and
    /// different for meshes whose coordinates differ in any bit (bar a hash collision). One
    /// pass over the vertices.
    pub fn coordinates_key(mesh: &QuadMesh) -> u64 {
        let points = mesh.reference_vertices().iter().chain(mesh.vertices());
        fnv_words(
            std::iter::once(mesh.num_vertices() as u64)
                .chain(points.flat_map(|p| [p.x.to_bits(), p.y.to_bits()])),
        )
    }
}

/// The leaves of a JSON value as `(dotted key, value)`, in key order (objects are sorted maps;
/// array elements are keyed by their index).
fn leaves(v: &serde_json::Value) -> Vec<(String, &serde_json::Value)> {
    fn walk<'a>(
        prefix: &str,
        v: &'a serde_json::Value,
        out: &mut Vec<(String, &'a serde_json::Value)>,
    ) {
        let key = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        match v {
            serde_json::Value::Object(m) if !m.is_empty() => {
                for (k, x) in m {
                    walk(&key(k), x, out);
                }
            }
            serde_json::Value::Array(a) if !a.is_empty() => {
                for (i, x) in a.iter().enumerate() {
                    walk(&key(&i.to_string()), x, out);
                }
            }
            _ => out.push((prefix.to_string(), v)),
        }
    }
    let mut out = Vec::new();
    walk("", v, &mut out);
    out
}

/// The first key (in key order) whose value differs between two parameter sets, with both
/// values (`None` where a set does not have the key).
fn first_difference<'a>(
    saved: &'a serde_json::Value,
    now: &'a serde_json::Value,
) -> Option<(
    String,
    Option<&'a serde_json::Value>,
    Option<&'a serde_json::Value>,
)> {
    let a: BTreeMap<String, &serde_json::Value> = leaves(saved).into_iter().collect();
    let b: BTreeMap<String, &serde_json::Value> = leaves(now).into_iter().collect();
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter().find_map(|k| {
        let (x, y) = (a.get(k).copied(), b.get(k).copied());
        (x != y).then(|| (k.clone(), x, y))
    })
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
    /// with finite vectors of length `n`, without restoring it: a model checks everything
    /// before it changes anything, so that a refused state leaves it as it was. (Before, a
    /// non-finite entry was noticed only by the stepper's restore, after the model's first
    /// stepper had been restored.)
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] for missing, mis-sized or non-finite vectors.
    pub fn check_stepper(&self, prefix: &str, n: usize) -> Result<(), ModelError> {
        for part in ["mu", "mu_old", "ku", "f_old"] {
            self.finite_vector(&format!("{prefix}.{part}"), n)?;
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
    /// [`ModelError::Checkpoint`] for missing or mis-sized vectors, and when the stepper
    /// refuses the state (a non-finite vector, a step count no run reaches such as
    /// `usize::MAX`, another scheme or time step), with the stepper's reason. The stepper is
    /// then unchanged.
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
        // The saved state does not fit this stepper: a bad checkpoint, not a failed step (the
        // error used to be ModelError::Solver with the checkpoint's bogus step and time).
        stepper
            .restore(&saved)
            .map_err(|source| ModelError::Checkpoint {
                reason: format!(
                    "the time-stepper history '{prefix}' saved at step {} (t = {}) is refused: \
                     {source}",
                    self.step,
                    crate::error::Num(self.step as f64 * tau)
                ),
            })
    }

    /// Checks that the state was saved on the mesh and with the parameters of `expected` (the
    /// restoring model's fingerprint); a state without a fingerprint (a checkpoint written
    /// before they were recorded) passes unchecked.
    ///
    /// # Errors
    /// [`ModelError::Checkpoint`] naming what differs: the mesh's sizes, its cells, its
    /// coordinates, or the first parameter that differs with both values.
    pub fn expect_fingerprint(&self, expected: &Fingerprint) -> Result<(), ModelError> {
        let Some(saved) = &self.fingerprint else {
            return Ok(());
        };
        let refuse = |reason: String| Err(ModelError::Checkpoint { reason });
        if (saved.vertices, saved.cells) != (expected.vertices, expected.cells) {
            return refuse(format!(
                "the checkpoint was saved on a mesh of {} vertices and {} cells, this model's \
                 mesh has {} and {}",
                saved.vertices, saved.cells, expected.vertices, expected.cells
            ));
        }
        if saved.connectivity != expected.connectivity {
            return refuse(format!(
                "the checkpoint was saved on another mesh: as many vertices ({}) and cells ({}), \
                 but other cells (connectivity key {:#018x}, this mesh {:#018x})",
                saved.vertices, saved.cells, saved.connectivity, expected.connectivity
            ));
        }
        if saved.coordinates != expected.coordinates {
            return refuse(format!(
                "the checkpoint was saved on another mesh: the same cells, but other vertex \
                 coordinates (coordinates key {:#018x}, this mesh {:#018x})",
                saved.coordinates, expected.coordinates
            ));
        }
        if let Some((key, before, now)) = first_difference(&saved.parameters, &expected.parameters)
        {
            let show =
                |v: Option<&serde_json::Value>| v.map_or("not set".into(), |v| v.to_string());
            return refuse(format!(
                "the checkpoint was saved with other parameters: {key} = {} there, {} in this model",
                show(before),
                show(now)
            ));
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The coordinates key is pinned (the value checked independently: FNV-1a of the vertex
    /// count and the coordinates' bits, reference then current): it is written into
    /// checkpoints, so a change of the hash would make every existing checkpoint look like one
    /// of another mesh.
    #[test]
    fn coordinates_key_is_stable_and_sees_every_bit() {
        let points = [
            [0.0, 0.0],
            [0.5, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [0.5, 1.0],
            [1.0, 1.0],
        ];
        let mesh = QuadMesh::new(
            points
                .iter()
                .map(|&[x, y]| motile_mesh::Point2::new(x, y))
                .collect(),
            vec![[0, 1, 4, 3], [1, 2, 5, 4]],
        )
        .unwrap();
        assert_eq!(Fingerprint::coordinates_key(&mesh), 0xf787_9c4f_b03c_fbd9);
        let mut v = mesh.vertices().to_vec();
        v[4].y = f64::from_bits(v[4].y.to_bits() ^ 1);
        let moved = QuadMesh::new(v.clone(), mesh.cells().to_vec()).unwrap();
        assert_ne!(
            Fingerprint::coordinates_key(&moved),
            Fingerprint::coordinates_key(&mesh)
        );
        // The reference coordinates count too (a moved mesh keeps its labels).
        let mut relabelled = mesh.clone();
        relabelled.set_reference(v).unwrap();
        assert_ne!(
            Fingerprint::coordinates_key(&relabelled),
            Fingerprint::coordinates_key(&mesh)
        );
    }

    /// Parameters are compared leaf by leaf, a key only one side has is "not set", and a
    /// non-finite parameter (JSON has none) cannot be recorded.
    #[test]
    fn parameters_are_compared_by_key() {
        let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
        let fp = |p: &BTreeMap<&str, f64>| Fingerprint::new(&mesh, p).unwrap();
        let a = fp(&BTreeMap::from([("c", 2.0), ("tau", 0.1)]));
        let state = ModelState {
            model: "m".into(),
            step: 0,
            fingerprint: Some(a.clone()),
            vectors: BTreeMap::new(),
        };
        state.expect_fingerprint(&a).unwrap();
        let reason = |b: &Fingerprint| match state.expect_fingerprint(b) {
            Err(ModelError::Checkpoint { reason }) => reason,
            other => panic!("{other:?}"),
        };
        let b = fp(&BTreeMap::from([("c", 2.0), ("tau", 0.2)]));
        assert!(reason(&b).contains("tau = 0.1 there, 0.2 in this model"));
        let c = fp(&BTreeMap::from([("c", 2.0), ("d", 1.0), ("tau", 0.1)]));
        assert!(reason(&c).contains("d = not set there, 1.0 in this model"));
        match Fingerprint::new(&mesh, &BTreeMap::from([("c", f64::NAN)])) {
            Err(ModelError::Checkpoint { reason }) => {
                assert!(reason.contains("c is not a finite number"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
        // A state without a fingerprint passes.
        let old = ModelState {
            fingerprint: None,
            ..state
        };
        old.expect_fingerprint(&b).unwrap();
    }

    /// Nested objects and arrays are walked down to dotted keys; an empty object or array is a
    /// leaf of its own, so adding or removing one is a difference, and arrays are compared by
    /// element.
    #[test]
    fn leaves_walk_nested_values_and_keep_empty_ones() {
        use serde_json::json;
        let v = json!({"a": {"b": 1, "c": [2, 3]}, "e": {}, "f": [], "g": [[]]});
        let found: Vec<(String, serde_json::Value)> = leaves(&v)
            .into_iter()
            .map(|(k, x)| (k, x.clone()))
            .collect();
        let expected = [
            ("a.b", json!(1)),
            ("a.c.0", json!(2)),
            ("a.c.1", json!(3)),
            ("e", json!({})),
            ("f", json!([])),
            ("g.0", json!([])),
        ]
        .map(|(k, x)| (k.to_string(), x));
        assert_eq!(found, expected);
        let key =
            |a: serde_json::Value, b: serde_json::Value| first_difference(&a, &b).map(|d| d.0);
        assert_eq!(
            key(json!({"a": {}, "b": 1}), json!({"b": 1})),
            Some("a".into())
        );
        assert_eq!(
            key(json!({"b": 1}), json!({"a": [], "b": 1})),
            Some("a".into())
        );
        assert_eq!(
            key(json!({"a": [1, 2]}), json!({"a": [1, 3]})),
            Some("a.1".into())
        );
        assert_eq!(key(json!({"a": [1, 2]}), json!({"a": [1, 2]})), None);
    }
}
