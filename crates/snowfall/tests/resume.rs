//! An accumulation stopped at a resumable point and resumed from its checkpoint (through the
//! checkpoint's bytes) gives the uninterrupted run's grid, report and time-lapse snapshots,
//! bit for bit; a checkpoint of another grid is refused.

use snowscape_core::{Grid3, NoProgress, Vec3};
use snowscape_snowfall::testbed::plate_on_post;
use snowscape_snowfall::{
    AccumulateCheckpoint, RESUMABLE_EVERY, Resumable, SnowfallError, SnowfallParams,
    accumulate_resumable,
};
use std::ops::ControlFlow;

fn weather() -> SnowfallParams {
    SnowfallParams {
        wind: Vec3::new(0.8, 0.0, 0.3),
        turbulence: 0.3,
        depth: 0.1,
        ..Default::default()
    }
}

#[test]
fn resumed_run_equals_uninterrupted() {
    // 100 × 100 columns, 10 voxels of snow at 4 parcels each: 49 batches, resumable points
    // at batches 16, 32 and 48.
    let solid = plate_on_post(Vec3::new(1.0, 0.4, 1.0), 0.01, 0.3, 0.25);
    let p = weather();
    let fractions = [0.2, 0.5, 0.9];
    let mut whole_snaps: Vec<Grid3<f32>> = Vec::new();
    let mut points = Vec::new();
    let whole = accumulate_resumable(
        &solid,
        &p,
        7,
        &fractions,
        &NoProgress,
        &mut |_, g| whole_snaps.push(g),
        Resumable {
            from: None,
            hook: &mut |pt| {
                points.push(pt.parcels_done());
                ControlFlow::Continue(())
            },
        },
    )
    .unwrap();
    assert_eq!(points.len(), 3, "resumable points {points:?}");
    assert_eq!(whole_snaps.len(), 3);

    // Stopped at the second point, saved as bytes.
    let mut saved = None;
    let mut calls = 0;
    let mut first_snaps = Vec::new();
    let stopped = accumulate_resumable(
        &solid,
        &p,
        7,
        &fractions,
        &NoProgress,
        &mut |_, g| first_snaps.push(g),
        Resumable {
            from: None,
            hook: &mut |pt| {
                calls += 1;
                if calls == 2 {
                    saved = Some(pt.checkpoint().to_bytes());
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        },
    );
    match stopped {
        Err(SnowfallError::Stopped { done, total }) => {
            assert_eq!(done, points[1]);
            assert!(done < total);
        }
        other => panic!("expected a stop, got {other:?}"),
    }
    let cp = AccumulateCheckpoint::from_bytes(&saved.unwrap()).unwrap();
    assert_eq!(cp.batch, 2 * RESUMABLE_EVERY);
    assert_eq!(cp.parcels_done(), points[1]);
    let before = cp.next_snapshot as usize;
    assert_eq!(first_snaps.len(), before);

    let mut rest_snaps = Vec::new();
    let resumed = accumulate_resumable(
        &solid,
        &p,
        7,
        &fractions,
        &NoProgress,
        &mut |i, g| rest_snaps.push((i, g)),
        Resumable {
            from: Some(cp),
            hook: &mut |_| ControlFlow::Continue(()),
        },
    )
    .unwrap();
    assert_eq!(resumed.report, whole.report);
    assert!(
        resumed.snow.as_slice() == whole.snow.as_slice(),
        "the resumed grid differs from the uninterrupted one"
    );
    for (g, w) in first_snaps.iter().zip(&whole_snaps) {
        assert!(g.as_slice() == w.as_slice());
    }
    assert_eq!(before + rest_snaps.len(), whole_snaps.len());
    for (i, g) in &rest_snaps {
        assert!(
            g.as_slice() == whole_snaps[*i].as_slice(),
            "snapshot {i} differs"
        );
    }
}

#[test]
fn checkpoint_of_another_grid_is_refused() {
    let p = weather();
    let big = plate_on_post(Vec3::new(1.0, 0.4, 1.0), 0.01, 0.3, 0.25);
    let mut saved = None;
    let _ = accumulate_resumable(
        &big,
        &p,
        7,
        &[],
        &NoProgress,
        &mut |_, _| {},
        Resumable {
            from: None,
            hook: &mut |pt| {
                saved = Some(pt.checkpoint());
                ControlFlow::Break(())
            },
        },
    );
    let small = plate_on_post(Vec3::new(0.9, 0.4, 1.0), 0.01, 0.3, 0.25);
    let e = accumulate_resumable(
        &small,
        &p,
        7,
        &[],
        &NoProgress,
        &mut |_, _| {},
        Resumable {
            from: saved,
            hook: &mut |_| ControlFlow::Continue(()),
        },
    )
    .unwrap_err();
    assert!(matches!(e, SnowfallError::Checkpoint(_)), "{e}");
}
