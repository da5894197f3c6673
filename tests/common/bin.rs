//! The real `epas-tuner` binary as the integration tests run it: a temporary folder per test,
//! running a command, and the checks of its exit code and messages (exit 0; exit 2 with
//! "error:" and no panic).

// Each test binary that includes this uses a part of it.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::fs;
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh directory under the system temp dir, unique per process and call, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// `epas-{prefix}-{name}-{pid}-{n}`.
    pub fn new(prefix: &str, name: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "epas-{prefix}-{name}-{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("create a temp dir");
        TempDir(dir)
    }

    pub fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

pub fn epas<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_epas-tuner"))
        .args(args)
        .output()
        .expect("the binary starts")
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Exit code `code`, or a failure that shows what the command printed.
pub fn assert_exit(out: &Output, code: i32, what: &str) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "{what}: exit {:?}\nstdout: {}\nstderr: {}",
        out.status.code(),
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// Exit code 0; returns stdout.
pub fn assert_ok(out: &Output, what: &str) -> String {
    assert_exit(out, 0, what);
    text(&out.stdout)
}

/// Exit code 2, no panic, and stderr names every fragment; returns stderr.
pub fn assert_bad_input(out: &Output, what: &str, fragments: &[&str]) -> String {
    assert_exit(out, 2, what);
    let stderr = text(&out.stderr);
    assert!(!stderr.contains("panicked"), "{what}: panicked\n{stderr}");
    assert!(stderr.starts_with("error:"), "{what}: {stderr}");
    for f in fragments {
        assert!(stderr.contains(f), "{what}: stderr lacks {f:?}\n{stderr}");
    }
    stderr
}
