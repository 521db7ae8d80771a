//! The committed `assets/avatar.glb` against the contract of `docs/AVATAR.md` (tests only): it
//! reads back with the `gltf` crate, stays under the size limit, has the H-Anim joint nodes
//! with identity rotations at the Annex 5 centres, the `body` / `eyes` / `teeth` meshes, the 52
//! named face units and every FAP feature point bound; its licence notice is the generator's.

#[cfg(test)]
mod tests {
    use fbaview::standard::joints::JOINTS;
    use serde_json::Value;

    use crate::face_points::needed;

    fn asset(name: &str) -> Vec<u8> {
        let path = crate::root().join("assets").join(name);
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// The JSON chunk of a GLB.
    fn json_chunk(glb: &[u8]) -> Value {
        let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        assert_eq!(&glb[16..20], b"JSON");
        serde_json::from_slice(&glb[20..20 + len]).unwrap()
    }

    #[test]
    fn committed_avatar_meets_the_contract() {
        let glb = asset("avatar.glb");
        assert!(glb.len() < crate::MAX_BYTES, "{} bytes", glb.len());
        let summary = fbaview::export::glb::verify(&glb).unwrap();
        assert_eq!(summary.meshes, 3);
        let doc = json_chunk(&glb);
        assert!(doc.get("extensionsUsed").is_none());
        assert!(
            doc["asset"]["copyright"]
                .as_str()
                .unwrap()
                .contains("CC0 1.0")
        );

        // Joints: JOINTS order, identity rotation and scale, world centres at Annex 5.
        let nodes = doc["nodes"].as_array().unwrap();
        let mut world: Vec<[f64; 3]> = Vec::new();
        for (i, j) in JOINTS.iter().enumerate() {
            let n = &nodes[i];
            assert_eq!(n["name"], j.name);
            assert!(n.get("rotation").is_none() && n.get("scale").is_none());
            let t: Vec<f64> = n["translation"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let w = match j.parent {
                Some(p) => {
                    let pw = world[JOINTS.iter().position(|k| k.name == p).unwrap()];
                    [pw[0] + t[0], pw[1] + t[1], pw[2] + t[2]]
                }
                None => [t[0], t[1], t[2]],
            };
            world.push(w);
            if let Some(c) = j.annex5_centre {
                for k in 0..3 {
                    assert!((w[k] - f64::from(c[k])).abs() < 1e-6, "{} {w:?}", j.name);
                }
            }
        }
        let skin = &doc["skins"][0];
        assert_eq!(skin["joints"].as_array().unwrap().len(), JOINTS.len());

        // Meshes and their nodes.
        let meshes = doc["meshes"].as_array().unwrap();
        let names: Vec<&str> = meshes.iter().map(|m| m["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["body", "eyes", "teeth"]);
        for (k, name) in names.iter().enumerate() {
            let node = &nodes[JOINTS.len() + k];
            assert_eq!(node["name"], *name);
            assert_eq!(node["mesh"], k);
            assert_eq!(node["skin"], 0);
        }
        let body = &meshes[0];
        let targets = body["extras"]["targetNames"].as_array().unwrap();
        assert_eq!(targets.len(), 52);
        assert!(targets.iter().any(|t| t == "jawOpen"));
        assert_eq!(
            body["primitives"][0]["targets"].as_array().unwrap().len(),
            52
        );
        assert_eq!(
            meshes[2]["extras"]["targetNames"],
            body["extras"]["targetNames"]
        );

        // The face binding.
        let mpeg4 = &body["extras"]["mpeg4"];
        let fps = mpeg4["feature_points"].as_object().unwrap();
        for fp in needed() {
            let v = &fps[fp];
            assert!(
                v.is_u64() || (v["mesh"].is_string() && v["vertex"].is_u64()),
                "{fp}: {v}"
            );
        }
        assert_eq!(fps["3.5"]["mesh"], "eyes");
        assert_eq!(fps["6.1"]["mesh"], "teeth");
        for region in [
            "upper_lip",
            "lower_lip",
            "jaw",
            "l_upper_eyelid",
            "l_lower_eyelid",
            "r_upper_eyelid",
            "r_lower_eyelid",
            "face",
        ] {
            assert!(!mpeg4["face_regions"][region].as_array().unwrap().is_empty());
        }
        assert!(
            !mpeg4["eyes"]["l_pupil_vertices"]
                .as_array()
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn committed_notice_is_the_generators() {
        assert_eq!(
            String::from_utf8(asset("avatar.LICENSE.md")).unwrap(),
            crate::licence::NOTICE
        );
    }
}
