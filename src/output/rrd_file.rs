//! The `.rrd` file sink of a recording.
//!
//! Rerun's own file sink hands every message to a writer thread and reports a failed
//! write only as a log line (a full disk then looks like a flush that never ends). This
//! sink encodes each message where the recording stream delivers it, with rerun's own
//! encoder, and keeps the first error for [`RrdFile::finish`] to return; finishing
//! writes the stream footer and syncs the file, so an `Ok` means the whole recording is
//! on disk. It also skips a thread hand-off per message and, uncompressed (the default
//! here), the LZ4 pass: see docs/PERFORMANCE.md.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use crate::output::rr::external::re_log_encoding::{Encoder, EncodingOptions};
use crate::output::rr::log::LogMsg;
use crate::output::rr::sink::{LogSink, SinkFlushError};
use re_build_info::CrateVersion;

struct State {
    encoder: Option<Encoder<BufWriter<File>>>,
    error: Option<String>,
}

/// A recording file being written; clones share it (one goes to the stream as its sink,
/// one stays with the caller to finish it).
#[derive(Clone)]
pub struct RrdFile(Arc<Mutex<State>>);

impl RrdFile {
    /// Creates (truncates) `path` and writes the stream header. `compressed` selects
    /// LZ4-compressed chunks, as rerun's own file sink writes them.
    pub fn create(path: &Path, compressed: bool) -> Result<Self, String> {
        let file = File::create(path).map_err(|e| e.to_string())?;
        let options = if compressed {
            EncodingOptions::PROTOBUF_COMPRESSED
        } else {
            EncodingOptions::PROTOBUF_UNCOMPRESSED
        };
        let encoder = Encoder::new_eager(CrateVersion::LOCAL, options, BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| e.to_string())?;
        Ok(Self(Arc::new(Mutex::new(State {
            encoder: Some(encoder),
            error: None,
        }))))
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock leaves the encoder in an unknown state; the
        // error below is then what `finish` reports.
        self.0.lock().unwrap_or_else(|poisoned| {
            let mut s = poisoned.into_inner();
            s.error.get_or_insert_with(|| "the recording writer panicked".into());
            s.encoder = None;
            s
        })
    }

    /// Writes the footer, flushes and syncs the file. Returns the first error of the
    /// whole recording, if any; the file is then incomplete.
    pub fn finish(&self) -> Result<(), String> {
        let mut s = self.state();
        if let Some(e) = s.error.take() {
            s.encoder = None;
            return Err(e);
        }
        let Some(mut encoder) = s.encoder.take() else {
            return Err("the recording was already closed".into());
        };
        encoder.finish().map_err(|e| e.to_string())?;
        let writer = encoder.into_inner().map_err(|e| e.to_string())?;
        let file = writer.into_inner().map_err(|e| e.error().to_string())?;
        file.sync_all().map_err(|e| e.to_string())
    }
}

impl LogSink for RrdFile {
    fn send(&self, msg: LogMsg) {
        let mut s = self.state();
        if s.error.is_some() {
            return;
        }
        let result = match s.encoder.as_mut() {
            Some(encoder) => encoder.append(&msg).map(|_| ()).map_err(|e| e.to_string()),
            None => Err("a message arrived after the recording was closed".into()),
        };
        if let Err(e) = result {
            s.error = Some(e);
            // Dropping it would try to write a footer to the failing file.
            std::mem::forget(s.encoder.take());
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut s = self.state();
        if let Some(e) = &s.error {
            return Err(SinkFlushError::failed(e.clone()));
        }
        match s.encoder.as_mut() {
            Some(encoder) => encoder
                .flush_blocking()
                .map_err(|e| SinkFlushError::failed(e.to_string())),
            None => Ok(()),
        }
    }
}

impl Drop for State {
    fn drop(&mut self) {
        // An unfinished recording (the caller returned early) is left as it is: the
        // caller removes its temporary file.
        if let Some(mut encoder) = self.encoder.take() {
            encoder.do_not_emit_footer();
            let _ = encoder.flush_blocking();
            if let Ok(mut w) = encoder.into_inner() {
                let _ = w.flush();
            }
        }
    }
}
