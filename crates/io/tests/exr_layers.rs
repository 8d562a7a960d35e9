//! The compositing EXR (`image::write_exr_layers`): read back with the `exr` crate's own
//! reader, every channel is there under its name, `float32`, with the values written; the
//! same picture gives the same bytes; mismatched buffers are refused.

use snowscape_io::image::{EXR_LAYER_CHANNELS, ExrPasses, write_exr_layers};

struct Picture {
    w: u32,
    h: u32,
    rgb: Vec<[f32; 3]>,
    z: Vec<f32>,
    coverage: Vec<f32>,
    snow: Vec<f32>,
    normal: Vec<[f32; 3]>,
    id: Vec<u32>,
}

impl Picture {
    fn new(w: u32, h: u32) -> Self {
        let n = (w * h) as usize;
        let f = |i: usize| i as f32 * 0.618;
        Self {
            w,
            h,
            rgb: (0..n)
                .map(|i| {
                    [
                        f(i).sin().abs() * 3.0,
                        (f(i) * 0.3).cos().abs(),
                        1.0 / (1.0 + f(i)),
                    ]
                })
                .collect(),
            z: (0..n)
                .map(|i| if i % 7 == 0 { 1e10 } else { 0.5 + f(i) })
                .collect(),
            coverage: (0..n).map(|i| (i % 5) as f32 / 4.0).collect(),
            snow: (0..n).map(|i| (i % 3) as f32 / 2.0).collect(),
            normal: (0..n)
                .map(|i| {
                    let a = f(i);
                    [a.cos() * 0.6, 0.8, a.sin() * 0.6]
                })
                .collect(),
            id: (0..n).map(|i| (i % 9) as u32).collect(),
        }
    }

    fn passes(&self) -> ExrPasses<'_> {
        ExrPasses {
            z: &self.z,
            coverage: &self.coverage,
            snow: &self.snow,
            normal: &self.normal,
            object_id: &self.id,
        }
    }
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("snowscape-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn every_channel_reads_back_by_name() {
    let p = Picture::new(37, 23);
    let dir = temp_dir("exr-layers");
    let path = dir.join("image.exr");
    write_exr_layers(&path, p.w, p.h, &p.rgb, &p.passes()).unwrap();
    // No temporary file is left beside it.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["image.exr"]);

    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(&path)
        .unwrap();
    assert_eq!(image.layer_data.len(), 1, "one part");
    let layer = &image.layer_data[0];
    assert_eq!(layer.size, Vec2(p.w as usize, p.h as usize));
    assert_eq!(layer.encoding.compression, Compression::ZIP16);
    let got: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    assert_eq!(got, EXR_LAYER_CHANNELS);
    let channel = |name: &str| -> Vec<f32> {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .unwrap();
        match &c.sample_data {
            FlatSamples::F32(v) => v.clone(),
            other => panic!("{name}: not float32: {other:?}"),
        }
    };
    let col = |v: &[[f32; 3]], k: usize| v.iter().map(|p| p[k]).collect::<Vec<f32>>();
    assert_eq!(channel("R"), col(&p.rgb, 0));
    assert_eq!(channel("G"), col(&p.rgb, 1));
    assert_eq!(channel("B"), col(&p.rgb, 2));
    assert_eq!(channel("Z"), p.z);
    assert_eq!(channel("N.X"), col(&p.normal, 0));
    assert_eq!(channel("N.Y"), col(&p.normal, 1));
    assert_eq!(channel("N.Z"), col(&p.normal, 2));
    assert_eq!(channel("coverage.A"), p.coverage);
    assert_eq!(channel("snow.A"), p.snow);
    let ids: Vec<f32> = p.id.iter().map(|&i| i as f32).collect();
    assert_eq!(channel("id.X"), ids);
    // A few values by position (row-major from the top-left): pixel (x, y) = (5, 2).
    let at = 2 * p.w as usize + 5;
    assert_eq!(channel("R")[at], p.rgb[at][0]);
    assert_eq!(channel("id.X")[at], (at % 9) as f32);
    assert_eq!(channel("Z")[0], 1e10);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_bytes_every_time_and_the_beauty_as_the_rgb_writer() {
    let p = Picture::new(61, 40);
    let dir = temp_dir("exr-layers-bytes");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    write_exr_layers(&a, p.w, p.h, &p.rgb, &p.passes()).unwrap();
    write_exr_layers(&b, p.w, p.h, &p.rgb, &p.passes()).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // A reader that knows only RGB (the `image` crate) sees the picture.
    let back = image::open(&a).unwrap().into_rgb32f();
    assert_eq!((back.width(), back.height()), (p.w, p.h));
    for (q, want) in back.pixels().zip(&p.rgb) {
        assert_eq!(q.0, *want);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mismatched_buffers_are_refused_and_nothing_is_written() {
    let p = Picture::new(8, 6);
    let dir = temp_dir("exr-layers-bad");
    let path = dir.join("image.exr");
    let short = &p.snow[..p.snow.len() - 1];
    let passes = ExrPasses {
        snow: short,
        ..p.passes()
    };
    let e = write_exr_layers(&path, p.w, p.h, &p.rgb, &passes).unwrap_err();
    assert!(e.to_string().contains("snow"), "{e}");
    assert!(!path.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
