//! The CLI on good input: info, dump and convert; installing (completions, man pages, the Debian
//! package) in [`install`]; live streams sent and received over loopback in [`live`].

mod install;
mod live;

use crate::common::{self, run};

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn no_arguments_without_a_display_describes_the_bundled_demo() {
    // With a display, no arguments open the viewer (`ui_cli`); without one, `info`.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run fbaview");
    let (code, out, err) = (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert_eq!(code, 0, "{err}");
    // The demo is the .fba our encoder wrote (cargo xtask demo): face and body in one stream.
    assert!(out.contains("assets/demo.fba"), "{out}");
    assert!(out.contains("250 planes (1 I)"), "{out}");
    assert!(out.contains("close_t_l_eyelid"), "{out}");
    assert!(out.contains("r_elbow_flexion"), "{out}");
    assert!(
        out.contains("expressions 0 neutral, 1 joy, 6 surprise"),
        "{out}"
    );
}

#[test]
fn info_json_describes_a_sample() {
    let (code, out, err) = run(&["info", s(&common::sample("hi.bap")), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["format"], "bap");
    assert_eq!(v["version"], "3.2");
    assert_eq!(v["name"], "hello.bap");
    assert_eq!(v["mask_entries"], 186);
    assert_eq!(v["body"]["fps"], 15.0);
    assert_eq!(v["body"]["frames"], 49);
    let params = v["body"]["params"].as_array().unwrap();
    assert_eq!(params.len(), 20);
    let elbow = params
        .iter()
        .find(|p| p["name"] == "r_elbow_flexion")
        .unwrap();
    assert_eq!(elbow["number"], 39);
    // docs/SAMPLES.md: r_elbow_flexion 424…64743.
    assert_eq!(
        (elbow["min"].as_f64(), elbow["max"].as_f64()),
        (Some(424.0), Some(64743.0))
    );
    assert!(v["notes"][0].as_str().unwrap().contains("within 180 deg"));
}

#[test]
fn info_flags_implausible_values_for_the_angle_unit() {
    let (code, out, _) = run(&[
        "info",
        s(&common::sample("show.bap")),
        "--bap-angle-unit",
        "pi-1e-5rad",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("look implausible for the angle unit pi-1e-5rad"),
        "{out}"
    );
    let (_, out, _) = run(&["info", s(&common::sample("show.bap"))]);
    assert!(out.contains("BAP angles read as 1e-5rad"), "{out}");
}

#[test]
fn dump_json_has_the_documented_shape_and_only_parameters_ever_set() {
    let (code, out, err) = run(&[
        "dump",
        s(&common::sample("xface_anger.fap")),
        "--frames",
        "49..50",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["fps"], 25.0);
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[1]["frame"], 50);
    let fap = frames[1]["fap"].as_object().unwrap();
    assert_eq!(fap.len(), 48);
    assert_eq!(fap["3"], 82);
    assert_eq!(fap["48"], 1237);
    assert!(!fap.contains_key("21"));
    assert!(frames[1]["bap"].as_object().unwrap().is_empty());
    assert!(frames[1]["viseme"].as_object().unwrap().is_empty());
    // Keys in parameter order.
    let keys: Vec<u32> = fap.keys().map(|k| k.parse().unwrap()).collect();
    assert!(keys.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn dump_of_a_face_and_body_pair() {
    let dir = tempfile::tempdir().unwrap();
    let fap = dir.path().join("p.fap");
    let bap = dir.path().join("p.bap");
    let mask68 = (1..=68)
        .map(|n| if n == 1 || n == 3 { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ");
    let mask186 = (1..=186)
        .map(|n| if n == 50 { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ");
    std::fs::write(&fap, format!("2.1 p 25 1\n{mask68}\n0 3 7 40 0 500\n")).unwrap();
    std::fs::write(
        &bap,
        format!("3.1 p 25 2\n{mask186}\n0 -1000\n{mask186}\n1 -2000\n"),
    )
    .unwrap();
    let (code, out, err) = run(&["dump", s(&fap), s(&bap), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f1 = &v["frames"][1];
    assert_eq!(f1["fap"]["3"], 500);
    assert_eq!(f1["bap"]["50"], -2000);
    assert_eq!(f1["viseme"]["select1"], 3);
    assert_eq!(f1["viseme"]["select2"], 7);
    assert_eq!(f1["viseme"]["blend"], 40);
    // Two face files are refused.
    let (code, _, err) = run(&["dump", s(&fap), s(&fap)]);
    assert_eq!(code, 2);
    assert!(err.contains("a second face track"), "{err}");
}

#[test]
fn convert_normalises_and_is_atomic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hi.bap");
    let (code, _, err) = run(&[
        "convert",
        s(&common::sample("greta_java_Salutation_1.bap")),
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(header, "3.1 Salutation_1 25 163");
    assert_eq!(text.lines().nth(1).unwrap().split(' ').count(), 186);
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    // The converted file reads back to the same animation.
    let a = fbaview::load::load_file(&common::sample("greta_java_Salutation_1.bap")).unwrap();
    let b = fbaview::load::load_file(&out).unwrap();
    assert_eq!(a.animation, b.animation);
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);

    // 69-entry FAP masks become 68.
    let out = dir.path().join("u.fap");
    let (code, _, err) = run(&[
        "convert",
        s(&common::sample("greta_java_UniqueId_214.fap")),
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().nth(1).unwrap().split(' ').count(), 68);
    assert_eq!(text.lines().nth(2).unwrap(), "0 0 0 63 0");

    // A face file cannot become a .bap; nothing is written.
    let out = dir.path().join("none.bap");
    let (code, _, err) = run(&[
        "convert",
        s(&common::sample("xface_test.fap")),
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no body track"), "{err}");
    assert!(!out.exists());
}

#[test]
fn convert_epf_normalises() {
    let dir = tempfile::tempdir().unwrap();
    let inp = dir.path().join("in.epf");
    std::fs::write(
        &inp,
        "# x\nfbm 1 // plane\nFFR 0\nISI 1\nFRR 25 0 0\nFQU 2\nFBM 1\nFFR 1\nISI 0\n",
    )
    .unwrap();
    let out = dir.path().join("out.epf");
    let (code, _, err) = run(&["convert", s(&inp), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("FBM 1\nFFR 0\nISI 1\nFRR 25 0 0\nFQU 2\nFBM 1\nFFR 1\nISI 0\n"),
        "{text}"
    );
    let (code, out, _) = run(&["info", s(&inp)]);
    assert_eq!(code, 0);
    assert!(out.contains("planes   2 (1 I, 1 P)"), "{out}");
}

#[test]
fn convert_to_fba_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let fba = dir.path().join("pair.fba");
    let fap = common::sample("xface_anger.fap");
    // A face and a body at different rates cannot share a stream.
    let (code, _, err) = run(&[
        "convert",
        s(&fap),
        s(&common::sample("hi.bap")),
        "-o",
        s(&fba),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("frame rates differ"), "{err}");
    assert!(!fba.exists());
    let (code, _, err) = run(&[
        "convert",
        s(&fap),
        "-o",
        s(&fba),
        "--fap-quant",
        "2",
        "--intra-period",
        "25",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = run(&["info", s(&fba), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["format"], "fba");
    assert_eq!(v["stream"]["planes"], 108);
    assert_eq!(v["stream"]["i_planes"], 5);
    assert_eq!(v["stream"]["fap_quant"][0], 2);
    assert_eq!(v["stream"]["coding_type"], "predictive");
    assert!(v["stream"]["bits_per_frame"].as_f64().unwrap() > 0.0);
    // Back to text: a .fap with the decoded values.
    let back = dir.path().join("back.fap");
    let (code, _, err) = run(&["convert", s(&fba), "-o", s(&back)]);
    assert_eq!(code, 0, "{err}");
    let a = fbaview::load::load_file(&fap).unwrap().animation;
    let b = fbaview::load::load_file(&back).unwrap().animation;
    assert_eq!(b.face.as_ref().unwrap().len(), 108);
    let f = (a.frame(50), b.frame(50));
    // FAP 48 head_pitch: QP 170 x fap_quant 2, within half a step.
    assert!((f.0.fap(48) - f.1.fap(48)).abs() <= 170.0);
    // Greta's eyeballs do not fit fap_quant 0.
    let (code, _, err) = run(&[
        "convert",
        s(&common::sample("greta_cpp_bari21_1.fap")),
        "-o",
        s(&fba),
        "--fap-quant",
        "0",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("yaw_l_eyeball") && err.contains("at frame"),
        "{err}"
    );
}

#[test]
fn convert_with_an_epf() {
    let dir = tempfile::tempdir().unwrap();
    let epf = dir.path().join("p.epf");
    let mut text =
        String::from("FBM 1\nFFR 0\nISI 1\nFRR 25 0 0\nFQU 1\nFMT 0 3 3 3 3 3 3 3 3 3\n");
    for f in 1..43 {
        text += &format!("FBM 1\nFFR {f}\nISI 0\n");
    }
    std::fs::write(&epf, text).unwrap();
    let fba = dir.path().join("t.fba");
    let (code, _, err) = run(&[
        "convert",
        s(&common::sample("xface_test.fap")),
        "--epf",
        s(&epf),
        "-o",
        s(&fba),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, _) = run(&["info", s(&fba)]);
    assert_eq!(code, 0);
    assert!(out.contains("43 planes (1 I)"), "{out}");
    let (code, _, err) = run(&[
        "convert",
        s(&common::sample("xface_test.fap")),
        "--epf",
        s(&epf),
        "-o",
        s(&dir.path().join("x.fap")),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--epf applies only to .fba output"), "{err}");
}

/// `sheet` writes the presets' contact sheet: 21 labelled tiles, seven a row.
#[test]
fn sheet_writes_the_presets_contact_sheet() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sheet.png");
    let (code, _, err) = run(&["sheet", "-o", s(&out), "--tile", "64"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("6 expressions, 14 visemes"), "{err}");
    let img = image::open(&out).unwrap().to_rgba8();
    // Seven columns of 64 px with 6 px gaps; three rows.
    assert_eq!(img.width(), 7 * (64 + 6) + 6);
    assert!(img.height() > 3 * 64);
    let (code, _, err) = run(&["sheet", "-o", s(&out), "--tile", "8"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--tile 8"), "{err}");
}
