//! Running the binary and finding the fixtures.

use std::path::{Path, PathBuf};
use std::process::Output;

/// The workspace root.
pub(crate) fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// A scratch folder removed when dropped.
pub(crate) struct Scratch(pub(crate) PathBuf);

impl Scratch {
    pub(crate) fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("kokkaku-it-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `kokkaku ARGS` in the workspace root.
pub(crate) fn kokkaku(args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_kokkaku"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .output()
        .unwrap()
}

/// Runs `kokkaku convert INPUT --out-dir OUT --to yaml --jobs 1 --quiet` and kills it as soon
/// as `landed(OUT)` says so (looked at every 2 ms, for at most 30 s): a run interrupted half-way.
pub(crate) fn convert_killed_when(input: &Path, out: &Path, landed: impl Fn(&Path) -> bool) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_kokkaku"))
        .args([
            "convert",
            input.to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
            "--to",
            "yaml",
            "--jobs",
            "1",
            "--quiet",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(30) && !landed(out) {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

pub(crate) fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every committed scene take (not its truth file), relative to the root, sorted.
pub(crate) fn scenes() -> Vec<String> {
    let mut out = Vec::new();
    let base = root().join("fixtures/scenes");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&base)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for d in dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(Result::ok)
            .map(|e| e.path())
            .collect();
        files.sort();
        for f in files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            if !name.ends_with(".truth.yaml") && !name.ends_with(".md") {
                out.push(f.strip_prefix(root()).unwrap().display().to_string());
            }
        }
    }
    out
}

/// A YAML file read and parsed (a report or a summary the binary wrote).
pub(crate) fn yaml_file(path: impl AsRef<Path>) -> serde_yaml::Value {
    serde_yaml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The bulk summary a `convert --out-dir OUT` run wrote.
pub(crate) fn summary(out: &Path) -> serde_yaml::Value {
    yaml_file(out.join("kokkaku-summary.yaml"))
}
