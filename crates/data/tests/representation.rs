//! The representation on synthetic clips: exact round trips, independence from facing and
//! position, and decoding of non-rotation inputs.

use stylemotion_data::check::round_trip;
use stylemotion_data::representation::{decode, encode, root_from_stance, EncodeSettings, Start};
use stylemotion_data::rig::Rig;
use stylemotion_data::DataError;
use stylemotion_motion::geom::Axis;
use stylemotion_motion::kinematics::{max_position_error, world_positions};
use stylemotion_motion::synthetic::{humanoid, humanoid_without_toes, wavy_motion};
use stylemotion_motion::{Motion, Quat, Vec3};

fn clip() -> Motion {
    wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 90, 30.0, 4)
}

#[test]
fn decode_inverts_encode_exactly() {
    let m = clip();
    let rt = round_trip(&m, Some(100.0), &EncodeSettings::default()).unwrap();
    assert_eq!(rt.frames, 90);
    assert!(rt.max_joint_error_mm < 1e-3, "{rt:?}");
    assert!(rt.root_drift_mm < 1e-3, "{rt:?}");
}

#[test]
fn a_rig_without_toes_round_trips_with_ankle_contacts() {
    // Legs that end at the ankles: the ankles fill the toe contact channels, so the layout keeps
    // its four contacts and the rig loads, encodes and decodes exactly.
    let m = wavy_motion(&humanoid_without_toes([Axis::Z, Axis::X, Axis::Y]), 90, 30.0, 4);
    let rig = Rig::from_motion(&m, Some(100.0)).unwrap();
    assert_eq!(rig.keys.feet[0], rig.keys.feet[1]);
    let rt = round_trip(&m, Some(100.0), &EncodeSettings::default()).unwrap();
    assert!(rt.max_joint_error_mm < 1e-3, "{rt:?}");
    let enc = encode(&m, &rig, &EncodeSettings::default()).unwrap();
    let w = enc.layout.width();
    let c = enc.layout.contact_start();
    for f in 0..enc.frames {
        let row = &enc.values[f * w..(f + 1) * w];
        assert_eq!(row[c], row[c + 1], "frame {f}: the left toe channel is the ankle's");
        assert_eq!(row[c + 2], row[c + 3], "frame {f}: the right toe channel is the ankle's");
    }
}

/// The same clip turned to face another way and moved elsewhere.
fn turned_and_moved(m: &Motion, yaw: f64, shift: Vec3) -> Motion {
    let mut out = m.clone();
    let q = Quat::from_axis_angle(Vec3::Y, yaw);
    let n = m.skeleton.len();
    for f in 0..m.frames() {
        out.rotations[f * n] = q * m.rotations[f * n];
        out.translations[f * n] = q.rotate(m.translations[f * n]) + shift;
    }
    out
}

#[test]
fn features_do_not_depend_on_facing_or_position() {
    let m = clip();
    let rig = Rig::from_motion(&m, Some(100.0)).unwrap();
    let s = EncodeSettings::default();
    let a = encode(&m, &rig, &s).unwrap();
    let b = encode(&turned_and_moved(&m, 2.1, Vec3::new(300.0, 0.0, -50.0)), &rig, &s).unwrap();
    let diff = a.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-9, "features differ by {diff}");
    assert!((b.start.x - a.start.x).abs() > 1.0, "the start carries the placement");
    // Decoding b's features from a's start gives a back.
    let back = decode(&b.values, &rig, a.start, 30.0);
    let err = max_position_error(&world_positions(&m), &world_positions(&back));
    assert!(err < 1e-6, "{err}");
}

#[test]
fn decode_orthonormalises_noisy_rotation_channels() {
    let m = clip();
    let rig = Rig::from_motion(&m, Some(100.0)).unwrap();
    let mut enc = encode(&m, &rig, &EncodeSettings::default()).unwrap();
    let w = enc.layout.width();
    for f in 0..enc.frames {
        for c in 0..enc.layout.rotations {
            enc.values[f * w + c] *= 1.0 + 0.01 * ((f * 7 + c) % 5) as f64;
        }
    }
    let out = decode(&enc.values, &rig, Start::default(), 30.0);
    for q in &out.rotations {
        let norm = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
        assert!((norm - 1.0).abs() < 1e-9);
    }
    assert_eq!(out.frames(), 90);
}

#[test]
fn other_skeletons_are_refused() {
    let m = clip();
    let rig = Rig::from_motion(&m, Some(100.0)).unwrap();
    let mut other = m.clone();
    other.skeleton.joints[3].name = "Renamed".into();
    let e = encode(&other, &rig, &EncodeSettings::default()).unwrap_err();
    assert!(matches!(&e, DataError::Clip(m) if m.contains("skeleton differs")), "{e}");
}

/// `values` with every frame's contact channels set to `contacts`.
fn with_contacts(values: &[f64], width: usize, contact_start: usize, contacts: [f64; 4]) -> Vec<f64> {
    let mut out = values.to_vec();
    for row in out.chunks_exact_mut(width) {
        row[contact_start..contact_start + 4].copy_from_slice(&contacts);
    }
    out
}

#[test]
fn the_stance_root_keeps_a_planted_foot_where_it_is_and_leaves_the_rest() {
    let m = clip();
    let rig = Rig::from_motion(&m, Some(100.0)).unwrap();
    let enc = encode(&m, &rig, &EncodeSettings::default()).unwrap();
    let (w, rs, cs) = (enc.layout.width(), enc.layout.root_start(), enc.layout.contact_start());
    let n = rig.skeleton.len();
    let ankle = rig.keys.feet[0];
    let planar = |values: &[f64]| -> Vec<(f64, f64)> {
        let p = world_positions(&decode(values, &rig, enc.start, 30.0));
        (0..enc.frames).map(|f| (p[f * n + ankle].x(), p[f * n + ankle].z())).collect()
    };
    let spread =
        |path: &[(f64, f64)]| path.iter().map(|&(x, z)| (x - path[0].0).hypot(z - path[0].1)).fold(0.0, f64::max);
    // The wavy clip's left ankle wanders; planted all along, it stays on one spot.
    let planted = with_contacts(&enc.values, w, cs, [1.0, 0.0, 0.0, 0.0]);
    assert!(spread(&planar(&planted)) > 1.0, "the test clip's foot should move");
    let mut fixed = planted.clone();
    root_from_stance(&mut fixed, &rig, 30.0, 0.0);
    assert!(spread(&planar(&fixed)) < 1e-9, "{}", spread(&planar(&fixed)));
    // Only the planar velocity changed.
    for (f, (a, b)) in planted.chunks_exact(w).zip(fixed.chunks_exact(w)).enumerate() {
        for ch in (0..w).filter(|&ch| ch != rs && ch != rs + 1) {
            assert_eq!(a[ch], b[ch], "frame {f}, channel {ch}");
        }
    }
    // No contact: nothing changes; a half-certain contact moves the velocity halfway.
    let mut free = with_contacts(&enc.values, w, cs, [0.0; 4]);
    let before = free.clone();
    root_from_stance(&mut free, &rig, 30.0, 0.0);
    assert_eq!(free, before);
    let mut half = with_contacts(&enc.values, w, cs, [0.5, 0.0, 0.0, 0.0]);
    root_from_stance(&mut half, &rig, 30.0, 0.0);
    for f in 0..enc.frames {
        for ch in [rs, rs + 1] {
            let want = 0.5 * (planted[f * w + ch] + fixed[f * w + ch]);
            assert!((half[f * w + ch] - want).abs() < 1e-12, "frame {f}, channel {ch}");
        }
    }
}
