//! Outputs that never lie: an unwritable path or a full disk is an error naming the path,
//! and no file is left under its final name or as a temporary beside it.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{ameoba, temp_dir};

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn fails_naming(args: &[&str], path: &Path) -> String {
    names_path_and_exits_2(args, &ameoba(args), path)
}

/// The run's stderr, after checking that it exited 2 naming `path`, without a panic.
fn names_path_and_exits_2(args: &[&str], o: &std::process::Output, path: &Path) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains(&path.display().to_string()),
        "{args:?}: stderr does not name {}: {err}",
        path.display()
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn unwritable_output_paths_are_errors_naming_the_path() {
    // A regular file where a directory should be: not writable, even for root.
    let d = temp_dir("unwritable");
    let file = d.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let under = |name: &str| file.join(name);
    let scene = "scenes/prototype-turn-half-pi.toml";
    let short_run = |flag: &str, path: &Path| {
        let p = path.to_str().unwrap();
        let args = [
            "run",
            scene,
            "--set",
            "sim.duration_s=1",
            "--set",
            "measure.fit_from_s=0.5",
            flag,
            p,
        ];
        fails_naming(&args, path);
    };
    short_run("--out", &under("out"));
    short_run("--rrd", &under("x.rrd"));
    let csv = d.join("in.csv");
    std::fs::write(&csv, "a,b\n1,2\n2,3\n").unwrap();
    fails_naming(
        &[
            "plot",
            csv.to_str().unwrap(),
            "--x",
            "a",
            "--y",
            "b",
            "--out",
            under("p.png").to_str().unwrap(),
        ],
        &under("p.png"),
    );
    fails_naming(
        &[
            "sweep",
            "scenes/sweeps/fig10.toml",
            "--quiet",
            "--out",
            under("s.csv").to_str().unwrap(),
        ],
        &file,
    );
    assert_eq!(files_in(&d), vec!["a-file".to_string(), "in.csv".to_string()]);
}

/// A 64 KiB tmpfs mounted at a fresh directory, unmounted on drop; `None` where this
/// process may not mount (not root).
struct TinyDisk(PathBuf);

impl TinyDisk {
    fn mount() -> Option<TinyDisk> {
        let d = temp_dir("tinyfs");
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs", d.to_str().unwrap()])
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(TinyDisk(d))
    }
}

impl Drop for TinyDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Runs `ameoba` in a child process whose files may not grow beyond `limit_bytes`
/// (RLIMIT_FSIZE), with SIGXFSZ ignored: a write past the limit then fails with EFBIG
/// ("File too large"), the same write-error path as a full disk, for any user.
fn ameoba_with_file_size_limit(args: &[&str], limit_bytes: u64) -> std::process::Output {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(env!("CARGO_BIN_EXE_ameoba"));
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    // SAFETY: between fork and exec only async-signal-safe calls (setrlimit, signal).
    unsafe {
        c.pre_exec(move || {
            let lim = libc::rlimit {
                rlim_cur: limit_bytes as libc::rlim_t,
                rlim_max: limit_bytes as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            Ok(())
        });
    }
    c.output().expect("cannot start the ameoba binary")
}

fn fails_on_write(args: &[&str], path: &Path, limit_bytes: u64) -> String {
    let err = names_path_and_exits_2(args, &ameoba_with_file_size_limit(args, limit_bytes), path);
    assert!(
        err.contains("File too large"),
        "{args:?}: not the system's reason: {err}"
    );
    err
}

#[test]
fn a_write_that_fails_midway_is_an_error_naming_the_path() {
    // Any user: the child's files are limited to 64 KiB, so a 10 s trajectory (about
    // 100 KiB) fails part way, as on a full disk. The error names the file and the
    // system's reason; nothing is left under the final name or as a temporary.
    let d = temp_dir("fsize");
    let scene = "scenes/prototype-turn-half-pi.toml";
    let limit = 64 * 1024;
    let out = d.join("out");
    fails_on_write(
        &["run", scene, "--out", out.to_str().unwrap()],
        &out.join("trajectory.csv"),
        limit,
    );
    assert!(files_in(&out).is_empty(), "{:?}", files_in(&out));
    // A recording: its writes fail; the error names the file, nothing is left behind.
    let rrd = d.join("x.rrd");
    fails_on_write(&["run", scene, "--rrd", rrd.to_str().unwrap()], &rrd, limit);
    assert!(!rrd.exists());
    // A sweep whose journal cannot grow stops with the journal's path and writes no CSV.
    let csv = d.join("s.csv");
    let journal = d.join("s.csv.partial");
    fails_on_write(
        &[
            "sweep",
            "scenes/sweeps/fig7.toml",
            "--quiet",
            "--out",
            csv.to_str().unwrap(),
        ],
        &journal,
        512,
    );
    assert!(!csv.exists());
    assert_eq!(
        files_in(&d).iter().filter(|n| n.contains("tmp")).count(),
        0,
        "{:?}",
        files_in(&d)
    );
    // The limit is what failed: the same run without it succeeds.
    let ok = ameoba(&["run", scene, "--out", out.to_str().unwrap()]);
    assert_eq!(ok.status.code(), Some(0), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(std::fs::metadata(out.join("trajectory.csv")).unwrap().len() > limit);
}

#[test]
#[ignore = "mounts a 64 KiB tmpfs, which needs root: CI runs it (cargo test --release -- --ignored)"]
fn a_full_disk_is_an_error_naming_the_path() {
    // The real thing, as root: a disk that fills up. Without root it fails, saying so
    // (the test above covers the same write-error path for any user).
    let disk = TinyDisk::mount().unwrap_or_else(|| {
        panic!("cannot mount a 64 KiB tmpfs here (it needs root); run the tests as root or leave this one ignored")
    });
    let d = &disk.0;
    let scene = "scenes/prototype-turn-half-pi.toml";
    // 10 s of trajectory is about 100 KiB: more than the disk holds.
    let out = d.join("out");
    let err = fails_naming(
        &["run", scene, "--out", out.to_str().unwrap()],
        &out.join("trajectory.csv"),
    );
    assert!(err.contains("No space left on device"), "{err}");
    assert!(files_in(&out).is_empty(), "{:?}", files_in(&out));
    // A recording: its writes fail on the full disk; the error names the file and the
    // system's reason, and nothing is left behind.
    let rrd = d.join("x.rrd");
    let err = fails_naming(&["run", scene, "--rrd", rrd.to_str().unwrap()], &rrd);
    assert!(err.contains("No space left on device"), "{err}");
    // A sweep whose journal fills the disk stops with the journal's path.
    let err = fails_naming(
        &[
            "sweep",
            "scenes/sweeps/fig8.toml",
            "--quiet",
            "--out",
            d.join("s.csv").to_str().unwrap(),
        ],
        d,
    );
    assert!(!d.join("s.csv").exists(), "{err}");
    assert_eq!(
        files_in(d).iter().filter(|n| n.contains("tmp")).count(),
        0,
        "{:?}",
        files_in(d)
    );
}
