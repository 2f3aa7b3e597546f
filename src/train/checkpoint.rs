//! Checkpoints of the iterative MMP learners, written by an observer (as argmin does).

use super::{Algorithm, TrainConfig, TrainError};
use crate::learn::{Control, IterationRecord, Observer, Snapshot};
use std::path::{Path, PathBuf};

/// The checkpoint file's format tag.
pub const CHECKPOINT_FORMAT: &str = "mmp-checkpoint/1";

/// A learner's resumable state with what it was computed from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    pub format: String,
    /// The dataset it was trained on (a label: the file name for the command line).
    pub dataset: String,
    /// `subgradient` (the only learner of the first checkpoints, hence the default) or
    /// `bundle`.
    #[serde(default = "subgradient_name")]
    pub learner: String,
    /// The learner's parameters.
    pub params: serde_json::Value,
    pub loss: Option<String>,
    pub loss_scale: Option<f64>,
    /// The learner's state (`LearnerState` or `BundleState`).
    pub state: serde_json::Value,
}

fn subgradient_name() -> String {
    "subgradient".into()
}

/// The learner's parameters as the user gave them: `lambda` is null when it is chosen
/// automatically (the same data and options choose the same λ again on resume).
fn params_of(c: &TrainConfig) -> serde_json::Value {
    let v = match c.algorithm {
        Algorithm::Bundle => serde_json::to_value(c.bundle_params()),
        _ => serde_json::to_value(c.subgradient_params()),
    };
    let mut v = v.unwrap_or_default();
    if let (None, Some(o)) = (c.lambda, v.as_object_mut()) {
        o.insert("lambda".into(), serde_json::Value::Null);
    }
    v
}

impl Checkpoint {
    /// An empty checkpoint of `config` (the state is filled in by [`CheckpointWriter`]).
    pub fn template(config: &TrainConfig, dataset: &str) -> Result<Self, TrainError> {
        if !matches!(config.algorithm, Algorithm::Bundle | Algorithm::Subgradient) {
            return Err(super::config_error(
                "checkpoint",
                format!(
                    "is written by algorithm bundle and subgradient only, not algorithm {}",
                    config.algorithm.name()
                ),
            ));
        }
        Ok(Checkpoint {
            format: CHECKPOINT_FORMAT.into(),
            dataset: dataset.into(),
            learner: config.algorithm.name().into(),
            params: params_of(config),
            loss: config.loss.map(|l| l.name().to_string()),
            loss_scale: config.loss_scale,
            state: serde_json::Value::Null,
        })
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> Result<Self, TrainError> {
        Ok(crate::io::read_json(path)?)
    }

    /// Checks that the checkpoint belongs to `config` as the user gave it, before λ is
    /// chosen (only the iteration budget may differ).
    pub(crate) fn check_config(&self, config: &TrainConfig) -> Result<(), TrainError> {
        let bad = |field, message: String| TrainError::Checkpoint { field, message };
        if self.format != CHECKPOINT_FORMAT {
            return Err(bad(
                "format",
                format!(
                    "expected \"{CHECKPOINT_FORMAT}\", found \"{}\"",
                    self.format
                ),
            ));
        }
        let name = config.algorithm.name();
        if self.learner != name {
            return Err(bad(
                "learner",
                format!(
                    "the checkpoint is of algorithm {}, not algorithm {name}",
                    self.learner
                ),
            ));
        }
        let comparable = |mut v: serde_json::Value| {
            if let Some(o) = v.as_object_mut() {
                o.remove("iterations");
            }
            v
        };
        if comparable(self.params.clone()) != comparable(params_of(config))
            || self.loss != config.loss.map(|l| l.name().to_string())
            || self.loss_scale != config.loss_scale
        {
            return Err(bad(
                "params",
                format!("the checkpoint was written with {} (loss {:?}, scale {:?}); resume with the same parameters (only iterations may change)", self.params, self.loss, self.loss_scale),
            ));
        }
        Ok(())
    }

    /// The state, after checking that it fits data with `dim` weights and `n` examples
    /// (the configuration is checked by [`Checkpoint::check_config`]).
    pub(crate) fn state_for(self, dim: usize, n: usize) -> Result<serde_json::Value, TrainError> {
        let bad = |field, message: String| TrainError::Checkpoint { field, message };
        let n_weights = self
            .state
            .get("weights")
            .and_then(|w| w.as_array())
            .map(|w| w.len());
        if n_weights != Some(dim) {
            return Err(bad(
                "state.weights",
                format!(
                    "{} weights, the dataset needs {dim}",
                    n_weights.unwrap_or(0)
                ),
            ));
        }
        if let Some(p) = self.state.get("planes").and_then(|p| p.as_array()) {
            if p.len() != n {
                return Err(bad(
                    "state.planes",
                    format!("{} examples, the dataset has {n}", p.len()),
                ));
            }
        }
        Ok(self.state)
    }
}

/// Writes the learner's state atomically every `every` iterations, then asks the inner
/// observer. A failed write stops the run; [`CheckpointWriter::error`] says why.
pub struct CheckpointWriter<'a> {
    path: PathBuf,
    every: usize,
    checkpoint: Checkpoint,
    inner: &'a mut dyn Observer,
    error: Option<crate::io::IoError>,
}

impl<'a> CheckpointWriter<'a> {
    /// A writer of `checkpoint` (see [`Checkpoint::template`]) to `path`.
    pub fn new(
        path: &Path,
        every: usize,
        checkpoint: Checkpoint,
        inner: &'a mut dyn Observer,
    ) -> Self {
        CheckpointWriter {
            path: path.to_path_buf(),
            every: every.max(1),
            checkpoint,
            inner,
            error: None,
        }
    }
    /// The write error that stopped the run, if any.
    pub fn error(&mut self) -> Option<crate::io::IoError> {
        self.error.take()
    }
}

impl Observer for CheckpointWriter<'_> {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        if r.iteration % self.every == 0 {
            let state = match r.state {
                Snapshot::Subgradient(s) => serde_json::to_value(s),
                Snapshot::Bundle(s) => serde_json::to_value(s),
                Snapshot::None => return self.inner.observe(r),
            };
            self.checkpoint.state = state.unwrap_or(serde_json::Value::Null);
            if let Err(e) = crate::io::write_json(&self.path, &self.checkpoint) {
                self.error = Some(e);
                return Control::Stop;
            }
        }
        self.inner.observe(r)
    }
    fn poll(&mut self) -> Control {
        self.inner.poll()
    }
}

/// Where a run keeps its checkpoints and where it continues from — the one checkpoint
/// wiring of every front end (the CLI, Python, the distributed trainer): checkpointing is an
/// observer ([`CheckpointWriter`]) around the caller's, as in argmin.
#[derive(Debug, Default)]
pub struct Checkpointing {
    path: Option<PathBuf>,
    every: usize,
    resume: Option<Checkpoint>,
}

impl Checkpointing {
    /// Checked before any work: `every` ≥ 1 and `path` (when given) writable.
    pub fn new(
        path: Option<&Path>,
        every: usize,
        resume: Option<Checkpoint>,
    ) -> Result<Self, TrainError> {
        if every == 0 {
            return Err(super::config_error(
                "checkpoint_every",
                "0: give at least 1",
            ));
        }
        if let Some(p) = path {
            crate::io::check_writable(p)?;
        }
        Ok(Checkpointing {
            path: path.map(Path::to_path_buf),
            every,
            resume,
        })
    }

    /// The checkpoint the run continues from.
    pub fn resume(&self) -> Option<&Checkpoint> {
        self.resume.as_ref()
    }

    /// Runs `fit(resume, observer)`, with a checkpoint writer around `observer` when a path
    /// was given (`label` names the dataset in the checkpoint). An error writing a
    /// checkpoint is the run's error.
    pub fn run(
        self,
        config: &TrainConfig,
        label: &str,
        observer: &mut dyn Observer,
        fit: impl FnOnce(Option<Checkpoint>, &mut dyn Observer) -> Result<super::Trained, TrainError>,
    ) -> Result<super::Trained, TrainError> {
        match &self.path {
            Some(path) => {
                let template = Checkpoint::template(config, label)?;
                let mut writer = CheckpointWriter::new(path, self.every, template, observer);
                let t = fit(self.resume, &mut writer);
                if let Some(e) = writer.error() {
                    return Err(e.into());
                }
                t
            }
            None => fit(self.resume, observer),
        }
    }
}

/// A training run with its options apart from the data and the configuration (argmin's
/// executor): `Training::new(&data, &config).checkpoints(c).label("file").run(&mut obs)`.
pub struct Training<'a> {
    data: &'a super::Dataset,
    config: &'a TrainConfig,
    checkpoints: Checkpointing,
    label: String,
}

impl<'a> Training<'a> {
    pub fn new(data: &'a super::Dataset, config: &'a TrainConfig) -> Self {
        Training {
            data,
            config,
            checkpoints: Checkpointing::default(),
            label: "<memory>".into(),
        }
    }
    /// Checkpoints to write and to continue from.
    pub fn checkpoints(mut self, checkpoints: Checkpointing) -> Self {
        self.checkpoints = checkpoints;
        self
    }
    /// The dataset's name in checkpoints (its file).
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
    /// Trains ([`super::train_from`]), reporting to `observer`. Waypoint demonstrations
    /// are completed anew each round, so their runs cannot be checkpointed (refused).
    pub fn run(self, observer: &mut dyn Observer) -> Result<super::Trained, TrainError> {
        let (data, config) = (self.data, self.config);
        let waypoints = matches!(data, super::Dataset::Grid(g) if g.has_waypoints());
        if waypoints && self.checkpoints.path.is_some() {
            return Err(super::config_error(
                "checkpoint",
                "the dataset has waypoint demonstrations, which are completed anew each round; checkpoints of them cannot be resumed",
            ));
        }
        self.checkpoints
            .run(config, &self.label, observer, |resume, obs| {
                super::train_from(data, config, resume, obs)
            })
    }
}
