//! Studies: validation against reference data, scheme comparisons (cost against accuracy). Each
//! study runs scenes through the library, writes its CSV and PNG files and returns its table as
//! markdown; the CLI only parses arguments and prints what a study returns.

pub mod accuracy;
pub mod collapse;
pub mod compare;
pub mod converge;
pub mod extremes;
pub mod heat;
pub mod lobovsky;
pub mod reference;
pub mod section;
pub mod slag;
pub mod stability;
pub mod still_water;
pub mod validate;

use crate::scene::SceneError;
use crate::sim::{SimError, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Why a study could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A run could not be set up or failed in a way the study cannot report as a row.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Reference data, a plot or an argument of the study.
    #[error("{0}")]
    Study(String),
}

/// Creates the output directory `dir`.
pub fn create_dir(dir: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir).map_err(|source| StudyError::Io {
        path: dir.display().to_string(),
        source,
    })
}

/// Writes `text` to `path`.
pub fn write(path: &Path, text: &str) -> Result<(), StudyError> {
    std::fs::write(path, text).map_err(|source| StudyError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// A file of the project (`cases/…`, `validation/…`): relative to the working directory if it is
/// there, else to the source tree the binary was built from.
pub fn project_path(rel: &str) -> PathBuf {
    let here = PathBuf::from(rel);
    if here.exists() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
    }
}

/// The schemes a study runs: the given ones, or all of them.
pub fn schemes_or_all(schemes: &[String]) -> Vec<String> {
    if schemes.is_empty() {
        crate::fluid::SchemeKind::ALL
            .iter()
            .map(|k| k.name().to_string())
            .collect()
    } else {
        schemes.to_vec()
    }
}

/// Steps `sim` to its `t_end`, calling `after` after every step; returns why the run stopped
/// early (a stop rule's message, or `interrupted` when `stop` is set), `None` when it completed.
pub fn step_to_end<const D: usize>(
    sim: &mut Simulation<D>,
    stop: &AtomicBool,
    mut after: impl FnMut(&Simulation<D>),
) -> Option<String> {
    let t_end = sim.scene.time.t_end;
    while sim.t < t_end * (1.0 - 1e-12) {
        if stop.load(Ordering::Relaxed) {
            return Some("interrupted".to_string());
        }
        if let Err(e) = sim.step_once() {
            return Some(e.to_string());
        }
        after(sim);
    }
    None
}

/// A run file and the scene it ran, for the probes that read a run's frames.
pub fn open_run(path: &Path) -> Result<(crate::output::RunFile, crate::scene::Scene), StudyError> {
    let err = |e: crate::output::OutputError| StudyError::Study(e.to_string());
    let file = crate::output::RunFile::open(path).map_err(err)?;
    let text = file.scene_text().map_err(err)?;
    let scene = crate::scene::Scene::parse(&text, &path.display().to_string(), &[])?;
    Ok((file, scene))
}

/// The frame of `file` (read from `path`) at or before `time`, the last one if None.
pub fn frame_of(
    file: &crate::output::RunFile,
    path: &Path,
    time: Option<f64>,
) -> Result<crate::output::Frame, StudyError> {
    file.frame_at(time)
        .map_err(|e| StudyError::Study(e.to_string()))?
        .ok_or_else(|| {
            StudyError::Study(match time {
                Some(t) => format!("{} has no frame at or before t = {t} s", path.display()),
                None => format!("{} has no frame", path.display()),
            })
        })
}
