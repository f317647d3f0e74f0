//! Helpers shared by every integration test: running the real binary, scratch directories,
//! comparing tables, the spectral estimators of the field tests ([`spectral`]) and the
//! rigid-road truck of the vehicle tests ([`rigid_road`]).
#![allow(dead_code)]

pub mod rigid_road;
pub mod spectral;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use wvb::output::table::{read_parquet, Column, Table};

/// The wvb binary under test.
pub fn wvb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wvb"))
}

/// A path in the source tree.
pub fn repo(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// A fresh (removed) scratch directory named after the test binary, the process and `name`; the
/// directory itself is not created.
pub fn tmp(name: &str) -> PathBuf {
    let exe = std::env::current_exe().ok();
    let bin = exe
        .as_ref()
        .and_then(|p| p.file_stem())
        .map(|s| {
            s.to_string_lossy()
                .split('-')
                .next()
                .unwrap_or("t")
                .to_string()
        })
        .unwrap_or_else(|| "t".into());
    let d = std::env::temp_dir().join(format!("wvb-{bin}-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

/// A fresh scratch directory that exists.
pub fn tmp_dir(name: &str) -> PathBuf {
    let d = tmp(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs a command that must succeed; returns its stdout.
pub fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "command failed:\n{}", text(&out));
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// Runs a command that must fail without a panic; returns its exit code and stderr.
pub fn fails(cmd: &mut Command) -> (i32, String) {
    let out = cmd.output().unwrap();
    assert!(!out.status.success(), "command succeeded:\n{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!err.contains("panicked"), "panic: {err}");
    (out.status.code().unwrap_or(-1), err)
}

/// Runs a command that must succeed; returns its stdout and stderr.
pub fn ok_both(cmd: &mut Command) -> (String, String) {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "command failed:\n{}", text(&out));
    (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// The JSON on a successful command's stdout.
pub fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", text(out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Tables equal value for value (NaN equal to NaN, bit-identical otherwise), metadata aside.
pub fn assert_same(a: &Table, b: &Table, what: &str) {
    assert_same_except(a, b, what, &[]);
}

/// As [`assert_same`], skipping the values (not the names) of the columns in `ignore`.
pub fn assert_same_except(a: &Table, b: &Table, what: &str, ignore: &[&str]) {
    assert_eq!(a.columns.len(), b.columns.len(), "{what}: column count");
    for ((na, ca), (nb, cb)) in a.columns.iter().zip(&b.columns) {
        assert_eq!(na, nb, "{what}: column names");
        if ignore.contains(&na.as_str()) {
            continue;
        }
        match (ca, cb) {
            (Column::F64(x), Column::F64(y)) => {
                assert_eq!(x.len(), y.len(), "{what}: {na} length");
                for (i, (u, v)) in x.iter().zip(y).enumerate() {
                    assert!(
                        u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()),
                        "{what}: {na}[{i}] {u} vs {v}"
                    );
                }
            }
            _ => assert_eq!(ca, cb, "{what}: column {na}"),
        }
    }
}

/// Tables equal except for the columns that measure the machine (CPU time).
pub fn assert_same_results(a: &Table, b: &Table, what: &str) {
    let strip = |t: &Table| Table {
        columns: t
            .columns
            .iter()
            .filter(|(n, _)| n != "cpu_s")
            .cloned()
            .collect(),
        metadata: Default::default(),
    };
    assert_same(&strip(a), &strip(b), what);
}

/// `DIR/samples.parquet`.
pub fn samples(dir: &Path) -> Table {
    read_parquet(&dir.join("samples.parquet")).unwrap()
}

/// `DIR/manifest.json` as JSON.
pub fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

/// Whether python3 with pyarrow is available (CI installs it; elsewhere tests say they skip).
pub fn have_pyarrow() -> bool {
    let have = Command::new("python3")
        .args(["-c", "import pyarrow"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !have {
        assert!(std::env::var("CI").is_err(), "pyarrow is required in CI");
        eprintln!("skipped: python3 with pyarrow is not installed");
    }
    have
}

/// Writes a scenario derived from `base` (a file in the source tree) with text replacements into
/// `dir`, keeping relative paths valid by resolving them against the source tree; returns its
/// path.
pub fn scenario_variant(base: &str, dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(repo(base)).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "`{a}` is not in {base}");
        text = text.replacen(a, b, 1);
    }
    // relative record and fleet paths that name files beside the base scenario resolve against
    // its directory; others stay relative to the variant's directory
    let base_dir = repo(base).parent().unwrap().to_path_buf();
    for key in ["records = \"", "fleet = \""] {
        if let Some(p) = text.find(key) {
            let start = p + key.len();
            let end = start + text[start..].find('"').unwrap();
            let rel = text[start..end].to_string();
            let abs = base_dir.join(&rel);
            if !Path::new(&rel).is_absolute() && abs.exists() {
                text.replace_range(start..end, &abs.to_string_lossy());
            }
        }
    }
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}
