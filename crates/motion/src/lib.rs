//! stylemotion's motion layer: BVH files, skeletons, rotations, forward kinematics, resampling
//! and mirroring. It has no machine-learning dependency, so it builds and tests in seconds.

pub mod bvh;
pub mod contacts;
pub mod error;
pub mod filter;
pub mod foot_sliding;
pub mod geom;
pub mod kinematics;
pub mod linalg;
pub mod mirror;
pub mod motion;
pub mod motion_kept;
pub mod postprocess;
pub mod resample;
pub mod retarget;
pub mod rng;
pub mod skeleton;
pub mod synthetic;

pub use bvh::{read_bvh, write_bvh, Bvh, BvhError};
pub use error::{MapFileError, RigError};
pub use geom::{Axis, Mat3, Quat, Vec3};
pub use motion::Motion;
pub use skeleton::{Channel, Joint, KeyJoints, Side, Skeleton};
