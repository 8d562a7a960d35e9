//! Interrupted runs lose nothing (docs/design.md sections 3 and 4): a run killed with SIGKILL
//! at several points leaves only complete files under final names, and `--resume` finishes
//! it to the bytes of an uninterrupted run; a scene changed in between is refused, naming
//! the change; SIGINT during the accumulation stops it with status 130, its checkpoint saved
//! and no temporary file left.

use crate::util::{run, snowscape, tempdir, text};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// Every file under `dir` by its path relative to `dir`.
fn files(dir: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, p);
            }
        }
    }
    out
}

/// `report.json` without its timings.
fn report_without_timings(p: &Path) -> String {
    fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter(|l| !l.contains("seconds"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The scene as a file (the lantern at preview quality is the test's run).
fn scene_file(dir: &Path) -> PathBuf {
    let o = run(&["new", "lantern"]);
    assert!(o.status.success(), "{}", text(&o));
    let p = dir.join("lantern.toml");
    fs::write(&p, &o.stdout).unwrap();
    p
}

fn start(scene: &Path, out: &Path, resume: bool) -> Command {
    let mut c = snowscape();
    c.args([
        "run",
        scene.to_str().unwrap(),
        "--quality",
        "preview",
        "--out",
    ])
    .arg(out)
    .args(["--checkpoint-every", "0"]);
    if resume {
        c.arg("--resume");
    }
    c
}

/// Waits until `ready(out)` holds (or the run ends), then kills the run with `signal`.
fn signal_when(child: &mut Child, out: &Path, signal: &str, ready: &dyn Fn(&Path) -> bool) {
    let t0 = Instant::now();
    while !ready(out) {
        if child.try_wait().unwrap().is_some() || t0.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let pid = child.id().to_string();
    let ok = Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(ok.success() || child.try_wait().unwrap().is_some());
}

fn manifest_lists(out: &Path, stage: &str) -> bool {
    fs::read_to_string(out.join("resume.json"))
        .is_ok_and(|t| t.contains(&format!("\"stage\": \"{stage}\"")))
}

/// Every file of `out` under a final name is the uninterrupted run's file, byte for byte
/// (the manifest and checkpoints are checked by resuming from them).
fn assert_complete_files(out: &Path, reference: &BTreeMap<String, PathBuf>, when: &str) {
    for (rel, p) in files(out) {
        let name = Path::new(&rel)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        if name.starts_with('.') || rel.starts_with("checkpoint") {
            continue;
        }
        if rel == "resume.json" {
            let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{when}: resume.json is not complete JSON: {e}"));
            assert!(v["settings"].is_object(), "{when}: {v}");
            continue;
        }
        let want = reference
            .get(&rel)
            .unwrap_or_else(|| panic!("{when}: {rel} is not a file of the run"));
        assert!(
            fs::read(&p).unwrap() == fs::read(want).unwrap(),
            "{when}: {rel} under its final name differs from the uninterrupted run's"
        );
    }
}

/// Every file of the finished `out` equals the reference's (report.json apart from timings).
fn assert_same_run(out: &Path, reference: &BTreeMap<String, PathBuf>, when: &str) {
    let got = files(out);
    let names = |m: &BTreeMap<String, PathBuf>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&got), names(reference), "{when}: the files differ");
    for (rel, p) in &got {
        match rel.as_str() {
            "report.json" => assert_eq!(
                report_without_timings(p),
                report_without_timings(&reference[rel]),
                "{when}: report.json differs beyond timings"
            ),
            "resume.json" => {}
            _ => assert!(
                fs::read(p).unwrap() == fs::read(&reference[rel]).unwrap(),
                "{when}: {rel} differs from the uninterrupted run's"
            ),
        }
    }
}

#[test]
fn killed_runs_resume_to_the_same_bytes_and_a_changed_scene_is_refused() {
    let dir = tempdir();
    let scene = scene_file(dir.path());
    let reference_dir = dir.path().join("whole");
    let o = start(&scene, &reference_dir, false).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let reference = files(&reference_dir);
    assert!(reference.contains_key("snow.npy") && reference.contains_key("image.png"));
    assert!(
        !reference.keys().any(|k| k.starts_with("checkpoint")),
        "{reference:?}"
    );

    type Ready = Box<dyn Fn(&Path) -> bool>;
    let points: [(&str, Ready); 4] = [
        ("at once", Box::new(|_: &Path| true)),
        (
            "after voxelize",
            Box::new(|o: &Path| manifest_lists(o, "voxelize")),
        ),
        (
            "during accumulate, after a checkpoint",
            Box::new(|o: &Path| o.join("checkpoint/accumulate.ckpt").is_file()),
        ),
        (
            "during render",
            Box::new(|o: &Path| manifest_lists(o, "accumulate")),
        ),
    ];
    for (i, (when, ready)) in points.iter().enumerate() {
        let out = dir.path().join(format!("killed{i}"));
        let mut child = start(&scene, &out, false).spawn().unwrap();
        signal_when(&mut child, &out, "-KILL", ready.as_ref());
        let _ = child.wait();
        if out.exists() {
            assert_complete_files(&out, &reference, when);
        }
        if i == 2 {
            // The scene changes between the kill and the resume: refused, naming the key.
            let original = fs::read_to_string(&scene).unwrap();
            assert!(
                original.contains("depth = 0.20"),
                "the lantern's depth moved"
            );
            fs::write(&scene, original.replacen("depth = 0.20", "depth = 0.25", 1)).unwrap();
            let o = start(&scene, &out, true).output().unwrap();
            assert_eq!(o.status.code(), Some(2), "{}", text(&o));
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains("snowfall.depth: 0.2 → 0.25"), "{}", text(&o));
            fs::write(&scene, original).unwrap();
        }
        let o = start(&scene, &out, true).output().unwrap();
        assert!(o.status.success(), "{when}: {}", text(&o));
        let said = String::from_utf8_lossy(&o.stdout);
        assert!(!said.contains("not usable"), "{when}: {said}");
        if i == 2 {
            assert!(
                said.contains("went on from the checkpoint"),
                "{when}: {said}"
            );
        }
        assert_same_run(&out, &reference, when);
    }
}

#[test]
fn sigint_during_accumulation_exits_130_without_temporaries() {
    let dir = tempdir();
    let scene = scene_file(dir.path());
    let out = dir.path().join("out");
    let mut child = start(&scene, &out, false)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    signal_when(&mut child, &out, "-INT", &|o: &Path| {
        o.join("checkpoint/accumulate.ckpt").is_file()
    });
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("stopped by SIGINT") && err.contains("accumulate stopped at"),
        "{}",
        text(&o)
    );
    assert!(err.contains("complete: voxelize"), "{}", text(&o));
    let temps: Vec<String> = files(&out)
        .into_keys()
        .filter(|k| k.contains(".tmp-"))
        .collect();
    assert!(temps.is_empty(), "temporaries left: {temps:?}");
    assert!(!out.join("snow.npy").exists());
    // SIGTERM likewise, with 143, and the run then resumes to completion.
    let mut child = start(&scene, &out, true)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Once the resumed run has saved a checkpoint of its own (its handlers are in place).
    let ckpt = out.join("checkpoint/accumulate.ckpt");
    let saved = fs::metadata(&ckpt).unwrap().modified().unwrap();
    signal_when(&mut child, &out, "-TERM", &|_: &Path| {
        fs::metadata(&ckpt).is_ok_and(|m| m.modified().unwrap() != saved)
    });
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("stopped by SIGTERM"));
    let o = start(&scene, &out, true).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("image.png").is_file());
}

#[test]
fn a_melt_killed_part_way_resumes_from_its_checkpoint_to_the_same_bytes() {
    let dir = tempdir();
    let o = run(&["new", "lantern-sunny"]);
    assert!(o.status.success(), "{}", text(&o));
    let scene = dir.path().join("sunny.toml");
    fs::write(&scene, &o.stdout).unwrap();
    let reference_dir = dir.path().join("whole");
    let o = start(&scene, &reference_dir, false).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let reference = files(&reference_dir);
    assert!(reference.contains_key("snow_melted.npy"), "{reference:?}");

    let out = dir.path().join("killed");
    let mut child = start(&scene, &out, false).spawn().unwrap();
    signal_when(&mut child, &out, "-KILL", &|o: &Path| {
        o.join("checkpoint/melt.ckpt").is_file()
    });
    let _ = child.wait();
    assert_complete_files(&out, &reference, "during the melt");
    let o = start(&scene, &out, true).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("melt: went on from the checkpoint")
            || said.contains("melt") && said.contains("(from the interrupted run)"),
        "{said}"
    );
    assert_same_run(&out, &reference, "during the melt");
}
