//! Forward kinematics, resampling and mirroring on synthetic skeletons with known answers.

use stylemotion_motion::geom::{Axis, Quat, Vec3};
use stylemotion_motion::kinematics::{max_position_error, world_positions, world_transforms};
use stylemotion_motion::mirror::{mirror, unpaired_joints};
use stylemotion_motion::resample::resample;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};
use stylemotion_motion::Motion;

const ZXY: [Axis; 3] = [Axis::Z, Axis::X, Axis::Y];

#[test]
fn known_rotations_give_known_positions() {
    let sk = humanoid(ZXY);
    let mut m = Motion::rest(&sk, 1, 1.0 / 30.0);
    let hips = sk.find("Hips").unwrap();
    let arm = sk.find("LeftArm").unwrap();
    let hand = sk.find("LeftHand").unwrap();
    // Root at (1, 2, 3), turned 90° about Y: local +X becomes world −Z.
    m.translations[hips] = Vec3::new(1.0, 2.0, 3.0);
    m.rotations[hips] = Quat::from_axis_angle(Vec3::Y, std::f64::consts::FRAC_PI_2);
    // Left arm raised 90° about Z: the arm's +X bones point up.
    m.rotations[arm] = Quat::from_axis_angle(Vec3::Z, std::f64::consts::FRAC_PI_2);
    let pos = world_positions(&m);
    // Spine is at root + (0, 10, 0); the arm joint at spine + Ry(90°)(18, 35, 0) = (0, 45, -18).
    let arm_pos = Vec3::new(1.0, 2.0 + 45.0, 3.0 - 18.0);
    assert!((pos[arm] - arm_pos).norm() < 1e-9, "{:?}", pos[arm]);
    // Forearm 28 and hand 25 along the raised arm: straight up.
    let hand_pos = arm_pos + Vec3::new(0.0, 53.0, 0.0);
    assert!((pos[hand] - hand_pos).norm() < 1e-9, "{:?}", pos[hand]);
    let (rot, _) = world_transforms(&m);
    assert!(rot[hand].angle_to(m.rotations[hips] * m.rotations[arm]) < 1e-12);
}

#[test]
fn resampling_an_integer_ratio_picks_frames_exactly() {
    let sk = humanoid(ZXY);
    let m = wavy_motion(&sk, 121, 120.0, 7);
    let r = resample(&m, 30.0);
    assert_eq!(r.frames(), 31);
    assert!((r.fps() - 30.0).abs() < 1e-12);
    for k in 0..31 {
        for j in 0..sk.len() {
            assert_eq!(r.rotation(k, j), m.rotation(4 * k, j));
            assert_eq!(r.translation(k, j), m.translation(4 * k, j));
        }
    }
}

#[test]
fn resampling_up_interpolates_rotations_on_the_sphere() {
    let sk = humanoid(ZXY);
    let mut m = Motion::rest(&sk, 2, 1.0 / 30.0);
    let n = sk.len();
    m.rotations[n + 3] = Quat::from_axis_angle(Vec3::X, 1.2);
    m.translations[n] = Vec3::new(10.0, 0.0, 0.0);
    let r = resample(&m, 60.0);
    assert_eq!(r.frames(), 3);
    // The midpoint rotation is the half angle (a per-Euler-channel average would be too, for one
    // axis; two axes below show the difference).
    assert!(r.rotation(1, 3).angle_to(Quat::from_axis_angle(Vec3::X, 0.6)) < 1e-9);
    assert!((r.translation(1, 0) - Vec3::new(5.0, 0.0, 0.0)).norm() < 1e-12);
    // A rotation about a tilted axis stays on that axis at the midpoint.
    let axis = Vec3::new(1.0, 1.0, 0.0);
    m.rotations[n + 4] = Quat::from_axis_angle(axis, 2.0);
    let r = resample(&m, 60.0);
    assert!(r.rotation(1, 4).angle_to(Quat::from_axis_angle(axis, 1.0)) < 1e-9);
}

#[test]
fn mirrored_positions_are_reflected_and_sides_swapped() {
    let sk = humanoid(ZXY);
    let m = wavy_motion(&sk, 40, 30.0, 3);
    assert!(unpaired_joints(&sk).is_empty());
    let mm = mirror(&m);
    let (p, q) = (world_positions(&m), world_positions(&mm));
    let pair = sk.mirror_map();
    let n = sk.len();
    for f in 0..m.frames() {
        for j in 0..n {
            let expect = p[f * n + j];
            let got = q[f * n + pair[j]];
            assert!((got - Vec3::new(-expect.x(), expect.y(), expect.z())).norm() < 1e-9, "frame {f} joint {j}");
        }
    }
}

#[test]
fn mirroring_twice_is_identity() {
    for order in [ZXY, [Axis::X, Axis::Y, Axis::Z], [Axis::Y, Axis::Z, Axis::X]] {
        let sk = humanoid(order);
        let m = wavy_motion(&sk, 25, 30.0, 11);
        let back = mirror(&mirror(&m));
        assert!(m.max_rotation_difference(&back) < 1e-9);
        let err = max_position_error(&world_positions(&m), &world_positions(&back));
        assert!(err < 1e-9, "{err}");
    }
}

#[test]
fn mirroring_an_asymmetric_frame_rig_keeps_positions_exact() {
    // Right-side bones point the other way along their local X, as on Bandai-Namco's arms.
    let mut sk = humanoid(ZXY);
    for name in ["RightForeArm", "RightHand"] {
        let j = sk.find(name).unwrap();
        sk.joints[j].offset = Vec3::new(-sk.joints[j].offset.x(), 0.0, 0.0);
    }
    let m = wavy_motion(&sk, 20, 30.0, 5);
    let mm = mirror(&m);
    let (p, q) = (world_positions(&m), world_positions(&mm));
    let pair = sk.mirror_map();
    let n = sk.len();
    for j in 0..n {
        let e = p[5 * n + j];
        assert!((q[5 * n + pair[j]] - Vec3::new(-e.x(), e.y(), e.z())).norm() < 1e-9);
    }
    assert!(m.max_rotation_difference(&mirror(&mm)) < 1e-9);
}
