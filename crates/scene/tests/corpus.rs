//! The bad-scene corpus (`tests/bad_scenes/` at the repository root) through the library:
//! every file is refused with an error on the line its `# expect-line:` header names and a
//! message containing its `# expect:` text. The root integration test runs the same files
//! through the real binary.

use std::path::{Path, PathBuf};

/// The corpus files with their expected line and message substring.
fn corpus() -> Vec<(PathBuf, usize, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("the corpus folder")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let header = |key: &str| {
                text.lines()
                    .find_map(|l| l.strip_prefix(key))
                    .unwrap_or_else(|| panic!("{}: no `{key}` header", p.display()))
                    .trim()
                    .to_string()
            };
            let line = header("# expect-line:").parse().unwrap();
            let expect = header("# expect:");
            (p, line, expect)
        })
        .collect()
}

#[test]
fn corpus_is_large_enough() {
    assert!(corpus().len() >= 28, "{} files", corpus().len());
}

#[test]
fn every_bad_scene_is_refused_at_its_line() {
    let mut failures = Vec::new();
    for (path, line, expect) in corpus() {
        match snowscape_scene::load(&path) {
            Ok(_) => failures.push(format!("{}: accepted", path.display())),
            Err(e) => {
                let shown = e.to_string();
                if e.line() != line
                    || !shown.contains(&expect)
                    || !shown.contains(&format!(":{line}:"))
                {
                    failures.push(format!(
                        "{}: want line {line} and `{expect}`, got\n    {shown}",
                        path.display()
                    ));
                }
                // The pretty report renders without trouble too.
                let report = format!("{:?}", miette::Report::new(e));
                assert!(!report.is_empty());
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of the corpus failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
#[ignore]
fn show_corpus_messages() {
    for (path, _, _) in corpus() {
        if let Err(e) = snowscape_scene::load(&path) {
            println!("{e}");
        }
    }
    if let Err(e) = snowscape_scene::load(&corpus()[11].0) {
        println!("{:?}", miette::Report::new(e));
    }
}
