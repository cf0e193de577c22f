//! Loading data and building the characters' graphs off the UI thread.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, mpsc};

use crate::data::{self, Data};
use crate::sim::drivers::Drivers;
use bpmg_core::graph::ThresholdRange;

use crate::state::DEFAULT_THRESHOLD;

/// What a job needs: a folder to load (or the built-in demo), or data already loaded.
#[derive(Clone, Debug)]
pub enum Source {
    /// Load this folder.
    Dir(PathBuf),
    /// The procedural demo figure.
    Demo,
    /// Already loaded (a rebuild at another threshold).
    Loaded(Arc<Data>),
}

/// A finished build: the data and the drivers for both methods.
#[derive(Clone, Debug)]
pub struct Built {
    /// The data.
    pub data: Arc<Data>,
    /// Makes characters.
    pub drivers: Drivers,
    /// The threshold the graphs were built at.
    pub threshold: f32,
    /// The slider's top: the data's distance bound (no threshold above it adds a transition),
    /// at least 0.5.
    pub threshold_max: f32,
}

/// Progress shared with the worker thread.
#[derive(Debug, Default)]
pub struct Progress {
    /// Done, in thousandths.
    permille: AtomicU32,
    /// What the worker is doing.
    stage: Mutex<String>,
}

impl Progress {
    /// Sets the fraction done (0..=1) and the stage text.
    pub fn set(&self, fraction: f32, stage: &str) {
        self.permille.store((fraction.clamp(0.0, 1.0) * 1000.0) as u32, Ordering::Relaxed);
        if let Ok(mut s) = self.stage.lock() {
            stage.clone_into(&mut s);
        }
    }

    /// Fraction done and stage text.
    #[must_use]
    pub fn get(&self) -> (f32, String) {
        let stage = self.stage.lock().map(|s| s.clone()).unwrap_or_default();
        (self.permille.load(Ordering::Relaxed) as f32 / 1000.0, stage)
    }
}

/// A build running on its own thread.
#[derive(Debug)]
pub struct Job {
    /// Shared progress.
    pub progress: Arc<Progress>,
    /// The threshold being built (`None`: chosen from the data).
    pub threshold: Option<f32>,
    result: mpsc::Receiver<Result<Built, String>>,
}

impl Job {
    /// Starts loading/building on a new thread.
    #[must_use]
    pub fn start(source: Source, threshold: Option<f32>) -> Self {
        let progress = Arc::new(Progress::default());
        let (send, result) = mpsc::channel();
        let p = progress.clone();
        std::thread::spawn(move || {
            // The receiver may be gone (a newer job replaced this one); nothing to do then.
            let _ = send.send(run(source, threshold, &p));
        });
        Self { progress, threshold, result }
    }

    /// The result, if the job has finished.
    pub fn poll(&self) -> Option<Result<Built, String>> {
        match self.result.try_recv() {
            Ok(r) => Some(r),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => {
                Some(Err("the build thread stopped unexpectedly".into()))
            }
        }
    }

    /// Blocks until the job finishes (offscreen rendering).
    pub fn wait(self) -> Result<Built, String> {
        self.result.recv().unwrap_or_else(|_| Err("the build thread stopped unexpectedly".into()))
    }
}

fn run(source: Source, threshold: Option<f32>, progress: &Progress) -> Result<Built, String> {
    let data = match source {
        Source::Dir(dir) => {
            progress.set(0.0, &format!("loading {}", dir.display()));
            Arc::new(data::load(&dir)?)
        }
        Source::Demo => Arc::new(Data {
            dir: PathBuf::from("(demo)"),
            set: crate::demo::motion_set(),
            warnings: Vec::new(),
        }),
        Source::Loaded(data) => data,
    };
    let range = threshold_range(&data.set);
    let threshold = match threshold {
        Some(t) => t,
        None => {
            progress.set(0.05, "choosing the threshold");
            connecting_threshold(&data.set, range)
        }
    };
    progress.set(0.1, "building graphs");
    let drivers = Drivers::build(data.clone(), threshold, &|f, stage| progress.set(0.1 + 0.9 * f, stage))?;
    progress.set(1.0, "done");
    Ok(Built { data, drivers, threshold, threshold_max: range.max.max(SLIDER_MIN_TOP) })
}

/// The lowest threshold at which the whole-body (SMG) graph covers every behaviour (keeps at
/// least [`bpmg_core::BuildConfig::coverage_floor`] of its frames) — BPMG's part graphs, which
/// also take the whole-body candidates, cover it by then too. Falls back to
/// [`DEFAULT_THRESHOLD`] when none up to the data's distance bound does.
fn connecting_threshold(set: &bpmg_core::MotionSet, range: ThresholdRange) -> f32 {
    match bpmg_core::GraphBuilder::whole_body(set).lowest_connecting(range).build() {
        Ok(graphs) => graphs.config().threshold,
        Err(_) => DEFAULT_THRESHOLD,
    }
}

/// The slider's top is never below this (a set whose distances are all small still gets room).
const SLIDER_MIN_TOP: f32 = 0.5;

/// The threshold search range for `set`: up to its distance bound (whole body, whose
/// distances are the largest).
fn threshold_range(set: &bpmg_core::MotionSet) -> ThresholdRange {
    let whole = bpmg_core::Segmentation::whole_body(set.skeleton());
    ThresholdRange::for_data(set, &whole, &bpmg_core::BuildConfig::default())
}
