//! `convert --to bvh|csv|yaml` on one file and `render` (issue 6): the outputs exist, follow
//! their layouts, and are the same bytes from run to run.

use std::path::PathBuf;

use crate::support::{kokkaku, stderr};

const TAKE: &str = "fixtures/scenes/bva/kata_n15_shuffled_facing-away.bva";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kokkaku-it-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn convert_writes_bvh_csv_and_yaml_deterministically() {
    let dir = scratch("convert");
    for (to, head) in [
        ("bvh", "HIERARCHY\nROOT hips\n"),
        (
            "csv",
            "frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid\n",
        ),
        ("yaml", "source: "),
    ] {
        let mut outputs = Vec::new();
        for run in 0..2 {
            let out = dir.join(format!("{run}.{to}"));
            let o = kokkaku(&["convert", TAKE, "--to", to, "-o", out.to_str().unwrap()]);
            assert!(o.status.success(), "{to}: {}", stderr(&o));
            outputs.push(std::fs::read(&out).unwrap());
        }
        assert_eq!(
            outputs[0], outputs[1],
            "{to}: the same bytes from run to run"
        );
        let text = String::from_utf8(outputs[0].clone()).unwrap();
        assert!(
            text.starts_with(head),
            "{to}: {}",
            &text[..80.min(text.len())]
        );
        if to == "yaml" {
            assert!(text.contains("\njoints:\n- part: chest\n  parent: hips\n  rms_mm: "));
        }
    }
    let inches = dir.join("in.bvh");
    let o = kokkaku(&[
        "convert",
        TAKE,
        "--to",
        "bvh",
        "--bvh-units",
        "in",
        "-o",
        inches.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_draws_the_skeleton_and_every_step() {
    let dir = scratch("render");
    let svg = dir.join("take.svg");
    let steps = dir.join("steps");
    let o = kokkaku(&[
        "render",
        TAKE,
        "-o",
        svg.to_str().unwrap(),
        "--frame",
        "10",
        "--steps",
        steps.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg ")
            && text.contains("frame 10")
            && text.contains(">left_hand</text>")
    );
    let mut names: Vec<String> = std::fs::read_dir(&steps)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(
        !names.is_empty() && names[0].starts_with("01-"),
        "{names:?}"
    );
    let o = kokkaku(&[
        "render",
        TAKE,
        "-o",
        svg.to_str().unwrap(),
        "--frame",
        "99999",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a frame past the end is a usage error"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A take without a left upper arm and a right thigh.
const MISSING: &str =
    "fixtures/scenes/bva/walk-back-forth_n13_shuffled_no-left-upper-arm_no-right-thigh_z-up_cm.bva";

#[test]
fn bvh_missing_virtual_writes_a_joint_for_each_missing_segment() {
    let dir = scratch("virtual");
    let convert = |extra: &[&str], out: &PathBuf| {
        let mut args = vec!["convert", MISSING, "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = kokkaku(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        std::fs::read_to_string(out).unwrap()
    };
    let absent = convert(&["--to", "bvh"], &dir.join("absent.bvh"));
    let explicit = convert(
        &["--to", "bvh", "--bvh-missing", "absent"],
        &dir.join("explicit.bvh"),
    );
    assert_eq!(absent, explicit, "absent is the default");
    let virt = convert(
        &["--to", "bvh", "--bvh-missing", "virtual"],
        &dir.join("virtual.bvh"),
    );
    for name in ["left_upper_arm", "right_thigh"] {
        let joint = format!("JOINT {name}\n");
        assert!(!absent.contains(&joint), "{name} absent by default");
        assert!(virt.contains(&joint), "{name} a virtual joint");
    }
    // The virtual joint sits between the parent and the child.
    let at = |s: &str| virt.find(s).unwrap();
    assert!(at("JOINT left_upper_arm\n") < at("JOINT left_forearm\n"));
    assert_eq!(
        virt.matches("JOINT ").count(),
        absent.matches("JOINT ").count() + 2
    );
    // The report names each virtual joint under the joint spanning its segment.
    let yaml = convert(
        &["--to", "yaml", "--bvh-missing", "virtual"],
        &dir.join("virtual.yaml"),
    );
    let plain = convert(&["--to", "yaml"], &dir.join("absent.yaml"));
    assert!(!plain.contains("virtual_joint:"));
    assert_eq!(
        yaml.matches("  virtual_joint:\n    part: ").count(),
        2,
        "{yaml}"
    );
    assert!(yaml.contains("skeleton: virtual joint right_thigh for the missing segment"));
    let o = kokkaku(&[
        "convert",
        MISSING,
        "--bvh-missing",
        "sometimes",
        "-o",
        dir.join("bad.bvh").to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "an unknown choice is a usage error"
    );
    // A collection takes the option too.
    let out = dir.join("bulk");
    let o = kokkaku(&[
        "convert",
        MISSING,
        "--out-dir",
        out.to_str().unwrap(),
        "--bvh-missing",
        "virtual",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let name = std::path::Path::new(MISSING)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let bulk = std::fs::read_to_string(out.join(format!("{name}.bvh"))).unwrap();
    assert_eq!(bulk, virt, "bulk and single-file conversion agree");
    let summary = std::fs::read_to_string(out.join("kokkaku-summary.yaml")).unwrap();
    assert!(
        summary.contains("virtual joint left_upper_arm"),
        "{summary}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
