//! Checks of the built avatar: measurements of the re-posed body (arms, hands, spine, feet)
//! and renders from several sides.

use std::path::Path;

use anyhow::Result;
use fbaview::standard::joints::JOINTS;
use glam::Vec3;

use crate::face_points::FpVertex;
use crate::fapu::Fapu0;
use crate::model::{Avatar, Mesh};
use crate::render::{Layer, Picture, View};
use fbaview::standard::feature_points::feature_point;

const SKIN: [u8; 3] = [222, 184, 160];

/// Where the midline (x = 0) body surface is behind (smallest z) and in front (largest z) at
/// height `y`, by intersecting the triangles with the line x = 0, y = y.
pub fn midline_depths(body: &Mesh, y: f32) -> Option<(f32, f32)> {
    let mut lo = f32::INFINITY;
    let mut hi = f32::NEG_INFINITY;
    for t in &body.primitives[0].1 {
        let p = t.map(|i| body.positions[i as usize]);
        let d = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
        if d.abs() < 1e-12 {
            continue;
        }
        let u = (-p[0].x * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (y - p[0].y)) / d;
        let v = ((p[1].x - p[0].x) * (y - p[0].y) + p[0].x * (p[1].y - p[0].y)) / d;
        if u < 0.0 || v < 0.0 || u + v > 1.0 {
            continue;
        }
        let z = p[0].z + u * (p[1].z - p[0].z) + v * (p[2].z - p[0].z);
        lo = lo.min(z);
        hi = hi.max(z);
    }
    (lo <= hi).then_some((lo, hi))
}

/// The body vertices whose strongest joint is one of `joints`.
fn dominated_by(body: &Mesh, joints: &[&str]) -> Vec<usize> {
    let ids: Vec<u8> = joints
        .iter()
        .filter_map(|n| JOINTS.iter().position(|j| j.name == *n))
        .map(|i| i as u8)
        .collect();
    (0..body.positions.len())
        .filter(|&i| ids.contains(&body.joints[i][0]))
        .collect()
}

/// Smallest distance between two vertex sets, and the pair.
fn gap(body: &Mesh, a: &[usize], b: &[usize]) -> (f32, usize, usize) {
    let mut best = (f32::INFINITY, 0, 0);
    for &i in a {
        for &j in b {
            let d = body.positions[i].distance(body.positions[j]);
            if d < best.0 {
                best = (d, i, j);
            }
        }
    }
    best
}

/// Prints the measurements; returns the problems found.
pub fn measure(a: &Avatar) -> Vec<String> {
    let body = &a.body;
    let mut problems = Vec::new();
    println!("body checks:");
    for side in ["l", "r"] {
        let j = |n: &str| format!("{side}_{n}");
        let mut fingers = vec![j("wrist")];
        for f in ["thumb", "index", "middle", "ring", "pinky"] {
            for k in 0..=3 {
                fingers.push(format!("{side}_{f}{k}"));
            }
        }
        let hand_names: Vec<&str> = fingers.iter().map(String::as_str).collect();
        let hand = dominated_by(body, &hand_names);
        let wrist = dominated_by(body, &[&j("wrist")]);
        let forearm = dominated_by(body, &[&j("elbow")]);
        let thigh = dominated_by(body, &[&j("hip")]);
        let trunk_names: Vec<&str> = JOINTS
            .iter()
            .map(|d| d.name)
            .filter(|n| n.starts_with('v') || *n == "HumanoidRoot" || *n == "sacroiliac")
            .collect();
        let trunk = dominated_by(body, &trunk_names);
        let (d_wrist, _, _) = gap(body, &wrist, &thigh);
        let (d_hand, _, _) = gap(body, &hand, &thigh);
        let mut arm: Vec<usize> = forearm.clone();
        arm.extend(&hand);
        let (d_trunk, ia, it) = gap(body, &arm, &trunk);
        // A lower-arm or hand vertex behind the trunk's surface (against its normal) is inside.
        let inside = arm
            .iter()
            .filter(|&&i| {
                let (d, _, k) = gap(body, &[i], &trunk);
                d < 0.03 && (body.positions[i] - body.positions[k]).dot(body.normals[k]) < 0.0
            })
            .count();
        let wrist_y = a.centres[j("wrist").as_str()].y;
        let hip_y = a.centres[j("hip").as_str()].y;
        println!(
            "  {side}: wrist joint y {wrist_y:.3} (hip {hip_y:.3}); wrist skin to thigh skin \
             {d_wrist:.3} m, hand to thigh {d_hand:.3} m; forearm/hand to trunk {d_trunk:.3} m \
             (vertices {ia}/{it}), forearm/hand vertices inside the trunk: {inside}"
        );
        if wrist_y >= hip_y || d_wrist > 0.10 || inside > 0 {
            problems.push(format!("{side} arm: not hanging at the side as required"));
        }
    }
    let mut outside = Vec::new();
    for name in crate::mapping::spine_chain().unwrap_or_default() {
        let c = a.centres[name];
        if let Some((back, _)) = midline_depths(body, c.y)
            && c.z < back
        {
            outside.push(format!("{name} {:.3}", back - c.z));
        }
    }
    println!(
        "  vertebrae behind the back skin (m): {}",
        if outside.is_empty() {
            "none".to_string()
        } else {
            outside.join(", ")
        }
    );
    let floor = body
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    let top = body
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::NEG_INFINITY, f32::max);
    println!("  lowest point y {floor:.4} m, height {top:.3} m");
    problems
}

/// Prints the face binding: the bound points, the FAPU against the §4.5 estimate, the regions.
pub fn print_face(a: &Avatar) -> Result<()> {
    println!("feature points (FP, mesh:vertex, neutral position in m, description):");
    for (label, fp) in &a.face.points {
        let p = a.fp_position(*fp);
        let (mesh, v) = match *fp {
            FpVertex::Body(i) => ("body", i),
            FpVertex::Eyes(i) => ("eyes", i),
            FpVertex::Teeth(i) => ("teeth", i),
        };
        let what = feature_point(label).map_or("", |d| d.description);
        println!(
            "  {label:>5}  {mesh:>5}:{v:<5}  ({:+.4}, {:.4}, {:.4})  {what}",
            p.x, p.y, p.z
        );
    }
    for l in &a.face.report {
        println!("  {l}");
    }
    let est = Fapu0::estimate()?;
    println!("FAPU0 (m), this face vs the estimated neutral face of docs/BODY-AND-FACE.md §4.5:");
    for ((name, v), (_, e)) in a.face.fapu.named().iter().zip(est.named()) {
        println!("  {name:>6} {v:.4}  (estimate {e:.4}, ratio {:.2})", v / e);
    }
    let sizes: Vec<String> = a
        .face
        .regions
        .iter()
        .map(|(n, v)| format!("{n} {}", v.len()))
        .collect();
    println!("face regions (vertices): {}", sizes.join(", "));
    Ok(())
}

pub fn render_views(a: &Avatar, dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let layers = [
        Layer {
            positions: &a.body.positions,
            triangles: &a.body.primitives[0].1,
            colour: SKIN,
        },
        Layer {
            positions: &a.eyes.positions,
            triangles: &a.eyes.primitives[0].1,
            colour: [250, 250, 250],
        },
        Layer {
            positions: &a.eyes.positions,
            triangles: &a.eyes.primitives[1].1,
            colour: [70, 110, 160],
        },
        Layer {
            positions: &a.eyes.positions,
            triangles: &a.eyes.primitives[2].1,
            colour: [10, 10, 10],
        },
        Layer {
            positions: &a.teeth.positions,
            triangles: &a.teeth.primitives[0].1,
            colour: [245, 245, 230],
        },
        Layer {
            positions: &a.teeth.positions,
            triangles: &a.teeth.primitives[1].1,
            colour: [200, 90, 90],
        },
    ];
    let body_centre = Vec3::new(0.0, 0.9, 0.0);
    let head = a.centres["skullbase"] + Vec3::new(0.0, -0.03, 0.05);
    let v = |name, right, up, toward, centre, half_height, clip_x| View {
        name,
        right,
        up,
        toward,
        centre,
        half_height,
        clip_x,
    };
    let views = [
        v("front", Vec3::X, Vec3::Y, Vec3::Z, body_centre, 0.95, None),
        v(
            "back",
            Vec3::NEG_X,
            Vec3::Y,
            Vec3::NEG_Z,
            body_centre,
            0.95,
            None,
        ),
        v(
            "left",
            Vec3::NEG_Z,
            Vec3::Y,
            Vec3::X,
            body_centre,
            0.95,
            None,
        ),
        v(
            "right",
            Vec3::Z,
            Vec3::Y,
            Vec3::NEG_X,
            body_centre,
            0.95,
            None,
        ),
        v(
            "section",
            Vec3::NEG_Z,
            Vec3::Y,
            Vec3::X,
            body_centre,
            0.95,
            Some(0.0),
        ),
        v("top", Vec3::X, Vec3::NEG_Z, Vec3::Y, body_centre, 0.5, None),
        v(
            "hand_front",
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            a.centres["l_wrist"] - Vec3::new(0.0, 0.05, 0.0),
            0.15,
            None,
        ),
        v(
            "hand_side",
            Vec3::NEG_Z,
            Vec3::Y,
            Vec3::X,
            a.centres["l_wrist"] - Vec3::new(0.0, 0.05, 0.0),
            0.15,
            None,
        ),
        v(
            "shoulder_back",
            Vec3::NEG_X,
            Vec3::Y,
            Vec3::NEG_Z,
            a.centres["l_shoulder"] - Vec3::new(0.1, 0.1, 0.0),
            0.25,
            None,
        ),
        v("face", Vec3::X, Vec3::Y, Vec3::Z, head, 0.13, None),
        v("face_side", Vec3::NEG_Z, Vec3::Y, Vec3::X, head, 0.13, None),
        v(
            "mouth",
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            a.fp_position(
                a.face
                    .points
                    .iter()
                    .find(|p| p.0 == "2.2")
                    .map_or(crate::face_points::FpVertex::Body(0), |p| p.1),
            ),
            0.04,
            None,
        ),
    ];
    let mut written = Vec::new();
    for v in views {
        let (w, h) = if v.name.starts_with("face")
            || v.name.starts_with("hand")
            || v.name.starts_with("shoulder")
            || v.name == "top"
            || v.name == "mouth"
        {
            (800, 800)
        } else {
            (600, 1200)
        };
        let mut pic = Picture::new(v, w, h, &layers);
        if v.name.starts_with("face") || v.name == "mouth" {
            for (label, fp) in &a.face.points {
                let colour = match label.split('.').next() {
                    Some("2") => [0, 160, 0],
                    Some("8") => [0, 90, 255],
                    Some("3") => [255, 0, 255],
                    Some("4") => [255, 140, 0],
                    Some("6") => [0, 200, 200],
                    _ => [230, 0, 0],
                };
                pic.marker(a.fp_position(*fp), colour, 3);
            }
        } else {
            pic.hline(0.0, [0, 120, 0]);
            for c in a.centres.values() {
                pic.marker(*c, [200, 0, 0], 2);
            }
        }
        let path = dir.join(format!("{}.png", v.name));
        pic.write_png(&path)?;
        written.push(path);
    }
    Ok(written)
}
