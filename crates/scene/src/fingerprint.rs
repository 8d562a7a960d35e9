//! What a run's results depend on in the scene, as a flat map that two runs can compare key
//! by key: every value of the scene file under its key path (`snowfall.depth`,
//! `object.1.material`), the quality it was scaled to, and what the scene read from its files
//! (every mesh's triangles and every height field's samples, as loaded, by a hash of their
//! bits: a changed file, or a glTF's changed buffer, changes it). `--resume` stores it with
//! its checkpoints and names the keys that changed.
//!
//! Promise: the same text, quality and files give the same map; any change of a value, an
//! added or removed key, or a changed referenced file changes the entry of that key.

use crate::Scene;
use snowscape_core::rng::fnv1a;
use std::collections::BTreeMap;

impl Scene {
    /// The scene's settings as `key path → value` (values as TOML writes them; the loaded
    /// meshes and height fields as `object.N.part.P mesh` / `ground height field` →
    /// `fnv1a64:<hash>` of their bits; the render mode in effect).
    pub fn settings(&self) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        match self.source.text.parse::<toml::Table>() {
            Ok(table) => flatten("", &toml::Value::Table(table), &mut out),
            // A scene that parsed once parses again; keep the text itself otherwise.
            Err(_) => {
                out.insert(
                    "text".into(),
                    format!("{:016x}", fnv1a(self.source.text.as_bytes())),
                );
            }
        }
        // What the files held, as loaded.
        let bits = |floats: &mut dyn Iterator<Item = f32>| {
            let bytes: Vec<u8> = floats.flat_map(|v| v.to_bits().to_le_bytes()).collect();
            format!("fnv1a64:{:016x}", fnv1a(&bytes))
        };
        for (o, object) in self.objects.iter().enumerate() {
            for (p, part) in object.parts.iter().enumerate() {
                if let snowscape_geometry::Shape::Mesh(m) = &part.shape {
                    let mut it = m
                        .mesh
                        .positions
                        .iter()
                        .flat_map(|v| v.to_array())
                        .chain(m.mesh.triangles.iter().flat_map(|t| t.map(f32::from_bits)));
                    out.insert(format!("object.{o}.part.{p} mesh"), bits(&mut it));
                }
            }
        }
        if let snowscape_geometry::Ground::HeightField(h) = &self.ground {
            let mut it = [h.origin.x, h.origin.y, h.size.x, h.size.y]
                .into_iter()
                .chain([h.nx as f32, h.nz as f32])
                .chain(h.heights.iter().copied());
            out.insert("ground height field".into(), bits(&mut it));
        }
        out.insert(
            "quality".into(),
            format!("{:?}", self.quality).to_lowercase(),
        );
        out.insert(
            "render mode in effect".into(),
            format!("{:?}", self.render.mode).to_lowercase(),
        );
        out
    }
}

/// Puts every leaf of `v` under `prefix` (tables by key, arrays by index).
fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten(&key(k), v, out);
            }
        }
        toml::Value::Array(a) if a.iter().any(|e| e.is_table()) => {
            for (i, e) in a.iter().enumerate() {
                flatten(&key(&i.to_string()), e, out);
            }
        }
        leaf => {
            out.insert(prefix.to_string(), leaf.to_string());
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Quality, resolve};

    #[test]
    fn settings_name_every_key_and_change_with_it() {
        let a = resolve("lantern").unwrap();
        let s = a.settings();
        assert!(
            s.contains_key("snowfall.depth"),
            "{:?}",
            s.keys().collect::<Vec<_>>()
        );
        assert_eq!(s.get("quality").map(String::as_str), Some("final"));
        assert_eq!(resolve("lantern").unwrap().settings(), s);
        let p = resolve("lantern")
            .unwrap()
            .with_quality(Quality::Preview)
            .settings();
        assert_eq!(p.get("quality").map(String::as_str), Some("preview"));
        // One value changed: exactly its key differs.
        let depth = &s["snowfall.depth"];
        let old = format!("depth = {depth}");
        assert!(a.source.text.contains(&old), "{old}");
        let text = a.source.text.replacen(&old, "depth = 0.123", 1);
        let b = crate::parse(&text, "x.toml", std::path::Path::new(".")).unwrap();
        let t = b.settings();
        let changed: Vec<&String> = s
            .keys()
            .chain(t.keys())
            .filter(|k| s.get(*k) != t.get(*k))
            .collect();
        assert_eq!(changed, ["snowfall.depth", "snowfall.depth"]);
    }
}
