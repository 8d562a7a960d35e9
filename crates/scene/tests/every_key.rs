//! `snowscape new NAME` prints a built-in scene verbatim, and the README promises it shows
//! every key: each table a built-in scene has (written, or as a commented-out header) lists
//! every key of that table as the scene format defines it ([`snowscape_scene::schema::keys`],
//! read off the serde structs), set or commented out as `# key = default`.
//!
//! Exempt by design: an `[[object]]` lists its own keys but not every other shape,
//! `[[object.part]]` entries (dozens of them) are explained once in a comment, and `[melt]`
//! is refused until the melt stage lands.

use snowscape_scene::{builtin, builtin_names, schema};
use std::collections::{BTreeMap, BTreeSet};

/// Per table (`""` for the top level; `materials.*` for every material), the keys shown.
fn shown_keys(text: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut shown: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    shown.insert(String::new(), BTreeSet::new());
    let mut table = String::new();
    for line in text.lines() {
        let l = line.trim_start();
        let l = l.strip_prefix('#').map(str::trim_start).unwrap_or(l);
        if let Some(h) = l.strip_prefix('[') {
            let name = h.trim_start_matches('[');
            if let Some(end) = name.find(']') {
                let name = &name[..end];
                if name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || "._0123456789".contains(c))
                    && !name.is_empty()
                {
                    table = match name.strip_prefix("materials.") {
                        Some(_) => "materials.*".to_string(),
                        None => name.to_string(),
                    };
                    shown.entry(table.clone()).or_default();
                    // `[[snowfall.vortex]]` also shows the key `vortex` of `[snowfall]`.
                    if let Some((parent, leaf)) = table.rsplit_once('.') {
                        shown
                            .entry(parent.to_string())
                            .or_default()
                            .insert(leaf.to_string());
                    }
                }
            }
            continue;
        }
        let Some((key, _)) = l.split_once('=') else {
            continue;
        };
        let key = key.trim();
        if !key.is_empty()
            && key
                .chars()
                .all(|c| c.is_ascii_lowercase() || "_0123456789".contains(c))
        {
            shown
                .entry(table.clone())
                .or_default()
                .insert(key.to_string());
        }
    }
    shown
}

/// The keys of `table` one level down (a table's own keys, including its sub-tables).
fn keys_of(all: &[String], table: &str) -> BTreeSet<String> {
    all.iter()
        .filter_map(|k| {
            let leaf = if table.is_empty() {
                Some(k.as_str())
            } else {
                k.strip_prefix(table).and_then(|r| r.strip_prefix('.'))
            }?;
            (!leaf.contains('.')).then(|| leaf.to_string())
        })
        .collect()
}

const SHAPES: [&str; 9] = [
    "box", "cylinder", "sphere", "cone", "capsule", "prism", "torus", "lathe", "mesh",
];

#[test]
fn snowscape_new_shows_every_key_of_every_table_it_prints() {
    let all = schema::keys();
    let tables: BTreeSet<&str> = all
        .iter()
        .filter(|k| all.iter().any(|o| o.starts_with(&format!("{k}."))))
        .map(String::as_str)
        .collect();
    let mut missing = Vec::new();
    for name in builtin_names() {
        for (table, shown) in shown_keys(builtin(name).unwrap()) {
            if table == "object.part" {
                continue;
            }
            let mut want = keys_of(&all, &table);
            if table.is_empty() {
                // Top level: the plain keys; the tables are checked on their own.
                want.retain(|k| !tables.contains(k.as_str()));
            }
            if table == "object" {
                want.retain(|k| !SHAPES.contains(&k.as_str()) && k != "part");
            }
            for k in want.difference(&shown) {
                missing.push(format!("{name}: [{table}] {k}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "keys not shown:\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_key_finder_sees_set_and_commented_keys() {
    let s = shown_keys(
        "name = \"x\"\n[render]\nmode = \"full\"\n# samples = 4   # most\n# [[snowfall.vortex]]\n# span = 0.0\n[materials.granite]\nalbedo = [0.5, 0.5, 0.5]\n",
    );
    assert!(s[""].contains("name"));
    assert_eq!(s["render"], ["mode", "samples"].map(String::from).into());
    assert!(s["snowfall.vortex"].contains("span"));
    assert!(s["materials.*"].contains("albedo"));
    // A table is checked against the format's own keys.
    let all = schema::keys();
    assert!(keys_of(&all, "render").contains("exr"));
    assert!(keys_of(&all, "snowfall.vortex").contains("span"));
}
