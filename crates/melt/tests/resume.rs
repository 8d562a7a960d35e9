//! A melt stopped between two steps and resumed from its checkpoint (through its bytes)
//! ends with the uninterrupted melt's state, report (apart from timings) and time-lapse
//! frames, bit for bit; a checkpoint of another melt is refused.

use crate::common::{World, sun};
use snowscape_core::{NoProgress, SolidGrid, Vec3};
use snowscape_melt::{
    Forcing, MeltCheckpoint, MeltError, MeltInput, MeltParams, MeltReport, MeltResume, MeltState,
    WarmObject, melt_resumable,
};
use std::ops::ControlFlow;

fn world() -> World {
    let mut w = World::level([40, 20, 40], 0.02, 5);
    // A warm sphere half in the snow, and a cold post the snow leans on.
    let c = Vec3::new(0.4, 0.12, 0.4);
    w.object(0, |p| (p - c).length() < 0.08);
    w.object(1, |p| (p.x - 0.15).abs() < 0.03 && (p.z - 0.6).abs() < 0.03);
    w
}

fn params() -> MeltParams {
    MeltParams {
        hours: 9.0,
        air_temperature: 3.0,
        cloudiness: 0.2,
        frame_interval: 1.5,
        ..Default::default()
    }
}

fn input<'a>(w: &'a World, p: &'a MeltParams) -> MeltInput<'a> {
    MeltInput {
        snow: &w.snow,
        solid: &w.solid,
        params: p,
        sun: sun(180.0, 35.0),
        irradiance: 900.0,
        snow_density: 250.0,
        snow_temperature: -1.0,
        grain_size: 5e-4,
        warm: vec![WarmObject {
            label: SolidGrid::object_label(0),
            temperature: 60.0,
            emissivity: 0.95,
        }],
        emissivity: vec![0.9; 16],
        forcing: Forcing::Weather,
    }
}

fn untimed(mut r: MeltReport) -> MeltReport {
    r.seconds = 0.0;
    r.surface_seconds = 0.0;
    r.view_seconds = 0.0;
    r.energy_seconds = 0.0;
    r.conduction_seconds = 0.0;
    r.water_seconds = 0.0;
    r
}

fn same_state(a: &MeltState, b: &MeltState, what: &str) {
    for (name, x, y) in [
        ("fill", &a.fill, &b.fill),
        ("density", &a.density, &b.density),
        ("water", &a.water, &b.water),
        ("temperature", &a.temperature, &b.temperature),
        ("grain", &a.grain, &b.grain),
    ] {
        let bits = |g: &snowscape_core::Grid3<f32>| -> Vec<u32> {
            g.as_slice().iter().map(|v| v.to_bits()).collect()
        };
        assert!(bits(x) == bits(y), "{what}: {name} differs");
    }
}

#[test]
fn resumed_melt_equals_uninterrupted() {
    let (w, p) = (world(), params());
    let inp = input(&w, &p);
    let steps = p.steps();
    assert!(steps > 40, "{steps} steps");
    let mut whole_frames = Vec::new();
    let whole = melt_resumable(
        &inp,
        &NoProgress,
        &mut |t, s| whole_frames.push((t, s)),
        MeltResume {
            from: None,
            hook: &mut |_| ControlFlow::Continue(()),
        },
    )
    .unwrap();
    assert!(whole.report.meltwater_kg > 0.0, "{:?}", whole.report);

    // Stopped past the first 6-hour refresh of the views, with views cached since.
    let stop_at = steps * 3 / 4;
    let mut saved = None;
    let mut first_frames = 0;
    let stopped = melt_resumable(
        &inp,
        &NoProgress,
        &mut |_, _| first_frames += 1,
        MeltResume {
            from: None,
            hook: &mut |pt| {
                if pt.step() == stop_at {
                    saved = Some(pt.checkpoint().to_bytes());
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        },
    );
    assert!(matches!(stopped, Err(MeltError::Stopped { done, .. }) if done == stop_at));
    let cp = MeltCheckpoint::from_bytes(&saved.unwrap()).unwrap();
    assert_eq!((cp.step, cp.frames), (stop_at, first_frames));

    let mut rest = Vec::new();
    let resumed = melt_resumable(
        &inp,
        &NoProgress,
        &mut |t, s| rest.push((t, s)),
        MeltResume {
            from: Some(cp),
            hook: &mut |_| ControlFlow::Continue(()),
        },
    )
    .unwrap();
    assert_eq!(untimed(resumed.report), untimed(whole.report));
    same_state(&resumed.state, &whole.state, "final state");
    assert_eq!(first_frames as usize + rest.len(), whole_frames.len());
    for (k, (t, s)) in rest.iter().enumerate() {
        let (tw, sw) = &whole_frames[first_frames as usize + k];
        assert_eq!(t, tw);
        same_state(s, sw, &format!("frame at {t} s"));
    }
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused() {
    let (w, p) = (world(), params());
    let inp = input(&w, &p);
    let mut saved = None;
    let _ = melt_resumable(
        &inp,
        &NoProgress,
        &mut |_, _| {},
        MeltResume {
            from: None,
            hook: &mut |pt| {
                saved = Some(pt.checkpoint().to_bytes());
                ControlFlow::Break(())
            },
        },
    );
    let bytes = saved.unwrap();
    let mut flipped = bytes.clone();
    flipped[40] ^= 4;
    assert!(MeltCheckpoint::from_bytes(&flipped).is_err());
    assert!(MeltCheckpoint::from_bytes(&bytes[..bytes.len() / 2]).is_err());
    let cp = MeltCheckpoint::from_bytes(&bytes).unwrap();
    let longer = MeltParams {
        hours: 12.0,
        ..params()
    };
    let e = melt_resumable(
        &input(&w, &longer),
        &NoProgress,
        &mut |_, _| {},
        MeltResume {
            from: Some(cp),
            hook: &mut |_| ControlFlow::Continue(()),
        },
    );
    assert!(matches!(e, Err(MeltError::Checkpoint(_))), "{e:?}");
}
