//! The built-in scenes: TOML texts compiled into the program.
//!
//! Promise: each text is a complete, richly commented scene file that validates (tested),
//! printed verbatim by `snowscape new NAME`; together they use nearly every key of the
//! format, so they are the documentation users start from.

/// `(name, one-line description)` of every built-in scene.
const BUILTINS: [(&str, &str); 6] = [
    (
        "lantern",
        "a Japanese snow-viewing stone lantern (yukimi-doro) on level ground, wet snow",
    ),
    (
        "hut",
        "a mountain hut with a gabled roof, chimney, fence and conifers on a gentle slope",
    ),
    (
        "garden",
        "a garden corner: a bench, a low wall and a tree stump, dry powder snow",
    ),
    (
        "lantern-sunny",
        "the lantern's snow, then six hours of March sun melt its sunny side (melt)",
    ),
    (
        "hut-chimney",
        "the hut on an overcast day; its warm chimney melts a ring into the roof's snow (melt)",
    ),
    (
        "lantern-timelapse",
        "the lantern as a time-lapse: the cover grows from bare ground while the flakes fall (animation)",
    ),
];

const NAMES: [&str; 6] = [
    "lantern",
    "hut",
    "garden",
    "lantern-sunny",
    "hut-chimney",
    "lantern-timelapse",
];

/// Every built-in scene as `(name, one-line description)`.
pub fn builtins() -> &'static [(&'static str, &'static str)] {
    &BUILTINS
}

/// The names of the built-in scenes.
pub fn builtin_names() -> &'static [&'static str] {
    &NAMES
}

/// The TOML text of a built-in scene.
pub fn builtin(name: &str) -> Option<&'static str> {
    match name {
        "lantern" => Some(include_str!("../scenes/lantern.toml")),
        "hut" => Some(include_str!("../scenes/hut.toml")),
        "garden" => Some(include_str!("../scenes/garden.toml")),
        "lantern-sunny" => Some(include_str!("../scenes/lantern-sunny.toml")),
        "hut-chimney" => Some(include_str!("../scenes/hut-chimney.toml")),
        "lantern-timelapse" => Some(include_str!("../scenes/lantern-timelapse.toml")),
        _ => None,
    }
}
