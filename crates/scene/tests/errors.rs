//! Scene errors point at the right place and say what was expected; valid files with
//! meshes, height fields, materials and the sun by place and time load as documented.

use glam::Vec3;
use snowscape_core::Stage;
use snowscape_geometry::{Ground, Shape};
use snowscape_scene::{Scene, SceneError, load, parse};
use std::path::{Path, PathBuf};

/// An empty folder of this test's own under cargo's scratch space (`target/tmp`).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scene-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    dir
}

const HEAD: &str = "[domain]\nsize = [1.0, 0.8, 1.0]\nvoxel = 0.05\n";

fn ok(text: &str) -> Scene {
    parse(text, "t.toml", Path::new(".")).unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str) -> SceneError {
    match parse(text, "t.toml", Path::new(".")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn unknown_keys_are_refused_with_the_accepted_keys_listed() {
    let e = err(&format!("{HEAD}[render]\nthreshhold = 0.5\n"));
    assert_eq!((e.line(), e.column()), (5, 1));
    assert!(
        e.message().starts_with("render: unknown key `threshhold`"),
        "{e}"
    );
    for k in ["`mode`", "`blur_passes`", "`threshold`"] {
        assert!(e.message().contains(k), "{e}");
    }
    assert!(e.help_text().is_some());
    // Several levels deep, inside an inline table.
    let e = err(&format!(
        "{HEAD}[[object]]\nname = \"a\"\nbox = {{ center = [0, 0, 0], size = [1, 1, 1], colour = 1 }}\n"
    ));
    assert_eq!((e.line(), e.column()), (6, 47));
    assert!(
        e.message()
            .contains("object.0.box: unknown key `colour`, expected `center` or `size`"),
        "{e}"
    );
}

#[test]
fn range_errors_point_at_the_value_and_give_the_range() {
    let e = err(&format!("{HEAD}[snowfall]\ncloud_temperature =   -55.0\n"));
    assert_eq!((e.line(), e.column()), (5, 23));
    assert_eq!(
        e.message(),
        "snowfall.cloud_temperature: expected a number in -40..=5, found -55"
    );
    assert_eq!(
        e.to_string(),
        "t.toml:5:23: snowfall.cloud_temperature: expected a number in -40..=5, found -55"
    );
    // An array item is pointed at itself.
    let e = err("[domain]\nsize = [1.0, -2.0, 1.0]\n");
    assert_eq!((e.line(), e.column()), (2, 14));
}

#[test]
fn all_problems_of_a_pass_are_reported_first_one_earliest() {
    let e = err(&format!(
        "{HEAD}[render]\nthreshold = 0.1\nblur_passes = 0\n[snowfall]\ndepth = -1.0\n"
    ));
    assert_eq!(e.line(), 5);
    assert!(e.message().contains("threshold"));
    let related: Vec<String> = e.related_errors().iter().map(|r| r.to_string()).collect();
    assert_eq!(related.len(), 2, "{related:?}");
    assert!(related[0].starts_with("t.toml:6:") && related[0].contains("blur_passes"));
    assert!(related[1].starts_with("t.toml:8:") && related[1].contains("snowfall.depth"));
}

#[test]
fn later_stages_can_point_at_any_key() {
    let s = ok(&format!(
        "{HEAD}[[object]]\nname = \"a\"\n[[object.part]]\nsphere = {{ center = [0, 0.2, 0], radius = 0.1 }}\n"
    ));
    let e = s.error_at("object.0.part.0.sphere.radius", "too small for the voxels");
    assert_eq!((e.line(), e.column()), (7, 43));
    assert_eq!(
        e.message(),
        "object.0.part.0.sphere.radius: too small for the voxels"
    );
    assert_eq!(s.part_key_path(0, 0), "object.0.part.0.sphere");
    // A key that is not written falls back to its closest parent.
    let e = s.error_at("camera.fov", "x");
    assert_eq!(e.line(), 1);
    let e = s.error_at("domain.origin", "x");
    assert_eq!((e.line(), e.column()), (1, 1), "the [domain] header");
}

#[test]
fn a_written_key_wins_over_the_wind_preset_even_at_its_default() {
    let s = ok(&format!(
        "{HEAD}[snowfall]\npreset = \"blizzard\"\nwind = [0.0, 0.0, 0.0]\n"
    ));
    let p = s.snowfall.unwrap();
    assert_eq!(p.wind, Vec3::ZERO, "written calm air stays calm");
    assert_eq!(
        (p.turbulence, p.roughness),
        (1.0, 0.03),
        "the rest from the preset"
    );
    let s = ok(&format!("{HEAD}[snowfall]\npreset = \"breeze\"\n"));
    assert_eq!(s.snowfall.unwrap().wind, Vec3::new(1.0, 0.0, 0.0));
}

#[test]
fn defaults_fill_everything_that_has_one() {
    let s = ok("[domain]\nsize = [2.0, 1.0, 4.0]\n");
    assert_eq!(s.seed, 1);
    assert_eq!(s.name, "scene");
    // Centred on x = z = 0, the floor two voxels below the ground at 0 (air under it).
    assert_eq!(s.domain.origin, Vec3::new(-1.0, -2.0 * 4.0 / 256.0, -2.0));
    assert!((s.domain.voxel - 4.0 / 256.0).abs() < 1e-7);
    assert_eq!(s.domain.dims.nz, 256);
    assert!(matches!(s.ground, Ground::Plane { height: 0.0, .. }));
    assert_eq!(s.ground_material.name, "soil");
    assert!(s.snowfall.is_none());
    assert_eq!(s.stages(), vec![Stage::Voxelize, Stage::Render]);
    // Default camera frames the domain from above, looking into it.
    let c = s.camera;
    assert!(!c.is_degenerate());
    assert!(c.position.y > c.look_at.y && s.domain.bounds().contains(c.look_at));
    let to_centre = (Vec3::new(0.0, 0.25, 0.0) - c.position).normalize();
    assert!(to_centre.dot(c.frame().2) > 0.99);
}

#[test]
fn materials_by_preset_table_and_user_name() {
    let s = ok(&format!(
        "{HEAD}[materials.slate]\npreset = \"roof\"\nroughness = 0.4\n\
         [[object]]\nname = \"a\"\nmaterial = \"slate\"\nsphere = {{ center = [0, 0.2, 0], radius = 0.1 }}\n\
         [[object]]\nname = \"b\"\nmaterial = {{ albedo = [0.1, 0.2, 0.3] }}\nsphere = {{ center = [0.3, 0.2, 0], radius = 0.1 }}\n\
         [[object]]\nname = \"c\"\nsphere = {{ center = [-0.3, 0.2, 0], radius = 0.1 }}\n"
    ));
    let roof = snowscape_core::Material::preset("roof").unwrap();
    assert_eq!(s.objects[0].material.name, "slate");
    assert_eq!(s.objects[0].material.albedo, roof.albedo);
    assert_eq!(s.objects[0].material.roughness, 0.4);
    assert_eq!(s.objects[1].material.albedo, [0.1, 0.2, 0.3]);
    assert_eq!(s.objects[2].material.name, "stone");
    // A material from scratch needs an albedo.
    let e = err(&format!("{HEAD}[materials.x]\nroughness = 0.5\n"));
    assert!(e.message().contains("needs an albedo"), "{e}");
    assert_eq!(e.line(), 4);
}

#[test]
fn sun_from_place_and_time_or_angles() {
    let s = ok(&format!("{HEAD}[sun]\nazimuth = 90\nelevation = 30\n"));
    assert!((s.sun.direction - Vec3::new(30f32.to_radians().cos(), 0.5, 0.0)).length() < 1e-5);
    assert_eq!(s.sun.irradiance, 900.0);
    // Quito at noon of the March equinox: the sun is nearly overhead.
    let s = ok(&format!(
        "{HEAD}[sun]\nlatitude = -0.18\nlongitude = -78.47\ntime = 2026-03-20T12:00:00-05:00\nirradiance = 1000\n"
    ));
    assert!(s.sun.direction.y > 0.99, "{}", s.sun.direction);
    let e = err(&format!(
        "{HEAD}[sun]\nlatitude = 40.0\ntime = \"2026-03-20T12:00Z\"\n"
    ));
    assert!(e.message().contains("missing longitude"), "{e}");
}

#[test]
fn meshes_and_height_fields_load_relative_to_the_scene_file() {
    let dir = scratch("relative-paths");
    // A unit tetrahedron.
    std::fs::write(
        dir.join("tet.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    // A 3 × 2 16-bit height field: west-to-east ramp.
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
        3,
        2,
        vec![0, 32768, 65535, 0, 32768, 65535],
    )
    .unwrap();
    img.save(dir.join("hf.png")).unwrap();
    let text = format!(
        "{HEAD}[ground]\nheightfield = {{ path = \"hf.png\", height_scale = 0.2, base = 0.1 }}\n\
         [[object]]\nname = \"rock\"\nmesh = \"tet.obj\"\nscale = [0.2, 0.2, 0.2]\n\
         [[object]]\nname = \"rock2\"\n[[object.part]]\nmesh = {{ path = \"tet.obj\" }}\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let s = load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "scene");
    match &s.objects[0].parts[0].shape {
        Shape::Mesh(m) => {
            assert_eq!(m.path, "tet.obj");
            assert_eq!(m.mesh.triangles.len(), 4);
        }
        other => panic!("{other:?}"),
    }
    match &s.ground {
        Ground::HeightField(h) => {
            assert_eq!((h.nx, h.nz), (3, 2));
            assert_eq!(h.origin, glam::Vec2::new(-0.5, -0.5));
            assert!((h.heights[0] - 0.1).abs() < 1e-6 && (h.heights[2] - 0.3).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    assert!(s.describe().contains("height field 3 × 2"));
}

#[test]
fn unreadable_files_are_whole_file_errors() {
    let e = load(Path::new("/no/such/scene.toml")).unwrap_err();
    assert_eq!(e.line(), 0);
    assert_eq!(
        e.to_string(),
        "/no/such/scene.toml: cannot read the scene file: no such file"
    );
    let dir = scratch("not-utf8");
    let p = dir.join("bin.toml");
    std::fs::write(&p, b"name = \"\xff\xfe\"\n").unwrap();
    assert!(load(&p).unwrap_err().message().contains("not UTF-8"));
}

#[test]
fn random_garbage_never_panics() {
    // Byte soup and truncations of a real scene: always Ok or a located error.
    let text = snowscape_scene::builtin("lantern").unwrap();
    for cut in (0..text.len()).step_by(97) {
        if text.is_char_boundary(cut) {
            let _ = parse(&text[..cut], "t.toml", Path::new("."));
        }
    }
    let mut x: u64 = 0x9E3779B97F4A7C15;
    for _ in 0..300 {
        let mut s = String::new();
        for _ in 0..80 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let soup = b"[]{}=\"., \n0123456789abcdefnaiobject.domain";
            s.push(soup[(x % soup.len() as u64) as usize] as char);
        }
        if let Err(e) = parse(&s, "t.toml", Path::new(".")) {
            assert!(e.line() >= 1, "{e}");
        }
    }
}

#[test]
fn snowfall_animation_keys_are_located_and_the_preset_rate_filled_in() {
    let anim = |body: &str| {
        format!("{HEAD}[snowfall]\npreset = \"blizzard\"\n[snowfall.animation]\n{body}")
    };
    // Unknown keys list the accepted ones, at the key.
    let e = err(&anim("fps = 24.0\nshuter = 0.5\n"));
    assert_eq!((e.line(), e.column()), (8, 1));
    assert!(
        e.message()
            .starts_with("snowfall.animation: unknown key `shuter`"),
        "{e}"
    );
    assert!(e.message().contains("`shutter`"), "{e}");
    // Range errors point at the value.
    let e = err(&anim("far =  0.5\n"));
    assert_eq!((e.line(), e.column()), (7, 8));
    assert_eq!(
        e.message(),
        "snowfall.animation.far: expected a number in 1..=200, found 0.5"
    );
    // A camera key at its own position, in an inline array: at that key's look_at.
    let e = err(&anim(
        "camera = [{ time = 0.0, position = [1, 1, 1], look_at = [1, 1, 1] }]\n",
    ));
    assert_eq!(e.line(), 7);
    assert!(
        e.message()
            .starts_with("snowfall.animation.camera.0.look_at: expected a point away"),
        "{e}"
    );
    // A later stage can point at any animation key.
    let s = ok(&anim("duration = 2.0\n"));
    assert_eq!(s.error_at("snowfall.animation.duration", "x").line(), 7);
    // Neither rate nor count: the preset's rate; either written: as written.
    let a = s.snowfall.unwrap().animation.unwrap();
    assert_eq!((a.rate, a.count), (Some(800.0), None));
    let a = ok(&anim("count = 5000\n"))
        .snowfall
        .unwrap()
        .animation
        .unwrap();
    assert_eq!((a.rate, a.count), (None, Some(5000)));
    let a = ok(&anim("rate = 120.0\n"))
        .snowfall
        .unwrap()
        .animation
        .unwrap();
    assert_eq!(a.rate, Some(120.0));
    let s = ok(&format!(
        "{HEAD}[snowfall]\n[snowfall.animation]\ncount = 5000\n"
    ));
    assert!(
        s.describe()
            .contains("), 5,000 flakes in the air, far 10 m"),
        "{}",
        s.describe()
    );
    assert_eq!(
        s.stages(),
        vec![
            Stage::Voxelize,
            Stage::Accumulate,
            Stage::Render,
            Stage::Snowfall
        ]
    );
    // A written rate is not called the preset's.
    let d = ok(&anim("rate = 120.0\n")).describe();
    assert!(d.contains("rate 120 flakes/s/m², far"), "{d}");
}

#[test]
fn a_camera_path_key_must_form_an_image_with_the_scene_camera() {
    let path = "[snowfall]\n[snowfall.animation]\n[[snowfall.animation.camera]]\ntime = 0.0\n\
                position = [0.0, 2.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\n";
    // Straight down with the default up (+y): no orientation.
    let e = err(&format!(
        "{HEAD}[camera]\nposition = [1.5, 1.0, 2.0]\nlook_at = [0.0, 0.3, 0.0]\n{path}"
    ));
    assert_eq!(e.line(), 12, "{e}");
    assert!(e.message().contains("parallel to camera.up"), "{e}");
    assert!(e.help_text().is_some());
    // With up = -z (a view from above) the same key is fine, and so with the default camera.
    ok(&format!(
        "{HEAD}[camera]\nposition = [1.5, 3.0, 0.2]\nlook_at = [0.0, 0.3, 0.0]\nup = [0.0, 0.0, -1.0]\n{path}"
    ));
    // A bad scene camera is reported once, at the camera, not again at every key.
    let e = err(&format!(
        "{HEAD}[camera]\nposition = [0.0, 3.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\n{path}"
    ));
    assert_eq!(e.line(), 4, "{e}");
    assert!(e.message().starts_with("camera.up:"), "{e}");
    assert!(e.related_errors().is_empty(), "{e}");
}

#[test]
fn snowfall_drift_keys_are_located_and_default_when_left_out() {
    use snowscape_params::{DriftBoundary, DriftParams};
    let drift = |body: &str| format!("{HEAD}[snowfall]\n[snowfall.drift]\n{body}");
    // Unknown keys list the accepted ones, at the key.
    let e = err(&drift("during = 2.0\nafterwards = 1.0\n"));
    assert_eq!((e.line(), e.column()), (7, 1));
    assert!(
        e.message()
            .starts_with("snowfall.drift: unknown key `afterwards`"),
        "{e}"
    );
    for k in [
        "`enabled`",
        "`after`",
        "`threshold`",
        "`boundary`",
        "`inflow`",
    ] {
        assert!(e.message().contains(k), "{e}");
    }
    // Range errors point at the value, with the table's path.
    let e = err(&drift("during =  0.0\n"));
    assert_eq!((e.line(), e.column()), (6, 11));
    assert_eq!(
        e.message(),
        "snowfall.drift.during: expected a number in 0.1..=240, found 0"
    );
    let e = err(&drift("enabled = true\ninflow = 2.5\n"));
    assert_eq!((e.line(), e.column()), (7, 10));
    assert!(e.message().starts_with("snowfall.drift.inflow:"), "{e}");
    // 0 is "from the snow"; a written threshold is 0.05..2 m/s.
    let e = err(&drift("threshold = 0.01\n"));
    assert_eq!(e.line(), 6);
    assert!(e.message().starts_with("snowfall.drift.threshold:"), "{e}");
    ok(&drift("threshold = 0.0\n"));
    // The sides: tiled or open, nothing else.
    let e = err(&drift("boundary = \"closed\"\n"));
    assert_eq!(e.line(), 6);
    assert!(e.message().contains("unknown variant `closed`"), "{e}");
    assert!(
        e.message().contains("`tiled`") && e.message().contains("`open`"),
        "{e}"
    );
    // As an inline table too.
    let e = err(&format!("{HEAD}[snowfall]\ndrift = {{ after = -1.0 }}\n"));
    assert_eq!(e.line(), 5);
    assert!(e.message().starts_with("snowfall.drift.after:"), "{e}");
    // Left out: the defaults; written: as written; a later stage can point at its keys.
    let s = ok(&format!("{HEAD}[snowfall]\n"));
    assert_eq!(s.snowfall.unwrap().drift, DriftParams::default());
    let s = ok(&drift(
        "enabled = false\nduring = 12\nafter = 24.0\nthreshold = 0.3\nboundary = \"open\"\ninflow = 0.5\n",
    ));
    assert_eq!(s.error_at("snowfall.drift.inflow", "x").line(), 11);
    assert_eq!(
        s.snowfall.unwrap().drift,
        DriftParams {
            enabled: false,
            during: 12.0,
            after: 24.0,
            threshold: 0.3,
            boundary: DriftBoundary::Open,
            inflow: 0.5,
        }
    );
}

#[test]
fn porosity_is_checked_at_its_key_and_indexed_like_the_object_labels() {
    // Out of range, or not a number: at the value, saying what was expected.
    for bad in ["0.95", "-0.1", "1.5"] {
        let e = err(&format!(
            "{HEAD}[[object]]\nname = \"fence\"\nbox = {{ center = [0, 0.3, 0], size = [0.8, 0.6, 0.05] }}\nporosity = {bad}\n"
        ));
        assert_eq!((e.line(), e.column()), (7, 12), "{e}");
        assert_eq!(
            e.message(),
            format!(
                "object.0.porosity: expected an open-area fraction, 0 <= porosity < 0.95 \
                 (0 = solid, a slatted snow fence about 0.5), found {bad}"
            )
        );
    }
    let e = err(&format!(
        "{HEAD}[[object]]\nbox = {{ center = [0, 0.3, 0], size = [0.8, 0.6, 0.05] }}\nporosity = \"half\"\n"
    ));
    assert_eq!(e.line(), 6, "{e}");
    assert!(e.message().contains("expected a number"), "{e}");
    // Not a key of a part.
    let e = err(&format!(
        "{HEAD}[[object]]\n[[object.part]]\nsphere = {{ center = [0, 0, 0], radius = 0.1 }}\nporosity = 0.5\n"
    ));
    assert_eq!(e.line(), 7, "{e}");
    assert!(e.message().contains("unknown key `porosity`"), "{e}");

    // One entry per [[object]] in file order (a union of parts or a mesh file is still one
    // object, one label): index n is object n, label n + 2; 0 where not written.
    let dir = scratch("porosity");
    std::fs::write(
        dir.join("tet.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    let objects = "[[object]]\nname = \"post\"\ncylinder = { base = [0, 0, 0], height = 0.3, radius = 0.05 }\n\
                   [[object]]\nname = \"fence\"\nporosity = 0.5\n\
                   [[object.part]]\nbox = { center = [0, 0.2, -0.3], size = [0.8, 0.4, 0.02] }\n\
                   [[object.part]]\nbox = { center = [0, 0.2, 0.3], size = [0.8, 0.4, 0.02] }\n\
                   [[object]]\nname = \"rock\"\nmesh = \"tet.obj\"\nscale = [0.1, 0.1, 0.1]\n\
                   [[object]]\nname = \"hedge\"\nsphere = { center = [0.3, 0.1, 0.3], radius = 0.1 }\nporosity = 0\n\
                   [[object]]\nname = \"screen\"\nmesh = { path = \"tet.obj\" }\nporosity = 0.25\n";
    let path = dir.join("scene.toml");
    std::fs::write(&path, format!("{HEAD}{objects}[snowfall]\n")).unwrap();
    let s = load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 5);
    let sf = s.snowfall.unwrap();
    assert_eq!(sf.porosity, [0.0, 0.5, 0.0, 0.0, 0.25]);
    assert_eq!(
        sf.open_fraction(snowscape_core::SolidGrid::object_label(1)),
        0.5
    );
    assert_eq!(
        sf.open_fraction(snowscape_core::SolidGrid::object_label(4)),
        0.25
    );
    assert_eq!(
        sf.open_fraction(snowscape_core::SolidGrid::object_label(2)),
        0.0
    );
    assert_eq!(sf.open_fraction(1), 0.0, "the ground is solid");
    // No object writes it: all solid, one entry each.
    let s = ok(&format!(
        "{HEAD}[[object]]\nsphere = {{ center = [0, 0, 0], radius = 0.1 }}\n[snowfall]\n"
    ));
    assert_eq!(s.snowfall.unwrap().porosity, [0.0]);
    // Without [snowfall] the key is still checked, and nothing carries it.
    std::fs::write(&path, format!("{HEAD}{objects}")).unwrap();
    assert!(load(&path).unwrap().snowfall.is_none());
}
