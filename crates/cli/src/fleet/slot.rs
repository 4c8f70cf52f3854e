//! What one log of a multi-log run hands back to the runner instead of committing and
//! printing: its staged files, its result as JSON, its notes ([`crate::commands::Context`]
//! holds the slot).

use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

use serde::Serialize;

use crate::io::OutputError;
use crate::io::output::Outputs;

/// The slot one log's run fills; cloned into its [`crate::commands::Context`].
#[derive(Debug, Clone, Default)]
pub struct LogSlot(Arc<Mutex<Captured>>);

/// What a run left in its slot.
#[derive(Debug, Default)]
pub struct Captured {
    /// The files it staged (not yet visible).
    pub files: Option<Outputs>,
    /// Its result, serialized as its `--json` / `results.json` would be.
    pub result: Option<serde_json::Value>,
    /// The lines it would have printed on standard error.
    pub notes: Vec<String>,
}

impl LogSlot {
    fn lock(&self) -> MutexGuard<'_, Captured> {
        // A run that panicked holding the lock left nothing half-done in it worth refusing.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Keeps a line the run would have printed on standard error.
    pub fn note(&self, text: &str) {
        self.lock().notes.push(text.to_string());
    }

    /// Takes the run's staged files and result; returns where the files will be.
    pub fn capture<T: Serialize + ?Sized>(
        &self,
        files: Outputs,
        result: &T,
    ) -> Result<Vec<PathBuf>, OutputError> {
        let value = serde_json::to_value(result).map_err(|cause| OutputError::Json {
            path: PathBuf::from("<json>"),
            cause,
        })?;
        let paths = files.staged_paths();
        let mut c = self.lock();
        c.files = Some(files);
        c.result = Some(value);
        Ok(paths)
    }

    /// Empties the slot.
    pub fn take(&self) -> Captured {
        std::mem::take(&mut *self.lock())
    }
}
