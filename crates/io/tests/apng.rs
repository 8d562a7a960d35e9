//! Animated PNGs written by `write_apng` read back with the `png` crate's decoder.

use snowscape_io::apng::{ApngError, write_apng};
use std::io::BufReader;
use std::path::{Path, PathBuf};

fn temp_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("io-apng-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Frame `k` of a 16×8 test animation: every pixel different, every frame different.
fn frame(k: usize, w: u32, h: u32) -> Vec<u8> {
    let mut f = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h as usize {
        for x in 0..w as usize {
            f.push((x * 16 + k * 40) as u8);
            f.push((y * 30 + k * 7) as u8);
            f.push(((x ^ y) * 9 + k * 85) as u8);
        }
    }
    f
}

#[test]
fn three_frames_read_back_exactly_with_their_delay_and_loop_count() {
    let dir = temp_dir("roundtrip");
    let (w, h) = (16u32, 8u32);
    let frames: Vec<Vec<u8>> = (0..3).map(|k| frame(k, w, h)).collect();
    for (name, fps, loops, delay) in [
        ("a.png", 24.0f32, 0u32, (1u16, 24u16)),
        ("b.png", 29.97, 3, (100, 2997)),
        ("c.png", 0.5, 1, (2, 1)),
    ] {
        let path = dir.join(name);
        write_apng(&path, w, h, &frames, fps, loops, 0).unwrap();
        let file = std::fs::File::open(&path).unwrap();
        let mut reader = png::Decoder::new(BufReader::new(file)).read_info().unwrap();
        {
            let info = reader.info();
            assert_eq!((info.width, info.height), (w, h));
            assert_eq!(info.color_type, png::ColorType::Rgba);
            assert_eq!(info.bit_depth, png::BitDepth::Eight);
            assert!(info.srgb.is_some(), "sRGB chunk");
            let actl = info.animation_control.expect("acTL present");
            assert_eq!(actl.num_frames, 3);
            assert_eq!(actl.num_plays, loops);
            // The default image is the first frame of the animation (it has an fcTL).
            assert!(info.frame_control.is_some());
        }
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let mut shown = vec![0u8; (w * h * 3) as usize];
        for (k, want) in frames.iter().enumerate() {
            let out = reader.next_frame(&mut buf).unwrap();
            assert_eq!((out.width, out.height), (w, h), "frame {k}");
            compose(&mut shown, &buf[..out.buffer_size()]);
            assert_eq!(&shown, want, "frame {k} pixels as shown");
            let fctl = reader.info().frame_control.expect("fcTL");
            assert_eq!(
                (fctl.width, fctl.height, fctl.x_offset, fctl.y_offset),
                (w, h, 0, 0)
            );
            assert_eq!((fctl.delay_num, fctl.delay_den), delay, "frame {k} delay");
            let secs = f64::from(fctl.delay_num) / f64::from(fctl.delay_den);
            assert!(
                (secs * f64::from(fps) - 1.0).abs() < 1e-6,
                "{secs} s at {fps} fps"
            );
        }
        assert!(reader.next_frame(&mut buf).is_err(), "no fourth frame");
        // Nothing left behind under a temporary name.
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Blends an RGBA frame whose pixels are opaque or fully transparent over what is shown.
fn compose(shown: &mut [u8], rgba: &[u8]) {
    for (s, p) in shown.chunks_mut(3).zip(rgba.chunks(4)) {
        match p[3] {
            255 => s.copy_from_slice(&p[..3]),
            0 => {}
            a => panic!("alpha {a}: pixels are opaque or transparent"),
        }
    }
}

#[test]
fn a_tolerance_keeps_every_shown_pixel_within_it_and_shrinks_the_file() {
    let dir = temp_dir("tolerance");
    let (w, h) = (64u32, 48u32);
    // A still noisy background with a moving bright square and a faint flicker of ±2 codes.
    let noise = |i: usize| ((i * 2654435761) >> 7) as u8 & 0x3f;
    let frames: Vec<Vec<u8>> = (0..6usize)
        .map(|k| {
            let mut f = Vec::with_capacity((w * h * 3) as usize);
            for y in 0..h as usize {
                for x in 0..w as usize {
                    let i = y * w as usize + x;
                    let v = if (x / 8) == k && y < 8 {
                        250
                    } else {
                        100 + noise(i) + ((i + k) % 3) as u8
                    };
                    f.extend_from_slice(&[v, v, v / 2]);
                }
            }
            f
        })
        .collect();
    let exact = dir.join("exact.png");
    let near = dir.join("near.png");
    write_apng(&exact, w, h, &frames, 12.0, 0, 0).unwrap();
    write_apng(&near, w, h, &frames, 12.0, 0, 3).unwrap();
    let size = |p: &PathBuf| std::fs::metadata(p).unwrap().len();
    assert!(
        size(&near) < size(&exact),
        "{} vs {}",
        size(&near),
        size(&exact)
    );
    let file = std::fs::File::open(&near).unwrap();
    let mut reader = png::Decoder::new(BufReader::new(file)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let mut shown = vec![0u8; (w * h * 3) as usize];
    for (k, want) in frames.iter().enumerate() {
        let out = reader.next_frame(&mut buf).unwrap();
        compose(&mut shown, &buf[..out.buffer_size()]);
        let worst = shown
            .iter()
            .zip(want)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap();
        assert!(worst <= 3, "frame {k}: {worst} codes off");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_inputs_are_refused_with_errors_that_name_the_file_and_frame() {
    let dir = temp_dir("errors");
    let (w, h) = (16u32, 8u32);
    let path = dir.join("bad.png");
    let good = frame(0, w, h);

    let mut frames = vec![good.clone(), good.clone(), good.clone()];
    frames[2].pop();
    let e = write_apng(&path, w, h, &frames, 24.0, 0, 0).unwrap_err();
    assert!(
        matches!(
            e,
            ApngError::FrameLength {
                index: 2,
                len: 383,
                expected: 384,
                ..
            }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("bad.png") && msg.contains("frame 2"), "{msg}");

    let e = write_apng(&path, w, h, &[], 24.0, 0, 0).unwrap_err();
    assert!(matches!(e, ApngError::NoFrames { .. }), "{e:?}");
    assert!(e.to_string().contains("bad.png"));

    let e = write_apng(&path, 0, h, &[Vec::new()], 24.0, 0, 0).unwrap_err();
    assert!(matches!(e, ApngError::EmptySize { .. }), "{e:?}");

    for fps in [0.0f32, -1.0, 120.5, f32::NAN, f32::INFINITY] {
        let e = write_apng(&path, w, h, std::slice::from_ref(&good), fps, 0, 0).unwrap_err();
        assert!(matches!(e, ApngError::Fps { .. }), "{fps}: {e:?}");
        assert!(e.to_string().contains("bad.png"), "{e}");
    }
    assert!(!path.exists(), "nothing written for refused inputs");

    // 120 fps is the top of the range, and one frame is an animation too.
    write_apng(&path, w, h, &[good], 120.0, 0, 0).unwrap();
    assert!(path.exists());

    // A write that cannot happen names the file and keeps the OS error as its cause.
    let blocked = dir.join("file-not-dir");
    std::fs::write(&blocked, b"x").unwrap();
    let inside = blocked.join("a.png");
    let e = write_apng(&inside, w, h, &[frame(1, w, h)], 24.0, 0, 0).unwrap_err();
    assert!(matches!(e, ApngError::Write { .. }), "{e:?}");
    assert!(e.to_string().contains("a.png"), "{e}");
    assert!(std::error::Error::source(&e).is_some());
    std::fs::remove_dir_all(&dir).unwrap();
}
