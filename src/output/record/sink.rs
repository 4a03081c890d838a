//! Where a recording goes: the temporary file name, the check that a finished `.rrd`
//! ends with rerun's footer, and the check that a viewer is listening before streaming.

use super::*;

/// Whether a finished `.rrd` file ends with rerun's stream footer (`RRF2`, `FOOT`, a
/// 32-bit count), i.e. its writer got to the end.
pub(super) fn ends_with_rrd_footer(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let mut tail = [0u8; 12];
    std::fs::File::open(path)
        .and_then(|mut f| {
            f.seek(SeekFrom::End(-12))?;
            f.read_exact(&mut tail)
        })
        .is_ok()
        && &tail[0..4] == b"RRF2"
        && &tail[4..8] == b"FOOT"
}

pub(super) fn temp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "recording.rrd".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Checks that something listens at a gRPC viewer address before streaming to it, so a
/// missing viewer is a clear error instead of a silent, buffered stream.
pub(super) fn check_listening(addr: &str) -> Result<(), InputError> {
    let bad = |m: String| InputError::Cli {
        flag: "--connect".into(),
        message: m,
    };
    let rest = addr
        .strip_prefix("rerun+http://")
        .or_else(|| addr.strip_prefix("rerun+https://"))
        .or_else(|| addr.strip_prefix("rerun://"))
        .ok_or_else(|| bad(format!("`{addr}` is not a viewer address like {DEFAULT_CONNECT}")))?;
    let host_port = rest.split('/').next().unwrap_or(rest);
    use std::net::ToSocketAddrs;
    let sockets: Vec<_> = host_port
        .to_socket_addrs()
        .map_err(|e| bad(format!("`{addr}`: cannot resolve {host_port}: {e}")))?
        .collect();
    let ok = sockets
        .iter()
        .any(|s| std::net::TcpStream::connect_timeout(s, std::time::Duration::from_millis(500)).is_ok());
    if ok {
        Ok(())
    } else {
        Err(bad(format!(
            "no Rerun viewer is listening at {addr}; start one with `rerun` (viewer {VIEWER_VERSION}: \
             `pip install rerun-sdk=={VIEWER_VERSION}`), or record to a file with --rrd"
        )))
    }
}
