//! The house rules, checked on the source text: one copy of each shared word and rule, typed
//! errors, dependencies down the pipeline the crate documentation states, and citations of
//! docs/validation.md rather than references outside the repository.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::repo;

/// Every `.rs` file below `dir`, with its text.
fn sources(dir: &str) -> Vec<(PathBuf, String)> {
    fn walk(d: &Path, out: &mut Vec<(PathBuf, String)>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push((p.clone(), std::fs::read_to_string(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(&repo(dir), &mut out);
    out.sort();
    out
}

fn rel(p: &Path) -> String {
    p.strip_prefix(repo(""))
        .unwrap()
        .to_string_lossy()
        .to_string()
}

/// Lines of code (comments dropped) with their file and number.
fn code_lines(dir: &str) -> Vec<(String, usize, String)> {
    let mut out = Vec::new();
    for (p, text) in sources(dir) {
        for (i, l) in text.lines().enumerate() {
            let code = l.split("//").next().unwrap_or("").to_string();
            if !code.trim().is_empty() {
                out.push((rel(&p), i + 1, code));
            }
        }
    }
    out
}

fn fail_on(found: Vec<String>, rule: &str) {
    assert!(found.is_empty(), "{rule}:\n{}", found.join("\n"));
}

#[test]
fn one_gravity_constant() {
    // 9.81 appears only as the weigh-in-motion writers' kg factor (traffic::wim), and the
    // acceleration of gravity only as shared::GRAVITY
    let found: Vec<String> = code_lines("src")
        .into_iter()
        .filter(|(f, _, l)| {
            gravity_literal(l)
                && !(f == "src/shared/mod.rs" && l.contains("pub const GRAVITY"))
                && !(f == "src/traffic/wim.rs" && l.contains("pub const WIM_KG_TO_N"))
        })
        .map(|(f, n, l)| format!("{f}:{n}: {}", l.trim()))
        .collect();
    fail_on(found, "a gravity literal outside shared::GRAVITY");
    assert_eq!(wvb::shared::GRAVITY, 9.80665);
}

/// A literal 9.81 or 9.806… (not a digit string that merely contains it).
fn gravity_literal(l: &str) -> bool {
    let b = l.as_bytes();
    ["9.81", "9.806"].iter().any(|pat| {
        l.match_indices(pat).any(|(i, _)| {
            let before = i.checked_sub(1).map(|k| b[k]);
            let after = b.get(i + pat.len()).copied();
            !before.is_some_and(|c| c.is_ascii_digit() || c == b'.')
                && (pat.len() == 5 || !after.is_some_and(|c| c.is_ascii_digit()))
        })
    })
}

/// Whether a line names a `Result<…, String>` (the error type a String).
fn string_error(l: &str) -> bool {
    l.match_indices("Result<").any(|(i, _)| {
        let rest = &l[i + 7..];
        let mut depth = 1;
        let mut last_comma = None;
        for (k, c) in rest.char_indices() {
            match c {
                '<' | '(' => depth += 1,
                '>' | ')' => {
                    depth -= 1;
                    if depth == 0 {
                        return last_comma
                            .is_some_and(|c: usize| rest[c + 1..k].trim() == "String");
                    }
                }
                ',' if depth == 1 => last_comma = Some(k),
                _ => {}
            }
        }
        false
    })
}

#[test]
fn errors_are_typed_at_library_boundaries() {
    let found: Vec<String> = code_lines("src")
        .into_iter()
        .filter(|(_, _, l)| string_error(l))
        .map(|(f, n, l)| format!("{f}:{n}: {}", l.trim()))
        .collect();
    fail_on(found, "a Result with a String error");
}

#[test]
fn one_copy_of_each_shared_rule() {
    // (pattern, the one file allowed to define it)
    let rules = [
        ("fn erfc(", "src/stats/special.rs"),
        ("fn norm_cdf(", "src/stats/special.rs"),
        ("fn ks_statistic_sorted_by(", "src/stats/gof.rs"),
        ("fn mean_std(", "src/stats/summary.rs"),
        ("fn days_from_civil(", "src/shared/civil.rs"),
        ("fn civil_from_days(", "src/shared/civil.rs"),
        ("fn split_fields(", "src/shared/text.rs"),
        ("fn write_atomic_with(", "src/shared/fsio.rs"),
        ("fn splitmix64(", "src/shared/seed.rs"),
        ("fn static_solve(", "src/bridge/model.rs"),
        ("fn fnv1a(", "src/shared/mod.rs"),
        ("pub enum Direction", "src/shared/mod.rs"),
        ("const DEFAULT_TRACK_WIDTH_M", "src/shared/mod.rs"),
        ("fn groups(", "src/output/samples.rs"),
        ("seed_from_u64(", "src/shared/seed.rs"),
        ("set_stream(", "src/shared/seed.rs"),
        ("std::fs::write(", "src/shared/fsio.rs"),
    ];
    let mut found = Vec::new();
    let lines = code_lines("src");
    for (pat, home) in rules {
        for (f, n, l) in &lines {
            if l.contains(pat) && f != home && !is_test_code(f, *n) {
                found.push(format!("{f}:{n}: `{pat}` belongs in {home} only"));
            }
        }
    }
    // Table columns are read through Table's typed accessors
    for (f, n, l) in code_lines("src").iter().chain(code_lines("tests").iter()) {
        if l.contains("Some(Column::") && f != "src/output/table.rs" && f != "tests/house.rs" {
            found.push(format!("{f}:{n}: match on Column; use Table::f64s/strs/…"));
        }
    }
    fail_on(found, "a second copy of a shared rule");
}

/// Whether line `n` of `file` is in its `#[cfg(test)]` module (tests may seed their own
/// generators and write scratch files).
fn is_test_code(file: &str, n: usize) -> bool {
    let text = std::fs::read_to_string(repo(file)).unwrap();
    match text.find("#[cfg(test)]") {
        Some(p) => text[..p].lines().count() < n,
        None => false,
    }
}

/// The modules of each line of the crate documentation's pipeline.
fn pipeline() -> Vec<Vec<String>> {
    let lib = std::fs::read_to_string(repo("src/lib.rs")).unwrap();
    let mut levels = Vec::new();
    for l in lib.lines() {
        let t = l.trim_start_matches("//!").trim();
        let Some((num, rest)) = t.split_once(". ") else {
            continue;
        };
        if num.parse::<usize>().is_err() {
            continue;
        }
        let names = rest.split('—').next().unwrap_or("");
        levels.push(
            names
                .split('`')
                .skip(1)
                .step_by(2)
                .map(String::from)
                .collect(),
        );
    }
    levels
}

#[test]
fn dependencies_follow_the_documented_pipeline() {
    let levels = pipeline();
    let mut level: BTreeMap<String, usize> = BTreeMap::new();
    for (k, names) in levels.iter().enumerate() {
        for n in names {
            level.insert(n.clone(), k);
        }
    }
    let lib = std::fs::read_to_string(repo("src/lib.rs")).unwrap();
    let modules: Vec<String> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect();
    let mut found = Vec::new();
    for m in &modules {
        let Some(&lm) = level.get(m) else {
            found.push(format!(
                "module `{m}` is not in the crate doc's pipeline (src/lib.rs): add it at its level"
            ));
            continue;
        };
        let dir = repo(&format!("src/{m}"));
        let files = if dir.is_dir() {
            sources(&format!("src/{m}"))
        } else {
            vec![(
                repo(&format!("src/{m}.rs")),
                std::fs::read_to_string(repo(&format!("src/{m}.rs"))).unwrap(),
            )]
        };
        for (p, text) in files {
            for (i, l) in text.lines().enumerate() {
                let code = l.split("//").next().unwrap_or("");
                for part in code.split("crate::").skip(1) {
                    let dep: String = part
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if dep == *m || dep.is_empty() {
                        continue;
                    }
                    match level.get(&dep) {
                        Some(&ld) if ld < lm => {}
                        _ => found.push(format!(
                            "{}:{}: `{m}` (line {} of the pipeline) uses `{dep}`",
                            rel(&p),
                            i + 1,
                            lm + 1
                        )),
                    }
                }
            }
        }
    }
    fail_on(found, "an import against the pipeline");
}

#[test]
fn references_are_cited_from_the_repository() {
    let mut found = Vec::new();
    for dir in ["src", "docs", "scenarios", "tests"] {
        let mut files = Vec::new();
        fn walk(d: &Path, out: &mut Vec<PathBuf>) {
            for e in std::fs::read_dir(d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    walk(&p, out);
                } else {
                    out.push(p);
                }
            }
        }
        walk(&repo(dir), &mut files);
        files.push(repo("README.md"));
        for p in files {
            if p.ends_with("house.rs") {
                continue;
            }
            let Ok(text) = std::fs::read_to_string(&p) else {
                continue;
            };
            for (i, l) in text.lines().enumerate() {
                if l.contains("physics.md") || l.contains("shared/reference") {
                    found.push(format!("{}:{}: {}", rel(&p), i + 1, l.trim()));
                }
            }
        }
    }
    found.dedup();
    fail_on(
        found,
        "a citation of a file outside the repository (cite docs/validation.md)",
    );
    let v = std::fs::read_to_string(repo("docs/validation.md")).unwrap();
    for section in [
        "Moving force",
        "Yang",
        "Design codes",
        "Road roughness",
        "Wind",
    ] {
        assert!(v.contains(section), "docs/validation.md lacks `{section}`");
    }
}

#[test]
fn no_placeholders() {
    let found: Vec<String> = code_lines("src")
        .into_iter()
        .filter(|(_, _, l)| l.contains("todo!(") || l.contains("unimplemented!("))
        .map(|(f, n, l)| format!("{f}:{n}: {}", l.trim()))
        .collect();
    fail_on(found, "a placeholder");
}
