//! Label-report snapshots for a handful of fixtures: parts, rounded confidences, missing
//! parts, skeleton, up axis, warnings and cleaning counts, in the report's YAML shape, plus
//! the paper method's trace on one fixture.
#![allow(clippy::unwrap_used)]

mod common;

use std::fmt::Write;

use kokkaku_engine::{LabelOptions, LabelOutcome, Method, label};
use kokkaku_model::Part;
use kokkaku_synth::{Artefacts, Motion, TakeSpec, generate};

fn report(o: &LabelOutcome) -> String {
    let l = &o.labeling;
    let mut s = format!("method: {}\nup: {}\nsensors:\n", l.method, l.up);
    for (x, c) in l.sensors.iter().zip(&o.cleaning) {
        let _ = writeln!(
            s,
            "  - {{index: {}, name: {}, part: {}, confidence: {:.1}, dropped: {}, flips: {}}}",
            x.index,
            x.name,
            x.part.map_or("~", Part::name),
            x.confidence,
            c.zero_records + c.frozen + c.nan + c.outliers_masked,
            c.flips_repaired
        );
    }
    let _ = writeln!(
        s,
        "missing: [{}]",
        l.missing
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    s.push_str("skeleton:\n");
    for (c, p) in &l.skeleton {
        let _ = writeln!(s, "  {c}: {p}");
    }
    s.push_str("warnings:\n");
    for w in &l.warnings {
        // Numbers in warnings move with the last digit of a fit; keep their words.
        let words: String = w
            .chars()
            .map(|c| if c.is_ascii_digit() { '#' } else { c })
            .collect();
        let _ = writeln!(s, "  - {words}");
    }
    s
}

fn spec(motion: Motion, seed: u64, f: impl FnOnce(&mut TakeSpec)) -> TakeSpec {
    let mut s = TakeSpec::new(motion, seed);
    s.frames = 240;
    s.shuffle = true;
    f(&mut s);
    s
}

#[test]
fn label_reports() {
    let cases = [
        ("kata_n15", spec(Motion::Kata, 41, |_| {})),
        (
            "walk_n13_missing",
            spec(Motion::WalkBackForth, 42, |s| {
                s.missing = vec![Part::LeftUpperArm, Part::RightShin];
            }),
        ),
        (
            "circle_n15_artefacts",
            spec(Motion::WalkCircle, 43, |s| {
                s.artefacts = Artefacts {
                    dropouts: 4,
                    frozen: 3,
                    flips: 2,
                    ..Artefacts::none()
                };
            }),
        ),
    ];
    for (name, s) in cases {
        let t = generate(&s);
        let o = label(&t.recording, &LabelOptions::default()).unwrap();
        insta::assert_snapshot!(name, report(&o));
    }
}

#[test]
fn paper_trace() {
    let t = generate(&spec(Motion::Kata, 44, |_| {}));
    let o = label(
        &t.recording,
        &LabelOptions {
            method: Method::Paper,
            trace: true,
            ..LabelOptions::default()
        },
    )
    .unwrap();
    let mut s = report(&o);
    for st in o.trace.unwrap() {
        let _ = writeln!(
            s,
            "{}: decided {}, edges {:?}",
            st.name,
            st.decided.len(),
            st.edges
        );
    }
    insta::assert_snapshot!("paper_trace_kata_n15", s);
}

#[test]
fn positions_only_takes_fall_back_and_say_so() {
    let t = generate(&spec(Motion::WalkCircle, 45, |_| {}));
    let rec = common::positions_only(&t.recording);
    let o = label(&rec, &LabelOptions::default()).unwrap();
    assert!(
        o.labeling
            .warnings
            .iter()
            .any(|w| w.starts_with("positions only"))
    );
    assert!(o.labeling.is_complete());
    let right = o
        .labeling
        .sensors
        .iter()
        .zip(&t.truth.parts)
        .filter(|(s, p)| s.part == Some(**p))
        .count();
    // The positional cues are weaker than the joint fits; this pins where they stand.
    insta::assert_snapshot!(
        "positions_only_walk_circle",
        format!("{right} of 15 right\n{}", report(&o))
    );
}

#[test]
fn too_few_sensors_is_an_error_and_too_many_a_partial_result() {
    let t = generate(&spec(Motion::Kata, 46, |_| {}));
    let mut few = t.recording.clone();
    few.sensors.truncate(5);
    assert!(label(&few, &LabelOptions::default()).is_err());
    let mut many = t.recording.clone();
    many.sensors.push(t.recording.sensors[0].clone());
    let o = label(&many, &LabelOptions::default()).unwrap();
    assert!(
        o.labeling
            .warnings
            .iter()
            .any(|w| w.contains("more than 15"))
    );
    assert!(
        o.labeling
            .warnings
            .iter()
            .any(|w| w.starts_with("undecided sensors"))
    );
}
