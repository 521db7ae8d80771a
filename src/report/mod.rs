//! What `fbaview info`, `fbaview dump` and `fbaview pose` report, computed from loaded files. Plain data with
//! `serde` serialisation; the CLI decides how to print it.

mod avatar;
mod dump;
mod info;
mod pose;

pub use avatar::{AvatarInfo, MeshInfo, avatar_info};
pub use dump::{FrameRange, dump_json, dump_text};
pub use info::{FileInfo, ParamStats, TrackInfo, file_info};
pub use pose::{JointPose, PoseReport, pose_json, pose_text};

/// A value as JSON: an integer when it is one, else a float.
pub(crate) fn json_number(v: f32) -> serde_json::Value {
    if v.fract() == 0.0 && v.abs() < 9.0e15 {
        serde_json::Value::from(v as i64)
    } else {
        serde_json::Number::from_f64(f64::from(v))
            .map_or(serde_json::Value::Null, serde_json::Value::Number)
    }
}
