//! What `fbaview pose` reports: one frame's posed skeleton (world position and rotation of every
//! joint) and the avatar's feature points, as a table or as JSON. Values are rounded to 1e-6
//! (a micrometre; a millionth for quaternions) and −0 is written as 0, so that the output is
//! stable across machines.

/// One joint of the posed skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPose {
    /// The H-Anim joint name.
    pub name: String,
    /// World position, metres.
    pub position: [f32; 3],
    /// World rotation, quaternion `x y z w`.
    pub rotation: [f32; 4],
}

/// One frame's pose and what it was read with.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseReport {
    pub frame: u64,
    /// Level of articulation of the skeleton.
    pub loa: u8,
    /// The body convention's name.
    pub convention: String,
    /// How BAPs map to joints, in words (`BAP signs …`, `its own BAP table`).
    pub joint_table: String,
    /// The angle unit's name.
    pub angle_unit: String,
    pub joints: Vec<JointPose>,
    /// Where the feature points came from (the avatar's source).
    pub model: String,
    /// Feature points: label and world position, metres.
    pub feature_points: Vec<(String, [f32; 3])>,
}

/// Rounded to 1e-6, −0 as 0.
fn round(v: f32) -> f64 {
    let x = (f64::from(v) * 1e6).round() / 1e6;
    if x == 0.0 { 0.0 } else { x }
}

/// `{"frame":n,"joints":{name:{"p":[x,y,z],"q":[x,y,z,w]}},"feature_points":{label:[x,y,z]}}`.
pub fn pose_json(r: &PoseReport) -> serde_json::Value {
    let joints: serde_json::Map<String, serde_json::Value> = r
        .joints
        .iter()
        .map(|j| {
            let value = serde_json::json!({
                "p": j.position.map(round),
                "q": j.rotation.map(round),
            });
            (j.name.clone(), value)
        })
        .collect();
    let points: serde_json::Map<String, serde_json::Value> = r
        .feature_points
        .iter()
        .map(|(l, v)| (l.clone(), serde_json::json!(v.map(round))))
        .collect();
    serde_json::json!({ "frame": r.frame, "joints": joints, "feature_points": points })
}

/// The table: a header line, one line per joint, then the feature points.
pub fn pose_text(r: &PoseReport) -> String {
    let mut text = format!(
        "frame {}: {} joints (LOA {}), convention {}, {}, angle unit {}\n\
         {:<20} {:>9} {:>9} {:>9}   {:>9} {:>9} {:>9} {:>9}\n",
        r.frame,
        r.joints.len(),
        r.loa,
        r.convention,
        r.joint_table,
        r.angle_unit,
        "joint",
        "x (m)",
        "y (m)",
        "z (m)",
        "qx",
        "qy",
        "qz",
        "qw"
    );
    for j in &r.joints {
        let [x, y, z] = j.position.map(round);
        let [qx, qy, qz, qw] = j.rotation.map(round);
        text.push_str(&format!(
            "{:<20} {x:>9.4} {y:>9.4} {z:>9.4}   {qx:>9.5} {qy:>9.5} {qz:>9.5} {qw:>9.5}\n",
            j.name
        ));
    }
    if !r.feature_points.is_empty() {
        text.push_str(&format!("feature points of {} (m)\n", r.model));
        for (l, v) in &r.feature_points {
            let [x, y, z] = v.map(round);
            text.push_str(&format!("{l:<20} {x:>9.4} {y:>9.4} {z:>9.4}\n"));
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> PoseReport {
        PoseReport {
            frame: 3,
            loa: 1,
            convention: "mpeg4".into(),
            joint_table: "BAP signs standard".into(),
            angle_unit: "1e-5 rad".into(),
            joints: vec![JointPose {
                name: "skullbase".into(),
                position: [0.0, 1.63, -0.0000001],
                rotation: [0.0, 0.0, 0.0, 1.0],
            }],
            model: "avatar.glb".into(),
            feature_points: vec![("2.1".into(), [0.0, 1.52, 0.07])],
        }
    }

    #[test]
    fn json_rounds_and_writes_minus_zero_as_zero() {
        let v = pose_json(&report());
        assert_eq!(v["frame"], 3);
        let p = &v["joints"]["skullbase"]["p"];
        assert_eq!(p[2].as_f64(), Some(0.0));
        assert_eq!(serde_json::to_string(&p[2]).unwrap(), "0.0");
        assert!((p[1].as_f64().unwrap() - 1.63).abs() < 1e-9);
        assert_eq!(v["feature_points"]["2.1"][2].as_f64(), Some(0.07));
    }

    #[test]
    fn the_table_has_a_header_a_line_per_joint_and_the_points() {
        let t = pose_text(&report());
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[0].starts_with("frame 3: 1 joints (LOA 1), convention mpeg4"));
        assert!(lines[2].starts_with("skullbase") && lines[2].contains("1.6300"));
        assert_eq!(lines[3], "feature points of avatar.glb (m)");
        assert!(lines[4].starts_with("2.1"));
    }
}
