//! Checkpoints of the iterative MMP learners, written by an observer (as argmin does).

use super::{LearnerParams, LearnerSnapshot, Loss, TrainConfig, TrainError};
use crate::learn::{Control, IterationRecord, Observer, Snapshot};
use std::path::{Path, PathBuf};

/// The checkpoint file's format tag.
pub const CHECKPOINT_FORMAT: &str = "mmp-checkpoint/1";

/// A learner's resumable state with what it was computed from. The file (DESIGN §3) keeps
/// the format of the first checkpoints: `learner` (default `subgradient`, the only learner
/// of the first ones) and `params` are the adjacently tagged [`LearnerParams`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "CheckpointFile", into = "CheckpointFile")]
pub struct Checkpoint {
    /// The dataset it was trained on (a label: the file name for the command line).
    pub dataset: String,
    /// The learner's options as the user gave them: λ is `None` when it is chosen
    /// automatically (the same data and options choose the same λ again on resume).
    pub learner: LearnerParams,
    /// The loss as the user gave it (`None`: the data's default).
    pub loss: Option<Loss>,
    /// The loss scale as the user gave it.
    pub loss_scale: Option<f64>,
    /// The weights' signs as the user gave them ([`TrainConfig::signed_weights`]; with
    /// signed weights the state's weights are those of the complement problem).
    pub signed_weights: Option<bool>,
    /// The learner's state (`None` in a template, before the first write).
    pub state: Option<LearnerSnapshot>,
}

/// The checkpoint file as written; `S` the state (read as JSON, then typed by the learner;
/// written from a typed state or, by [`CheckpointWriter`], from the learner's own by
/// reference).
#[derive(serde::Serialize, serde::Deserialize)]
struct CheckpointFile<S = serde_json::Value> {
    format: String,
    dataset: String,
    #[serde(default = "subgradient_name")]
    learner: String,
    params: serde_json::Value,
    loss: Option<String>,
    /// The smoothed loss's σ (absent in the first checkpoints, which did not record it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    loss_sigma: Option<f64>,
    loss_scale: Option<f64>,
    /// Absent (`None`: as the user left it) in checkpoints written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    signed_weights: Option<bool>,
    state: S,
}

fn subgradient_name() -> String {
    "subgradient".into()
}

impl TryFrom<CheckpointFile> for Checkpoint {
    type Error = String;
    fn try_from(f: CheckpointFile) -> Result<Self, String> {
        if f.format != CHECKPOINT_FORMAT {
            return Err(format!(
                "format: expected \"{CHECKPOINT_FORMAT}\", found \"{}\"",
                f.format
            ));
        }
        let learner: LearnerParams = serde_json::from_value(serde_json::json!({
            "learner": f.learner,
            "params": f.params,
        }))
        .map_err(|e| format!("learner, params: {e}"))?;
        let state = match (&learner, f.state) {
            (_, serde_json::Value::Null) => None,
            (LearnerParams::Bundle(_), v) => Some(LearnerSnapshot::Bundle(
                serde_json::from_value(v).map_err(|e| format!("state: {e}"))?,
            )),
            (LearnerParams::Subgradient(_), v) => Some(LearnerSnapshot::Subgradient(
                serde_json::from_value(v).map_err(|e| format!("state: {e}"))?,
            )),
            (other, _) => {
                return Err(format!(
                    "learner: algorithm {} writes no checkpoints (bundle and subgradient do)",
                    other.algorithm().name()
                ))
            }
        };
        let loss = f
            .loss
            .map(|name| Loss::named(&name, f.loss_sigma))
            .transpose()
            .map_err(|e| format!("{}: {}", e.field, e.message))?;
        Ok(Checkpoint {
            dataset: f.dataset,
            learner,
            loss,
            loss_scale: f.loss_scale,
            signed_weights: f.signed_weights,
            state,
        })
    }
}

impl From<Checkpoint> for CheckpointFile {
    fn from(c: Checkpoint) -> Self {
        let state = c
            .state
            .as_ref()
            .map(|s| serde_json::to_value(s).unwrap_or_default())
            .unwrap_or_default();
        c.file_with(state)
    }
}

/// The options a checkpoint must agree on: all but the iteration budget and the warm start
/// (the state supersedes it).
fn comparable(p: &LearnerParams) -> LearnerParams {
    p.with_iterations(0).with_start(None)
}

impl Checkpoint {
    /// An empty checkpoint of `config` (the state is filled in by [`CheckpointWriter`]).
    pub fn template(config: &TrainConfig, dataset: &str) -> Result<Self, TrainError> {
        if !config.learner.resumable() {
            return Err(super::config_error(
                "checkpoint",
                format!(
                    "is written by algorithm bundle and subgradient only, not algorithm {}",
                    config.algorithm().name()
                ),
            ));
        }
        Ok(Checkpoint {
            dataset: dataset.into(),
            learner: config.learner.clone(),
            loss: config.loss,
            loss_scale: config.loss_scale,
            signed_weights: config.signed_weights,
            state: None,
        })
    }

    /// The file of this checkpoint with `state` as its state.
    fn file_with<S>(&self, state: S) -> CheckpointFile<S> {
        let tagged = serde_json::to_value(&self.learner).unwrap_or_default();
        CheckpointFile {
            format: CHECKPOINT_FORMAT.into(),
            dataset: self.dataset.clone(),
            learner: self.learner.algorithm().name().into(),
            params: tagged.get("params").cloned().unwrap_or_default(),
            loss: self.loss.map(|l| l.name().to_string()),
            loss_sigma: self.loss.and_then(|l| l.sigma()),
            loss_scale: self.loss_scale,
            signed_weights: self.signed_weights,
            state,
        }
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> Result<Self, TrainError> {
        Ok(crate::io::read_json(path)?)
    }

    /// The iteration its state was taken after (0 for a template).
    pub fn iteration(&self) -> usize {
        self.state.as_ref().map_or(0, LearnerSnapshot::iteration)
    }

    /// Checks that the checkpoint belongs to `config` as the user gave it, before λ is
    /// chosen (only the iteration budget may differ).
    pub(crate) fn check_config(&self, config: &TrainConfig) -> Result<(), TrainError> {
        let bad = |field, message: String| TrainError::Checkpoint { field, message };
        let (mine, theirs) = (self.learner.algorithm(), config.algorithm());
        if mine != theirs {
            return Err(bad(
                "learner",
                format!(
                    "the checkpoint is of algorithm {}, not algorithm {}",
                    mine.name(),
                    theirs.name()
                ),
            ));
        }
        if comparable(&self.learner) != comparable(&config.learner)
            || self.loss != config.loss
            || self.loss_scale != config.loss_scale
            || self.signed_weights != config.signed_weights
        {
            let params = serde_json::to_value(comparable(&self.learner))
                .ok()
                .and_then(|v| v.get("params").cloned())
                .unwrap_or_default();
            return Err(bad(
                "params",
                format!("the checkpoint was written with {params} (loss {:?}, scale {:?}, {}); resume with the same parameters (only iterations may change)", self.loss.map(|l| l.name()), self.loss_scale, match self.signed_weights {
                    Some(true) => "weights of either sign",
                    Some(false) => "nonnegative weights",
                    None => "the weights' signs not given",
                }),
            ));
        }
        Ok(())
    }

    /// The state, after checking that it fits data with `dim` weights and `n` examples
    /// (the configuration is checked by [`Checkpoint::check_config`]).
    pub(crate) fn state_for(self, dim: usize, n: usize) -> Result<LearnerSnapshot, TrainError> {
        let bad = |field, message: String| TrainError::Checkpoint { field, message };
        let state = self.state.ok_or_else(|| {
            bad(
                "state",
                "empty: the checkpoint holds no learner state".into(),
            )
        })?;
        let n_weights = state.weights().len();
        if n_weights != dim {
            return Err(bad(
                "state.weights",
                format!("{n_weights} weights, the dataset needs {dim}"),
            ));
        }
        if let LearnerSnapshot::Bundle(b) = &state {
            if b.planes.len() != n {
                return Err(bad(
                    "state.planes",
                    format!("{} examples, the dataset has {n}", b.planes.len()),
                ));
            }
        }
        Ok(state)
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
        if r.iteration % self.every == 0 && r.state != Snapshot::None {
            // the learner's state serialised where it is: no copy of it
            let file = self.checkpoint.file_with(r.state);
            if let Err(e) = crate::io::write_json(&self.path, &file) {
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
///
/// ```
/// use mmp::learn::Silent;
/// use mmp::train::{read_dataset, Checkpoint, Checkpointing, LearnerParams, SubgradientOptions};
/// use mmp::train::{TrainConfig, Training};
///
/// let data = read_dataset("examples/tabular.json".as_ref())?;
/// let config = |iterations| TrainConfig::from(LearnerParams::Subgradient(SubgradientOptions {
///     lambda: Some(0.1),
///     iterations,
///     ..Default::default()
/// }));
/// let ck = std::env::temp_dir().join("mmp-doc-training.ckpt");
/// // 20 iterations, a checkpoint every 10 …
/// Training::new(&data, &config(20))
///     .checkpoints(Checkpointing::new(Some(&ck), 10, None)?)
///     .run(&mut Silent)?;
/// // … continued to 40: the model of an uninterrupted 40-iteration run
/// let resumed = Training::new(&data, &config(40))
///     .checkpoints(Checkpointing::new(None, 10, Some(Checkpoint::read(&ck)?))?)
///     .run(&mut Silent)?;
/// let whole = Training::new(&data, &config(40)).run(&mut Silent)?;
/// assert_eq!(resumed.model.theta(), whole.model.theta());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Training<'a> {
    data: &'a super::Dataset,
    config: &'a TrainConfig,
    checkpoints: Checkpointing,
    label: String,
}

impl<'a> Training<'a> {
    /// A run of `config` on `data`: no checkpoints, the dataset named `<memory>`.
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
