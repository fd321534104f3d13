//! The archivist's collection as real archives hold it: symbolic links (to a file, to a
//! folder, a loop, a dangling one), special files, folders that cannot be listed, unreadable
//! files. Every one is listed in the summary with what happened and why, and the rest of the
//! batch goes on.

use std::path::{Path, PathBuf};

use crate::support::{Scratch, convert_killed_when, kokkaku, root, stderr, summary, yaml_file};

/// A committed take small enough to convert quickly.
fn take() -> Vec<u8> {
    std::fs::read(root().join("fixtures/scenes/bva/kata_n15_shuffled_z-down_in.bva")).unwrap()
}

/// Runs `convert IN --out-dir OUT` (plus `extra`, `--to yaml` unless it says); returns the summary's entries by
/// input path relative to `base`, and the process output.
fn convert(
    base: &Path,
    input: &Path,
    out: &Path,
    extra: &[&str],
) -> (
    std::collections::BTreeMap<String, serde_yaml::Value>,
    std::process::Output,
) {
    let mut args = vec![
        "convert",
        input.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ];
    if !extra.contains(&"--to") {
        args.extend_from_slice(&["--to", "yaml"]);
    }
    args.extend_from_slice(extra);
    let o = kokkaku(&args);
    let text = std::fs::read_to_string(out.join("kokkaku-summary.yaml"))
        .unwrap_or_else(|e| panic!("no summary ({e}): {}", stderr(&o)));
    let y: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
    let prefix = format!("{}/", base.display());
    let entries = y["inputs"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|e| {
            let input = e["input"].as_str().unwrap();
            (
                input.strip_prefix(&prefix).unwrap_or(input).to_owned(),
                e.clone(),
            )
        })
        .collect();
    (entries, o)
}

fn field<'a>(e: &'a serde_yaml::Value, key: &str) -> &'a str {
    e[key].as_str().unwrap_or("")
}

#[cfg(unix)]
#[test]
fn symbolic_links_are_followed_listed_or_reported() {
    use std::os::unix::fs::symlink;
    let s = Scratch::new("links");
    let a = s.0.join("archive");
    std::fs::create_dir_all(a.join("takes/1998")).unwrap();
    std::fs::write(a.join("takes/1998/kata.bva"), take()).unwrap();
    std::fs::create_dir_all(s.0.join("elsewhere")).unwrap();
    std::fs::write(s.0.join("elsewhere/outside.bva"), take()).unwrap();
    symlink("takes/1998/kata.bva", a.join("a_link_to_a_take.bva")).unwrap();
    symlink("takes", a.join("by_year")).unwrap(); // a second way into the same folder
    symlink("../elsewhere", a.join("linked")).unwrap(); // a folder outside the archive
    symlink("..", a.join("takes/up")).unwrap(); // a loop
    symlink("nowhere.bva", a.join("dangling.bva")).unwrap();
    let fifo = a.join("pipe.bva");
    let have_fifo = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success());

    let (e, o) = convert(&a, &a, &s.0.join("out"), &["--jobs", "2"]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the dangling link fails: {}",
        stderr(&o)
    );
    let real = &e["takes/1998/kata.bva"];
    assert_eq!(field(real, "outcome"), "converted", "{e:?}");
    let real_out = field(real, "output");
    // The link to the take and the linked folder reach the same file: converted once, under
    // its own path, and listed with where it went.
    for twin in ["a_link_to_a_take.bva", "by_year/1998/kata.bva"] {
        assert_eq!(field(&e[twin], "outcome"), "skipped", "{twin}: {e:?}");
        assert_eq!(field(&e[twin], "output"), real_out, "{twin}");
        assert!(
            field(&e[twin], "reason").contains("takes/1998/kata.bva"),
            "{twin}"
        );
    }
    // A folder outside the archive, reached by a link: walked and mirrored under its name.
    assert_eq!(
        field(&e["linked/outside.bva"], "outcome"),
        "converted",
        "{e:?}"
    );
    assert!(s.0.join("out/linked/outside.yaml").is_file());
    // The loop is listed, not followed (no `takes/up/takes/...` entries).
    assert_eq!(field(&e["takes/up"], "outcome"), "skipped", "{e:?}");
    assert!(field(&e["takes/up"], "reason").contains("not followed"));
    assert!(
        e.keys().all(|k| !k.starts_with("takes/up/")),
        "{:?}",
        e.keys()
    );
    let dangling = &e["dangling.bva"];
    assert_eq!(field(dangling, "outcome"), "failed");
    assert!(
        field(dangling, "reason").contains("dangling.bva"),
        "{dangling:?}"
    );
    assert!(
        field(dangling, "reason").contains("nowhere.bva"),
        "{dangling:?}"
    );
    assert!(
        stderr(&o).contains("dangling.bva"),
        "failures said on stderr"
    );
    if have_fifo {
        // Never opened: reading a FIFO would block the run for ever.
        assert_eq!(field(&e["pipe.bva"], "outcome"), "unclaimed", "{e:?}");
        assert!(field(&e["pipe.bva"], "reason").contains("FIFO"));
    }
}

/// A folder that cannot be listed, built portably: nested so deep that its path is longer
/// than the system allows (`ENAMETOOLONG`, whoever runs the test). The tree is built bottom
/// up by renames, so that no call is given a long path.
fn too_deep(base: &Path) -> PathBuf {
    let name = "d".repeat(200);
    std::fs::create_dir_all(base.join(&name)).unwrap();
    std::fs::write(base.join(&name).join("deep.bva"), take()).unwrap();
    let mut depth = 1;
    while depth * (name.len() + 1) < 5000 {
        let tmp = base.join("x");
        std::fs::create_dir(&tmp).unwrap();
        std::fs::rename(base.join(&name), tmp.join(&name)).unwrap();
        std::fs::rename(&tmp, base.join(&name)).unwrap();
        depth += 1;
    }
    base.join(name)
}

#[test]
fn a_folder_that_cannot_be_listed_fails_alone() {
    let s = Scratch::new("unlisted");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("good.bva"), take()).unwrap();
    too_deep(&a);
    let (e, o) = convert(&a, &a, &s.0.join("out"), &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(field(&e["good.bva"], "outcome"), "converted", "{e:?}");
    let failed: Vec<_> = e
        .values()
        .filter(|v| field(v, "outcome") == "failed")
        .collect();
    assert_eq!(failed.len(), 1, "{e:?}");
    assert!(
        field(failed[0], "reason").contains("cannot list the folder"),
        "{:?}",
        failed[0]
    );
    // It may hold files a glob would take: listed whatever the glob.
    let (e, o) = convert(&a, &a, &s.0.join("out-glob"), &["--glob", "*.bva"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        e.values()
            .filter(|v| field(v, "outcome") == "failed")
            .count(),
        1,
        "{e:?}"
    );
}

#[cfg(unix)]
#[test]
fn an_unreadable_file_fails_alone_and_keeps_its_mode() {
    use std::os::unix::fs::PermissionsExt as _;
    let s = Scratch::new("unreadable");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("good.bva"), take()).unwrap();
    let locked = a.join("locked.bva");
    std::fs::write(&locked, take()).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).unwrap();
    // Whether the file can be read depends on who runs the test (root reads it anyway).
    let readable = std::fs::File::open(&locked).is_ok();
    let (e, o) = convert(&a, &a, &s.0.join("out"), &[]);
    assert_eq!(field(&e["good.bva"], "outcome"), "converted", "{e:?}");
    let entry = &e["locked.bva"];
    if readable {
        assert_eq!(field(entry, "outcome"), "converted", "{entry:?}");
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    } else {
        assert_eq!(field(entry, "outcome"), "failed", "{entry:?}");
        assert!(field(entry, "reason").contains("locked.bva"), "{entry:?}");
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    }
    let mode = std::fs::metadata(&locked).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0, "the input's permissions are untouched");
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o600)).unwrap();
}

#[test]
fn inputs_that_would_share_an_output_each_get_their_own() {
    let s = Scratch::new("shared-name");
    let scenes = root().join("fixtures/scenes/bva");
    for (dir, scene) in [
        ("d1", "kata_n15_shuffled_z-down_in.bva"),
        ("d2", "idle_n15_shuffled_facing-away.bva"),
    ] {
        std::fs::create_dir_all(s.0.join(dir)).unwrap();
        std::fs::copy(scenes.join(scene), s.0.join(dir).join("take.bva")).unwrap();
    }
    let out = s.0.join("out");
    for jobs in ["1", "2"] {
        let o = kokkaku(&[
            "convert",
            s.0.join("d1").to_str().unwrap(),
            s.0.join("d2").to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
            "--to",
            "yaml",
            "--force",
            "--jobs",
            jobs,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let y: serde_yaml::Value = serde_yaml::from_str(
            &std::fs::read_to_string(out.join("kokkaku-summary.yaml")).unwrap(),
        )
        .unwrap();
        let entries = y["inputs"].as_sequence().unwrap();
        assert_eq!(entries.len(), 2);
        let outputs: Vec<&str> = entries.iter().map(|e| field(e, "output")).collect();
        assert_ne!(outputs[0], outputs[1], "two inputs, two outputs");
        // Each output is its own input's report.
        for e in entries {
            let report = yaml_file(field(e, "output"));
            assert_eq!(field(&report, "source"), field(e, "input"));
        }
    }
}

#[test]
fn an_output_never_replaces_an_input() {
    let s = Scratch::new("in-place");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    let table = a.join("a.csv");
    std::fs::copy(
        root().join("fixtures/scenes/table/kata_n15_shuffled_z-down_in.csv"),
        &table,
    )
    .unwrap();
    let before = std::fs::read(&table).unwrap();
    // The file's own folder as the output folder, to its own kind: the output is the input.
    for force in [false, true] {
        let mut args = vec![
            "convert",
            table.to_str().unwrap(),
            "--out-dir",
            a.to_str().unwrap(),
            "--to",
            "csv",
        ];
        if force {
            args.push("--force");
        }
        let o = kokkaku(&args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert_eq!(
            std::fs::read(&table).unwrap(),
            before,
            "the input is untouched"
        );
        let y = summary(&a);
        let e = &y["inputs"][0];
        assert_eq!(field(e, "outcome"), "failed", "{e:?}");
        assert!(
            field(e, "reason").contains("would replace the input"),
            "{e:?}"
        );
    }
    // The input folder as the output folder: a command-line error, nothing written.
    let o = kokkaku(&[
        "convert",
        a.to_str().unwrap(),
        "--out-dir",
        a.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the input folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&table).unwrap(), before);
}

/// The summary's entries with their details but not their outcome and reason (which say
/// converted or skipped), and output paths as given.
fn details(out: &Path) -> Vec<String> {
    let y = summary(out);
    y["inputs"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|e| {
            let mut e = e.clone();
            let m = e.as_mapping_mut().unwrap();
            m.remove("outcome");
            m.remove("reason");
            serde_yaml::to_string(&e).unwrap()
        })
        .collect()
}

#[test]
fn a_rerun_summary_keeps_what_earlier_runs_found() {
    let s = Scratch::new("rerun-details");
    let a = s.0.join("archive");
    let scenes = root().join("fixtures/scenes");
    let mut n = 0;
    for (i, scene) in crate::support::scenes().iter().enumerate() {
        let target = a.join(format!("d{}", i % 3)).join(format!("{i}_{}", {
            Path::new(scene).file_name().unwrap().to_string_lossy()
        }));
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(root().join(scene), &target).unwrap();
        n += 1;
    }
    assert!(scenes.is_dir() && n >= 8);
    let reference = s.0.join("reference");
    let o = kokkaku(&[
        "convert",
        a.to_str().unwrap(),
        "--out-dir",
        reference.to_str().unwrap(),
        "--to",
        "yaml",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let want = details(&reference);
    assert!(
        want.iter().any(|e| e.contains("review: true")),
        "the collection has takes to review"
    );

    // A rerun over a complete set: every entry skipped, every detail kept.
    let o = kokkaku(&[
        "convert",
        a.to_str().unwrap(),
        "--out-dir",
        reference.to_str().unwrap(),
        "--to",
        "yaml",
        "--review",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(details(&reference), want);
    assert!(stderr(&o).contains("review: "), "--review still lists them");
    assert!(!reference.join(".kokkaku-journal.yaml").exists());

    // A run killed after its first output, then resumed: the same details.
    let out = s.0.join("out");
    convert_killed_when(&a, &out, first_output_landed);
    let o = kokkaku(&[
        "convert",
        a.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
        "--to",
        "yaml",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let strip = |v: Vec<String>, dir: &Path| -> Vec<String> {
        v.into_iter()
            .map(|e| e.replace(dir.to_str().unwrap(), "OUT"))
            .collect()
    };
    assert_eq!(strip(details(&out), &out), strip(want, &reference));
}

/// Whether a report has landed in a folder of `out` (not a temporary, not the journal).
fn first_output_landed(out: &Path) -> bool {
    let Ok(dirs) = std::fs::read_dir(out) else {
        return false;
    };
    dirs.filter_map(Result::ok)
        .filter(|d| d.path().is_dir())
        .filter_map(|d| std::fs::read_dir(d.path()).ok())
        .flatten()
        .filter_map(Result::ok)
        .any(|f| {
            let name = f.file_name().to_string_lossy().into_owned();
            name.ends_with(".yaml") && !name.starts_with('.')
        })
}

/// File names that are not UTF-8 (Linux allows any bytes but `/` and NUL): each is named in
/// the summary by its own bytes, so two that differ only there stay two names.
#[cfg(target_os = "linux")]
#[test]
fn names_that_are_not_utf8_are_named_by_their_bytes() {
    use std::os::unix::ffi::OsStrExt as _;
    let s = Scratch::new("bytes");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    for name in [
        &b"caf\xe9.bva"[..],
        &b"caf\xe8.bva"[..],
        "café 骨格.bva".as_bytes(),
    ] {
        std::fs::write(a.join(std::ffi::OsStr::from_bytes(name)), take()).unwrap();
    }
    std::fs::write(
        a.join(std::ffi::OsStr::from_bytes(b"bad\xff.bva")),
        b"no take",
    )
    .unwrap();
    let (e, o) = convert(&a, &a, &s.0.join("out"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for name in ["caf\\xE9.bva", "caf\\xE8.bva", "café 骨格.bva"] {
        assert_eq!(field(&e[name], "outcome"), "converted", "{name}: {e:?}");
    }
    assert!(field(&e["caf\\xE9.bva"], "output").ends_with("caf\\xE9.yaml"));
    assert!(
        s.0.join("out")
            .join(std::ffi::OsStr::from_bytes(b"caf\xe9.yaml"))
            .is_file()
    );
    let bad = &e["bad\\xFF.bva"];
    assert_eq!(field(bad, "outcome"), "unclaimed", "{bad:?}");
    assert!(field(bad, "reason").contains("bad\\xFF.bva"), "{bad:?}");
}

/// A run's temporaries are its own until it renames them: a second run into the same output
/// folder removes only those whose process is gone.
#[cfg(target_os = "linux")]
#[test]
fn a_run_leaves_the_temporaries_of_a_live_run_alone() {
    let s = Scratch::new("live-tmp");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("good.bva"), take()).unwrap();
    let out = s.0.join("out");
    std::fs::create_dir_all(out.join("sub")).unwrap();
    // This test's process stands for a run still going; an exited child for one killed.
    let live = out.join(format!("sub/.t.yaml.kokkaku-tmp-{}", std::process::id()));
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead_pid = child.id();
    child.wait().unwrap();
    let dead = out.join(format!("sub/.u.yaml.kokkaku-tmp-{dead_pid}"));
    std::fs::write(&live, b"half").unwrap();
    std::fs::write(&dead, b"half").unwrap();
    let (e, o) = convert(&a, &a, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(field(&e["good.bva"], "outcome"), "converted");
    assert!(live.exists(), "a live run's temporary is left alone");
    assert!(!dead.exists(), "a dead run's temporary is removed");
}

#[test]
fn an_empty_file_is_said_to_be_empty() {
    let s = Scratch::new("empty");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("never_finished.fob"), b"").unwrap();
    std::fs::write(a.join("good.bva"), take()).unwrap();
    let (e, o) = convert(&a, &a, &s.0.join("out"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let empty = &e["never_finished.fob"];
    assert_eq!(field(empty, "outcome"), "unclaimed", "{empty:?}");
    assert!(
        field(empty, "reason").ends_with("never_finished.fob: the file is empty (0 bytes)"),
        "{empty:?}"
    );
    assert_eq!(field(&e["good.bva"], "outcome"), "converted");
}

#[test]
fn an_earlier_runs_output_folder_is_not_read_as_takes() {
    let s = Scratch::new("earlier-out");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("kata.bva"), take()).unwrap();
    // A first run into a folder inside the archive, then one into a folder elsewhere.
    let (_, o) = convert(&a, &a, &a.join("converted"), &["--to", "csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (e, o) = convert(&a, &a, &s.0.join("elsewhere"), &["--to", "csv"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "its own outputs are no failure: {}",
        stderr(&o)
    );
    assert_eq!(e.len(), 2, "{e:?}");
    assert_eq!(field(&e["kata.bva"], "outcome"), "converted");
    let earlier = &e["converted"];
    assert_eq!(field(earlier, "outcome"), "skipped", "{earlier:?}");
    assert!(
        field(earlier, "reason").contains("output folder"),
        "{earlier:?}"
    );
    // Given as an input itself, the folder is walked: the user asked for it.
    let (e, _) = convert(
        &a,
        &a.join("converted"),
        &s.0.join("again"),
        &["--to", "yaml"],
    );
    assert!(e.len() >= 2, "{e:?}");
}

/// One run at a time into an output folder: a live run's lock refuses a second (status 2,
/// nothing converted, its lock left alone); a dead run's lock is taken over.
#[cfg(target_os = "linux")]
#[test]
fn a_second_run_into_a_busy_output_folder_is_refused() {
    let s = Scratch::new("lock");
    let a = s.0.join("archive");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("good.bva"), take()).unwrap();
    let out = s.0.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let lock = out.join(".kokkaku-lock");
    // This test's process stands for a run still going.
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    let o = kokkaku(&[
        "convert",
        a.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another kokkaku run"), "{}", stderr(&o));
    assert!(lock.exists(), "the live run's lock is left alone");
    assert!(
        !out.join("kokkaku-summary.yaml").exists(),
        "nothing written"
    );
    // An exited child stands for a run killed mid-way.
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead_pid = child.id();
    child.wait().unwrap();
    std::fs::write(&lock, format!("{dead_pid}\n")).unwrap();
    let (e, o) = convert(&a, &a, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(field(&e["good.bva"], "outcome"), "converted");
    assert!(!lock.exists(), "the lock is gone when the run ends");
}

#[test]
fn an_output_that_cannot_be_written_names_its_input_and_the_rest_go_on() {
    let s = Scratch::new("blocked");
    let a = s.0.join("archive");
    std::fs::create_dir_all(a.join("day2")).unwrap();
    std::fs::write(a.join("day1.bva"), take()).unwrap();
    std::fs::write(a.join("day2/kata.bva"), take()).unwrap();
    let out = s.0.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // A file where the output's folder must go: no output can be written under it.
    std::fs::write(out.join("day2"), b"in the way").unwrap();
    let (e, o) = convert(&a, &a, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(field(&e["day1.bva"], "outcome"), "converted", "{e:?}");
    let blocked = &e["day2/kata.bva"];
    assert_eq!(field(blocked, "outcome"), "failed", "{blocked:?}");
    let reason = field(blocked, "reason");
    assert!(
        reason.contains("day2/kata.bva") && reason.contains("day2/kata.yaml"),
        "the input and the output named: {reason}"
    );
    assert!(
        stderr(&o).contains(&format!("failed: {reason}")),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(out.join("day2")).unwrap(), b"in the way");
}

/// Shared names are numbered in walk order, so an input added before the others moves the
/// numbers: an existing output written for another input is replaced, never taken as this
/// input's.
#[test]
fn an_output_written_for_another_input_is_not_skipped_as_its_own() {
    let s = Scratch::new("moved-numbers");
    let scenes = root().join("fixtures/scenes/bva");
    for (dir, scene) in [
        ("d0", "arms-behind_n15_shuffled.bva"),
        ("d1", "kata_n15_shuffled_z-down_in.bva"),
        ("d2", "idle_n15_shuffled_facing-away.bva"),
    ] {
        std::fs::create_dir_all(s.0.join(dir)).unwrap();
        std::fs::copy(scenes.join(scene), s.0.join(dir).join("take.bva")).unwrap();
    }
    let out = s.0.join("out");
    let run = |dirs: &[&str]| {
        let mut args = vec!["convert".to_owned()];
        args.extend(dirs.iter().map(|d| s.0.join(d).display().to_string()));
        args.extend(["--out-dir", out.to_str().unwrap(), "--to", "yaml"].map(String::from));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = kokkaku(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    };
    run(&["d1", "d2"]);
    run(&["d0", "d1", "d2"]);
    let y = summary(&out);
    for e in y["inputs"].as_sequence().unwrap() {
        let report = yaml_file(field(e, "output"));
        assert_eq!(
            field(&report, "source"),
            field(e, "input"),
            "each output is its own input's: {e:?}"
        );
    }
}
