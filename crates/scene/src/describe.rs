//! The summary `snowscape check` prints: grid, memory of the main grids, ground, objects,
//! sun, camera, the stage tables (snowfall, its animation, melt, render) and the stages that
//! would run.

use crate::Scene;
use snowscape_core::memory::human_bytes;
use snowscape_geometry::{Ground, Shape};
use snowscape_params::{AnimationParams, OrientationData, WindPreset};
use std::fmt::Write;

fn shape_name(s: &Shape) -> &'static str {
    match s {
        Shape::Box(_) => "box",
        Shape::Cylinder(_) => "cylinder",
        Shape::Sphere(_) => "sphere",
        Shape::Cone(_) => "cone",
        Shape::Capsule(_) => "capsule",
        Shape::Prism(_) => "prism",
        Shape::Torus(_) => "torus",
        Shape::Lathe(_) => "lathe",
        Shape::Mesh(_) => "mesh",
    }
}

/// Thousands separated by commas: 9216000 → "9,216,000".
fn grouped(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

pub(crate) fn describe(s: &Scene, voxels: Option<&[u64]>) -> String {
    let mut o = String::new();
    let d = &s.domain;
    let n = d.dims.len();
    let _ = writeln!(
        o,
        "scene `{}` ({}), seed {}, quality {}",
        s.name, s.source.file, s.seed, s.quality
    );
    if let Some(desc) = &s.description {
        let _ = writeln!(o, "  {desc}");
    }
    let _ = writeln!(
        o,
        "domain: origin [{}, {}, {}] m, size {} × {} × {} m, voxel {} m",
        d.origin.x,
        d.origin.y,
        d.origin.z,
        s.domain_size.x,
        s.domain_size.y,
        s.domain_size.z,
        d.voxel
    );
    let _ = writeln!(
        o,
        "grid: {} × {} × {} = {} voxels (solid grid {}, snow grid {})",
        d.dims.nx,
        d.dims.ny,
        d.dims.nz,
        grouped(n),
        human_bytes(n as u64),
        human_bytes(4 * n as u64)
    );
    let ground = match &s.ground {
        Ground::None => "none".to_string(),
        Ground::Plane { height, slope } if slope.length() == 0.0 => {
            format!("level plane at y = {height} m")
        }
        Ground::Plane { height, slope } => {
            let deg = slope.length().atan().to_degrees();
            format!(
                "plane at y = {height} m, slope [{}, {}] ({deg:.1}°)",
                slope.x, slope.y
            )
        }
        Ground::HeightField(h) => format!(
            "height field {} × {} samples over {} × {} m",
            h.nx, h.nz, h.size.x, h.size.y
        ),
    };
    let _ = writeln!(o, "ground: {ground}, material {}", s.ground_material.name);
    let _ = writeln!(o, "objects: {}", s.objects.len());
    let width = s
        .objects
        .iter()
        .map(|ob| ob.name.chars().count())
        .max()
        .unwrap_or(0);
    let mwidth = s
        .objects
        .iter()
        .map(|ob| ob.material.name.chars().count())
        .max()
        .unwrap_or(0);
    for (n, ob) in s.objects.iter().enumerate() {
        // Shape kinds with counts, in order of first appearance: "lathe ×6, capsule ×6".
        let mut kinds: Vec<(&str, usize)> = Vec::new();
        for p in &ob.parts {
            let k = shape_name(&p.shape);
            match kinds.iter_mut().find(|(n, _)| *n == k) {
                Some((_, c)) => *c += 1,
                None => kinds.push((k, 1)),
            }
        }
        let kinds: Vec<String> = kinds
            .iter()
            .map(|(k, c)| {
                if *c == 1 {
                    k.to_string()
                } else {
                    format!("{k} ×{c}")
                }
            })
            .collect();
        let _ = writeln!(
            o,
            "  {:width$}  {:mwidth$}  {}",
            ob.name,
            ob.material.name,
            kinds.join(", ")
        );
        // Bounds in metres and the voxels filled: the units show before a long run.
        let b = ob.bounds();
        let size = b.max - b.min;
        let _ = write!(
            o,
            "  {:width$}  bounds [{:.3}, {:.3}, {:.3}]..[{:.3}, {:.3}, {:.3}] m ({:.3} × {:.3} × {:.3} m)",
            "", b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z, size.x, size.y, size.z
        );
        match voxels.and_then(|v| v.get(n)) {
            Some(&count) => {
                let _ = writeln!(o, ", {} voxels", grouped(count as usize));
            }
            None => {
                let _ = writeln!(o);
            }
        }
    }
    let dir = s.sun.direction;
    let el = dir.y.clamp(-1.0, 1.0).asin().to_degrees();
    let az = dir.x.atan2(-dir.z).to_degrees().rem_euclid(360.0);
    let _ = writeln!(
        o,
        "sun: azimuth {az:.1}°, elevation {el:.1}°, {} W/m²",
        s.sun.irradiance
    );
    let c = &s.camera;
    let _ = writeln!(
        o,
        "camera: at [{:.2}, {:.2}, {:.2}] looking at [{:.2}, {:.2}, {:.2}], fov {}°, {} × {} pixels",
        c.position.x,
        c.position.y,
        c.position.z,
        c.look_at.x,
        c.look_at.y,
        c.look_at.z,
        c.fov,
        c.width,
        c.height
    );
    if let Some(sf) = &s.snowfall {
        let _ = writeln!(
            o,
            "snowfall: cloud {} °C, ground {} °C, depth {} m, wind [{}, {}, {}] m/s, {} vortices",
            sf.cloud_temperature,
            sf.ground_temperature,
            sf.depth,
            sf.wind.x,
            sf.wind.y,
            sf.wind.z,
            sf.vortex.len()
        );
    }
    if let Some(a) = s.snowfall.as_ref().and_then(|sf| sf.animation.as_ref()) {
        let _ = writeln!(o, "{}", animation_line(s, a));
    }
    if let Some(m) = &s.melt {
        let sun = if s.sun_place.is_some() {
            "the sun moving from its place and time"
        } else {
            "the sun standing still"
        };
        let warm: Vec<String> = m
            .heat
            .iter()
            .map(|h| format!("{} at {} °C", h.object, h.temperature))
            .collect();
        let _ = writeln!(
            o,
            "melt: {} h, air {} °C, cloudiness {}, wind {} m/s, {sun}; warm objects: {}",
            m.hours,
            m.air_temperature,
            m.cloudiness,
            m.wind,
            if warm.is_empty() {
                "none".to_string()
            } else {
                warm.join(", ")
            }
        );
    }
    let r = &s.render;
    let mode = r.mode.name();
    let _ = writeln!(
        o,
        "render: mode {mode}, blur passes {}, threshold {}",
        r.blur_passes, r.threshold
    );
    let stages: Vec<&str> = s.stages().iter().map(|st| st.name()).collect();
    let _ = write!(o, "stages: {}", stages.join(", "));
    if s.snowfall.is_none() {
        let _ = write!(o, " (no [snowfall] table: nothing accumulates)");
    }
    o
}

/// `snowfall animation: 96 frames (4 s at 24 fps), rate 250 flakes/s/m² (preset's default),
/// far 10 m, shutter 0.5, compact orientation[, …]`.
fn animation_line(s: &Scene, a: &AnimationParams) -> String {
    let mut o = format!(
        "snowfall animation: {} frames ({} s at {} fps), ",
        a.frame_count(),
        a.duration,
        a.fps
    );
    match (a.count, a.rate) {
        (Some(n), _) => {
            let _ = write!(o, "{} flakes in the air", grouped(n as usize));
        }
        (None, r) => {
            // The scene fills in the preset's rate when the file writes none.
            let written = s.source.spans.contains("snowfall.animation.rate");
            let r = r.unwrap_or(AnimationParams::default_rate(WindPreset::None));
            let _ = write!(
                o,
                "rate {r} flakes/s/m²{}",
                if written { "" } else { " (preset's default)" }
            );
        }
    }
    let orientation = match a.orientation {
        OrientationData::Compact => "compact",
        OrientationData::Full => "full",
    };
    let _ = write!(
        o,
        ", far {} m, shutter {}, {orientation} orientation",
        a.far, a.shutter
    );
    if a.aperture > 0.0 {
        let focus = a
            .focus
            .unwrap_or_else(|| (s.camera.look_at - s.camera.position).length());
        let _ = write!(o, ", aperture {} m focused at {focus:.2} m", a.aperture);
    }
    if a.timelapse {
        // At most one stage of the cover per frame.
        let covers = a.checkpoints.min(a.frame_count());
        let _ = write!(o, ", time-lapse of {covers} covers");
    }
    match a.camera.len() {
        0 => {}
        1 => o.push_str(", camera path of 1 key"),
        n => {
            let _ = write!(o, ", camera path of {n} keys");
        }
    }
    o
}

#[cfg(test)]
mod tests {
    #[test]
    fn groups_thousands() {
        assert_eq!(super::grouped(9216000), "9,216,000");
        assert_eq!(super::grouped(999), "999");
        assert_eq!(super::grouped(1000), "1,000");
    }
}
