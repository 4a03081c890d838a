//! Output files, written to a temporary name beside the target and renamed into place
//! only when complete, so a file with the final name is never half-written.

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::data::robot::BODY_NAMES;
use crate::error::InputError;
use crate::sim::Run;

/// Writes `path` atomically: `fill` writes into a temporary file in the same directory,
/// which is flushed, synced and renamed over `path`. On any error the temporary file is
/// removed and the error names the path.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), InputError> {
    let io_err = |e: std::io::Error| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot write: {e}"),
    };
    let name = path.file_name().ok_or_else(|| InputError::Io {
        path: path.to_owned(),
        message: "not a file path".into(),
    })?;
    let tmp = path.with_file_name(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

/// Writes the trajectory as CSV: time, then pose and velocity of each body, then the
/// inputs, measured beta and phase name.
pub fn write_trajectory_csv(w: &mut dyn Write, run: &Run) -> std::io::Result<()> {
    let mut header = vec!["time_s".to_owned()];
    for b in BODY_NAMES {
        for f in ["x_m", "y_m", "theta_rad", "vx_m_s", "vy_m_s", "omega_rad_s"] {
            header.push(format!("{b}_{f}"));
        }
    }
    header.extend(["beta_cmd_rad", "beta_rad", "v1t_m_s", "v2t_m_s", "phase"].map(String::from));
    writeln!(w, "{}", header.join(","))?;
    for s in &run.samples {
        write!(w, "{}", s.time_s)?;
        for b in &s.bodies {
            write!(
                w,
                ",{},{},{},{},{},{}",
                b.pos.x, b.pos.y, b.angle_rad, b.vel.x, b.vel.y, b.omega_rad_s
            )?;
        }
        let phase = run.phases.get(s.phase).map_or("", |p| p.1.as_str());
        writeln!(
            w,
            ",{},{},{},{},{}",
            s.command.beta_rad, s.beta_rad, s.command.v1t_m_s, s.command.v2t_m_s, phase
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failing_write_names_the_path_and_leaves_the_old_file_alone() {
        let dir = std::env::temp_dir().join(format!("ameoba-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("result.csv");
        std::fs::write(&path, "old\n").unwrap();
        // The disk fills half-way through: ENOSPC from the writer.
        let e = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::from_raw_os_error(28))
        })
        .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("result.csv") && msg.contains("No space left"), "{msg}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 1, "temporary file removed: {left:?}");
        // And a complete write replaces it.
        write_atomic(&path, |w| w.write_all(b"new\n")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
