//! Limits up front (docs/design.md section 4): a run estimated to take hours is refused
//! before any stage runs, with the estimate, the key that lowers it and `--force`; `check`
//! prints the estimate.

use crate::util::{run, tempdir, text};
use std::fs;

#[test]
fn an_hours_long_animation_is_refused_up_front_naming_the_setting() {
    let dir = tempdir();
    let o = run(&["new", "hut"]);
    assert!(o.status.success(), "{}", text(&o));
    let hut = String::from_utf8(o.stdout).unwrap();
    let mut long = hut.clone();
    for (from, to) in [
        ("duration = 4.0 ", "duration = 600.0 "),
        ("preview_width = 480 ", "preview_width = 0 "),
        ("fps = 24.0 ", "fps = 120.0 "),
        ("rate = 600.0 ", "rate = 100000.0 "),
    ] {
        assert!(long.contains(from), "the hut's {from} moved");
        long = long.replacen(from, to, 1);
    }
    let scene = dir.path().join("long.toml");
    fs::write(&scene, long).unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--stages",
        "snowfall",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    for want in [
        "snowfall.animation.duration",
        "this run would take",
        " h on this machine",
        "--force runs it anyway",
        "long.toml",
    ] {
        assert!(err.contains(want), "missing {want:?}: {}", text(&o));
    }
    assert!(!out.exists(), "nothing is written before the refusal");

    // `check` says what the built-in would cost.
    let o = run(&["check", "lantern"]);
    assert!(o.status.success(), "{}", text(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("time and disk: about") && said.contains("written"),
        "{}",
        text(&o)
    );
}
