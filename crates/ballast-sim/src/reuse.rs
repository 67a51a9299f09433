//! What a sweep worker keeps from one run to the next ([`Reuse`]): the parsed URDFs, the models
//! built from them, and the controllers with their workspaces (Riccati solvers, SDC matrices).
//!
//! **Contract.** A run built through a `Reuse` gives the same summary, bit for bit, as the run
//! built from scratch ([`Reuse::fresh`]), whatever ran on the worker before it: every cached
//! object is keyed by everything that determines it, and is handed out only for an equal key.
//! - A URDF ([`ModelBuilder`], parsed once) by its path and a 64-bit FNV-1a hash of the file's
//!   bytes (read every run, so a file edited during a sweep is parsed again).
//! - A model by that and the [`LoadOptions`] (locks, base→tip chain, mimic coupling, gravity,
//!   damping), compared exactly (bit patterns of the numbers, so `-0.0 ≠ 0.0`).
//! - A controller by its `[controller]` spec, the plant it was built for (the arm's model key,
//!   or the vehicle's parameters), the target state, the default horizon (`sim.duration`) and the
//!   gravity evaluation. A reused controller is [`Controller::reset`] first, which returns it to
//!   its freshly built state (`tests/sweep_reuse.rs` checks the sweep rows of every error
//!   column against fresh builds, with the controller spec changing between runs too).
//!
//! The truth arm of a `[truth]` table is built from the cached URDF spec (payload link and
//! link scales applied to the spec, `crate::truth`), not from a re-parsed text. Everything that
//! depends on the run's sampled values (the truth model, the plant, the IK target) is built per
//! run. Each cache keeps at most [`KEEP`] entries (the oldest dropped first), so memory stays flat
//! however many distinct URDFs, options or controllers a sweep goes through.
//!
//! The caches sit below `crate::setup`, which builds through them: the methods that build and
//! run a setup with a `Reuse` (`Reuse::run`, `Reuse::recycle`) are defined there.
use crate::scenario::ControllerSpec;
use crate::SimError;
use ballast_control::Controller;
use ballast_dynamics::{DynamicsError, LoadOptions, Model, ModelBuilder, Warning};
use ballast_multirotor::VehicleParams;
use nalgebra::DVector;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Entries each cache of a [`Reuse`] keeps.
pub const KEEP: usize = 4;

/// A loaded arm: the parsed URDF it came from, the model and the loader's warnings.
#[derive(Clone, Debug)]
pub struct ArmModel {
    /// The URDF as parsed (before any option), for building variants (the truth arm).
    pub spec: Arc<ModelBuilder>,
    /// The model built with the run's options.
    pub model: Arc<Model>,
    /// The loader's warnings for those options.
    pub warnings: Vec<Warning>,
}

/// What decides a built plant, and so (with the rest of [`ControllerKey`]) its controller.
#[derive(Clone, Debug, PartialEq)]
pub enum PlantKey {
    /// An arm: the URDF (path, FNV-1a 64 of its bytes) and the options it was loaded with.
    Arm {
        /// The URDF file.
        path: PathBuf,
        /// FNV-1a 64 of its bytes.
        hash: u64,
        /// `Debug` of the [`LoadOptions`] (exact: shortest round-trip digits of every number).
        options: String,
    },
    /// A multirotor: its parameters after the scenario's overrides (`Debug`, exact).
    Vehicle(String),
}

impl PlantKey {
    /// The key of a vehicle with parameters `p`.
    pub fn vehicle(p: &VehicleParams) -> PlantKey {
        PlantKey::Vehicle(format!("{p:?}"))
    }
}

/// What decides a built controller (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerKey {
    /// `Debug` of the `[controller]` spec (exact).
    spec: String,
    plant: PlantKey,
    /// Bit patterns of the target state.
    x_des: Vec<u64>,
    duration: u64,
    gravity_at_sample: bool,
}

impl ControllerKey {
    /// The key of the controller `spec` builds for `plant` with target `x_des`, default horizon
    /// `duration` (s) and the gravity evaluation flag of [`crate::setup::build_controller`].
    pub fn new(
        spec: &ControllerSpec,
        plant: &PlantKey,
        x_des: &DVector<f64>,
        duration: f64,
        gravity_at_sample: bool,
    ) -> ControllerKey {
        ControllerKey {
            spec: format!("{spec:?}"),
            plant: plant.clone(),
            x_des: x_des.iter().map(|v| v.to_bits()).collect(),
            duration: duration.to_bits(),
            gravity_at_sample,
        }
    }
}

/// Counts of what a [`Reuse`] did (for tests and the docs' throughput notes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReuseStats {
    /// URDF documents parsed.
    pub urdf_parses: usize,
    /// Models built from a parsed URDF.
    pub model_builds: usize,
    /// Controllers built.
    pub controller_builds: usize,
    /// Controllers reused (reset instead of built).
    pub controller_reuses: usize,
}

/// A worker's caches (module docs). One per thread: not shared.
pub struct Reuse {
    enabled: bool,
    specs: Vec<(PathBuf, u64, Arc<ModelBuilder>)>,
    models: Vec<(PlantKey, ArmModel)>,
    controllers: Vec<(ControllerKey, Box<dyn Controller + Send>)>,
    /// The key of the controller handed to the setup being built (returned by
    /// [`Reuse::recycle`]).
    lent: Option<ControllerKey>,
    stats: ReuseStats,
}

impl Default for Reuse {
    fn default() -> Self {
        Reuse::new()
    }
}

/// FNV-1a 64 of `bytes`.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Pushes `entry`, dropping the oldest entry beyond [`KEEP`] (`limit` entries for the
/// controllers: a run's controller and its probe share a key).
fn keep<T>(v: &mut Vec<T>, entry: T, limit: usize) {
    if v.len() >= limit {
        v.remove(0);
    }
    v.push(entry);
}

impl Reuse {
    /// Caches on: what a sweep worker uses.
    pub fn new() -> Reuse {
        Reuse {
            enabled: true,
            specs: Vec::new(),
            models: Vec::new(),
            controllers: Vec::new(),
            lent: None,
            stats: ReuseStats::default(),
        }
    }

    /// Caches off: every URDF parsed, every model and controller built for each run (what
    /// `ballast run` does; `ballast sweep --no-reuse`).
    pub fn fresh() -> Reuse {
        Reuse {
            enabled: false,
            ..Reuse::new()
        }
    }

    /// What this worker has done so far.
    pub fn stats(&self) -> ReuseStats {
        self.stats
    }

    /// The URDF at `path` loaded with `opts`, and its [`PlantKey`]: parsed unless this worker
    /// has parsed the same bytes from the same path, built unless it has built them with equal
    /// options. Errors are the loader's (as `Model::from_urdf_file` gives them).
    pub fn arm_model(
        &mut self,
        path: &Path,
        opts: &LoadOptions,
    ) -> Result<(ArmModel, PlantKey), DynamicsError> {
        let io = |e: std::io::Error| DynamicsError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let bytes = std::fs::read(path).map_err(io)?;
        let hash = fnv1a(&bytes);
        let key = PlantKey::Arm {
            path: path.to_path_buf(),
            hash,
            options: format!("{opts:?}"),
        };
        if self.enabled {
            if let Some((_, m)) = self.models.iter().find(|(k, _)| *k == key) {
                return Ok((m.clone(), key));
            }
        }
        let cached = self
            .specs
            .iter()
            .find(|(p, h, _)| self.enabled && p == path && *h == hash)
            .map(|(_, _, s)| s.clone());
        let spec = match cached {
            Some(s) => s,
            None => {
                let text = String::from_utf8(bytes).map_err(|_| {
                    io(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        "stream did not contain valid UTF-8",
                    ))
                })?;
                self.stats.urdf_parses += 1;
                let s = Arc::new(ModelBuilder::from_urdf_str(&text)?);
                if self.enabled {
                    keep(&mut self.specs, (path.to_path_buf(), hash, s.clone()), KEEP);
                }
                s
            }
        };
        self.stats.model_builds += 1;
        let loaded = spec.build(opts)?;
        let m = ArmModel {
            spec,
            model: Arc::new(loaded.model),
            warnings: loaded.warnings,
        };
        if self.enabled {
            keep(&mut self.models, (key.clone(), m.clone()), KEEP);
        }
        Ok((m, key))
    }

    /// A controller for `key`: a kept one, [`Controller::reset`], or else `build()`'s.
    pub fn controller(
        &mut self,
        key: &ControllerKey,
        build: impl FnOnce() -> Result<Box<dyn Controller + Send>, SimError>,
    ) -> Result<Box<dyn Controller + Send>, SimError> {
        if self.enabled {
            if let Some(i) = self.controllers.iter().position(|(k, _)| k == key) {
                let (_, mut c) = self.controllers.remove(i);
                c.reset();
                self.stats.controller_reuses += 1;
                return Ok(c);
            }
        }
        self.stats.controller_builds += 1;
        build()
    }

    /// Keeps `c` (built for `key`) for a later [`Reuse::controller`].
    pub fn give_back(&mut self, key: ControllerKey, c: Box<dyn Controller + Send>) {
        if self.enabled {
            keep(&mut self.controllers, (key, c), 2 * KEEP);
        }
    }

    /// The key of the controller lent to the setup being built, if it came through
    /// [`Reuse::lend`].
    pub fn lent(&self) -> Option<&ControllerKey> {
        self.lent.as_ref()
    }

    /// Notes that the controller of the setup being built has `key` ([`Reuse::recycle`]).
    pub fn lend(&mut self, key: ControllerKey) {
        self.lent = Some(key);
    }

    /// Forgets the lent key (a setup starts being built).
    pub(crate) fn clear_lent(&mut self) {
        self.lent = None;
    }

    /// Takes the key of the controller lent to the setup being built (`setup`'s
    /// `Reuse::recycle` gives the controller back under it).
    pub(crate) fn take_lent(&mut self) -> Option<ControllerKey> {
        self.lent.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_vectors() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn one_parse_per_file_and_one_build_per_options() {
        let path = ballast_testkit::repo_root().join("models/paper_arm.urdf");
        let mut r = Reuse::new();
        let a = LoadOptions::default();
        let b = LoadOptions {
            damping: ballast_dynamics::Damping::None,
            ..LoadOptions::default()
        };
        for _ in 0..3 {
            for o in [&a, &b] {
                let (m, _) = r.arm_model(&path, o).unwrap();
                let direct = Model::from_urdf_file(&path, o).unwrap();
                assert_eq!(m.model.damping(), direct.model.damping());
                assert_eq!(m.model.joint_names(), direct.model.joint_names());
            }
        }
        assert_eq!((r.stats().urdf_parses, r.stats().model_builds), (1, 2));
        let mut f = Reuse::fresh();
        for _ in 0..3 {
            f.arm_model(&path, &a).unwrap();
        }
        assert_eq!((f.stats().urdf_parses, f.stats().model_builds), (3, 3));
        let e = r
            .arm_model(Path::new("/nonexistent/arm.urdf"), &a)
            .unwrap_err();
        assert!(e.to_string().contains("/nonexistent/arm.urdf"), "{e}");
    }

    #[test]
    fn caches_stay_bounded() {
        let mut v = Vec::new();
        for i in 0..10 {
            keep(&mut v, i, KEEP);
        }
        assert_eq!(v, [6, 7, 8, 9]);
    }
}
