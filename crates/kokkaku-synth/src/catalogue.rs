//! The fixture catalogue: which takes `cargo xtask fixtures` writes, each named after what it
//! tests, in which frame and unit, and through which dialects.
//!
//! A fixture name is built from its spec, so it cannot drift from what the take contains:
//! `<motion>_n<sensors>[_shuffled][_anonymous][_no-<part>…][_facing-away][_<artefact>…]`
//! `[_<rate>hz][_<axes>][_<unit>]`. Motions are [`Motion::slug`]s or `cmu-<clip>` for real
//! motion; `<axes>` is `z-down` (the trackers' native x forward, y right, z down), `z-up` or
//! `y-up`; `<unit>` is `in`, `cm` or `m`. A fixture without axes or unit is written in the
//! dialect's own convention. The rate appears when it is outside 30–120 Hz.

use std::path::Path;

use kokkaku_model::{AxisConvention, LengthUnit, Part};

use crate::artefacts::Artefacts;
use crate::cmu::{self, CmuSpec};
use crate::motion::Motion;
use crate::take::{Take, TakeSpec, generate};

/// Where a fixture's motion comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum FixtureKind {
    /// The synthetic performer.
    Synthetic(TakeSpec),
    /// Virtual sensors on a CMU clip from `fixtures/sources/cmu/`.
    Cmu(CmuSpec),
}

/// One committed (or `--full`) fixture.
#[derive(Clone, Debug, PartialEq)]
pub struct FixtureSpec {
    /// File stem, named after what the fixture tests.
    pub stem: String,
    /// What to generate.
    pub kind: FixtureKind,
    /// Unit to write in; `None` for the dialect's own.
    pub unit: Option<LengthUnit>,
    /// Axes to write in; `None` for the dialect's own.
    pub axes: Option<AxisConvention>,
    /// `true` to write it through every dialect with a writer; `false` for the first dialect
    /// only (`bva`), to keep the repository small.
    pub everywhere: bool,
}

/// The dialect every fixture is written in; the others get only the `everywhere` ones.
pub const PRIMARY_DIALECT: &str = "bva";

fn kebab(part: Part) -> String {
    part.name().replace('_', "-")
}

/// The name token of an axis convention (`z-down`, `z-up`, `y-up`).
pub fn axes_token(axes: AxisConvention) -> String {
    if axes == AxisConvention::TRACKER_Z_DOWN {
        "z-down".into()
    } else if axes == AxisConvention::Z_UP {
        "z-up".into()
    } else if axes == AxisConvention::Y_UP {
        "y-up".into()
    } else {
        let s: String = axes.images.iter().map(ToString::to_string).collect();
        s.replace('+', "p").replace('-', "m")
    }
}

#[allow(clippy::too_many_arguments)]
fn stem_of(
    motion: &str,
    n: usize,
    shuffle: bool,
    anonymous: bool,
    missing: &[Part],
    heading_deg: Option<f64>,
    artefacts: &Artefacts,
    rate_hz: f64,
    unit: Option<LengthUnit>,
    axes: Option<AxisConvention>,
) -> String {
    let mut parts = vec![motion.to_owned(), format!("n{n}")];
    if shuffle {
        parts.push("shuffled".into());
    }
    if anonymous {
        parts.push("anonymous".into());
    }
    let mut missing = missing.to_vec();
    missing.sort();
    parts.extend(missing.iter().map(|p| format!("no-{}", kebab(*p))));
    if heading_deg.is_some_and(|h| h.rem_euclid(360.0).abs() < 1e-9) {
        parts.push("facing-away".into());
    }
    parts.extend(artefacts.name_parts());
    if !(30.0..=120.0).contains(&rate_hz) {
        parts.push(format!("{rate_hz}hz"));
    }
    if let Some(a) = axes {
        parts.push(axes_token(a));
    }
    if let Some(u) = unit {
        parts.push(u.short_name());
    }
    parts.join("_")
}

/// The name of a fixture of this kind written in this unit and these axes.
fn name(kind: &FixtureKind, unit: Option<LengthUnit>, axes: Option<AxisConvention>) -> String {
    match kind {
        FixtureKind::Synthetic(spec) => stem_of(
            spec.motion.slug(),
            spec.present().len(),
            spec.shuffle,
            spec.anonymous,
            &spec.missing,
            Some(spec.heading_deg),
            &spec.artefacts,
            spec.rate_hz,
            unit,
            axes,
        ),
        FixtureKind::Cmu(spec) => stem_of(
            &format!("cmu-{}", spec.clip.replace('_', "-")),
            15 - spec.missing.len(),
            spec.shuffle,
            spec.anonymous,
            &spec.missing,
            None,
            &spec.artefacts,
            spec.rate_hz(),
            unit,
            axes,
        ),
    }
}

impl FixtureSpec {
    /// A synthetic fixture, named from its spec.
    pub fn synthetic(
        spec: TakeSpec,
        unit: Option<LengthUnit>,
        axes: Option<AxisConvention>,
        everywhere: bool,
    ) -> Self {
        let kind = FixtureKind::Synthetic(spec);
        FixtureSpec {
            stem: name(&kind, unit, axes),
            kind,
            unit,
            axes,
            everywhere,
        }
    }

    /// A CMU fixture, named from its spec (`cmu-131-01_n15_shuffled`).
    pub fn cmu(spec: CmuSpec, unit: Option<LengthUnit>, axes: Option<AxisConvention>) -> Self {
        let kind = FixtureKind::Cmu(spec);
        FixtureSpec {
            stem: name(&kind, unit, axes),
            kind,
            unit,
            axes,
            everywhere: false,
        }
    }

    /// The same fixture written in the dialect's own unit and axes, renamed to match: for a
    /// dialect whose writer cannot express the fixture's frame (a device protocol that only
    /// knows inches, say).
    #[must_use]
    pub fn in_dialect_convention(&self) -> FixtureSpec {
        FixtureSpec {
            stem: name(&self.kind, None, None),
            unit: None,
            axes: None,
            ..self.clone()
        }
    }
}

/// Generates a fixture's take; CMU clips are read from `sources/cmu/<clip>.bvh`.
pub fn generate_fixture(spec: &FixtureSpec, sources: &Path) -> Result<Take, String> {
    match &spec.kind {
        FixtureKind::Synthetic(t) => Ok(generate(t)),
        FixtureKind::Cmu(c) => {
            let path = sources.join("cmu").join(format!("{}.bvh", c.clip));
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            cmu::generate(&text, c).map_err(|e| format!("{}: {e}", path.display()))
        }
    }
}

struct Variant {
    motion: Motion,
    seed: u64,
    height: f64,
    rate: f64,
    frames: usize,
}

fn take(v: &Variant) -> TakeSpec {
    TakeSpec {
        height_m: v.height,
        rate_hz: v.rate,
        frames: v.frames,
        ..TakeSpec::new(v.motion, v.seed)
    }
}

const fn var(motion: Motion, seed: u64, height: f64, rate: f64, frames: usize) -> Variant {
    Variant {
        motion,
        seed,
        height,
        rate,
        frames,
    }
}

/// The committed fixture set: every motion, every variant at least once.
#[allow(clippy::too_many_lines)]
pub fn catalogue() -> Vec<FixtureSpec> {
    use LengthUnit::{Centimetres, Inches, Metres};
    use Part::{
        LeftForearm, LeftShin, LeftThigh, LeftUpperArm, RightForearm, RightShin, RightThigh,
        RightUpperArm,
    };
    let z_down = Some(AxisConvention::TRACKER_Z_DOWN);
    let mut v = Vec::new();

    // The paper's three data-set shapes, shuffled: also written in every dialect.
    let mut s = take(&var(Motion::BonOdori, 101, 1.58, 30.0, 150));
    s.shuffle = true;
    s.missing = vec![LeftForearm, RightUpperArm, LeftThigh, RightShin];
    v.push(FixtureSpec::synthetic(s, None, None, true));

    let mut s = take(&var(Motion::Kata, 102, 1.78, 30.0, 150));
    s.shuffle = true;
    v.push(FixtureSpec::synthetic(s, Some(Inches), z_down, true));

    let mut s = take(&var(Motion::WalkBackForth, 103, 1.66, 30.0, 150));
    s.shuffle = true;
    s.missing = vec![LeftUpperArm, RightThigh];
    v.push(FixtureSpec::synthetic(
        s,
        Some(Centimetres),
        Some(AxisConvention::Z_UP),
        true,
    ));

    // Names, frames and units.
    let mut s = take(&var(Motion::WalkCircle, 104, 1.85, 50.0, 160));
    s.shuffle = true;
    s.anonymous = true;
    v.push(FixtureSpec::synthetic(
        s,
        Some(Metres),
        Some(AxisConvention::Y_UP),
        false,
    ));

    let s = take(&var(Motion::TurnInPlace, 105, 1.72, 60.0, 180));
    v.push(FixtureSpec::synthetic(s, Some(Centimetres), z_down, false));

    let mut s = take(&var(Motion::Idle, 106, 1.62, 30.0, 200));
    s.artefacts = Artefacts {
        noise_mm: 2.0,
        angle_noise_deg: 0.5,
        ..Artefacts::none()
    };
    v.push(FixtureSpec::synthetic(s, None, None, false));

    let s = take(&var(Motion::LieDown, 107, 1.49, 30.0, 200));
    v.push(FixtureSpec::synthetic(
        s,
        Some(Inches),
        Some(AxisConvention::Z_UP),
        false,
    ));

    let mut s = take(&var(Motion::ArmsBehind, 108, 1.90, 40.0, 160));
    s.shuffle = true;
    v.push(FixtureSpec::synthetic(s, None, None, false));

    let mut s = take(&var(Motion::Idle, 109, 1.75, 30.0, 150));
    s.shuffle = true;
    s.heading_deg = 0.0;
    v.push(FixtureSpec::synthetic(s, None, None, false));

    let mut s = take(&var(Motion::Kata, 110, 1.70, 40.0, 180));
    s.shuffle = true;
    s.heading_deg = 0.0;
    v.push(FixtureSpec::synthetic(s, None, None, false));

    // Tracker artefacts.
    let mut s = take(&var(Motion::WalkBackForth, 111, 1.80, 40.0, 160));
    s.shuffle = true;
    s.artefacts = Artefacts {
        dropouts: 6,
        frozen: 4,
        ..Artefacts::none()
    };
    v.push(FixtureSpec::synthetic(s, None, None, false));

    let mut s = take(&var(Motion::WalkCircle, 112, 1.55, 40.0, 160));
    s.shuffle = true;
    s.artefacts = Artefacts {
        flips: 3,
        ..Artefacts::none()
    };
    v.push(FixtureSpec::synthetic(s, None, z_down, false));

    let mut s = take(&var(Motion::Kata, 113, 1.68, 40.0, 180));
    s.shuffle = true;
    s.artefacts = Artefacts {
        drift: 0.02,
        ..Artefacts::none()
    };
    v.push(FixtureSpec::synthetic(s, None, None, false));

    let mut s = take(&var(Motion::BonOdori, 114, 1.60, 40.0, 180));
    s.shuffle = true;
    s.missing = vec![LeftUpperArm, RightForearm, LeftThigh, RightShin];
    s.artefacts = Artefacts {
        noise_mm: 3.0,
        angle_noise_deg: 1.0,
        dropouts: 4,
        frozen: 2,
        flips: 2,
        drift: 0.01,
    };
    v.push(FixtureSpec::synthetic(s, None, None, false));

    // A 240 Hz device, 13 sensors. (Idle with a missing limb segment is left out: with so
    // little motion, upper arm and forearm are hardly separable, see the crate's README.)
    let mut s = take(&var(Motion::WalkCircle, 115, 1.45, 240.0, 240));
    s.shuffle = true;
    s.missing = vec![RightForearm, LeftThigh];
    v.push(FixtureSpec::synthetic(s, None, None, false));

    // Real motion: virtual sensors on CMU clips.
    v.push(FixtureSpec::cmu(
        CmuSpec {
            shuffle: true,
            ..CmuSpec::new("131_01", 201)
        },
        None,
        None,
    ));
    v.push(FixtureSpec::cmu(
        CmuSpec {
            shuffle: true,
            missing: vec![LeftForearm, RightForearm, LeftShin, RightThigh],
            ..CmuSpec::new("131_02", 202)
        },
        None,
        None,
    ));
    v.push(FixtureSpec::cmu(
        CmuSpec {
            shuffle: true,
            anonymous: true,
            missing: vec![LeftUpperArm, RightShin],
            ..CmuSpec::new("131_03", 203)
        },
        Some(Inches),
        z_down,
    ));
    v
}

/// Long takes for benchmarks (`cargo xtask fixtures --full`, written to `scratch/full/`):
/// the paper's three data-set sizes (15 sensors × 4,576 frames, 13 × 2,702, 11 × 2,980),
/// every motion at 5,000 frames with artefacts, and the CMU clips at full length. Names end in
/// the frame count (`kata_n15_shuffled_4576f`; `…_allf` for whole clips).
pub fn full_catalogue() -> Vec<FixtureSpec> {
    use Part::{LeftForearm, LeftShin, LeftUpperArm, RightForearm, RightThigh};
    let mut v = Vec::new();
    let mut s = take(&var(Motion::Kata, 901, 1.72, 60.0, 4576));
    s.shuffle = true;
    v.push(FixtureSpec::synthetic(s, None, None, true));
    let mut s = take(&var(Motion::BonOdori, 902, 1.60, 60.0, 2702));
    s.shuffle = true;
    s.missing = vec![LeftUpperArm, RightThigh];
    v.push(FixtureSpec::synthetic(s, None, None, true));
    let mut s = take(&var(Motion::WalkBackForth, 903, 1.81, 60.0, 2980));
    s.shuffle = true;
    s.missing = vec![LeftForearm, RightForearm, RightThigh, LeftShin];
    v.push(FixtureSpec::synthetic(s, None, None, true));
    for (i, m) in Motion::ALL.into_iter().enumerate() {
        let mut s = take(&var(m, 910 + i as u64, 1.45 + 0.05 * i as f64, 100.0, 5000));
        s.shuffle = true;
        s.artefacts = Artefacts {
            noise_mm: 1.5,
            angle_noise_deg: 0.3,
            dropouts: 20,
            frozen: 10,
            flips: 5,
            drift: 0.0,
        };
        v.push(FixtureSpec::synthetic(s, None, None, false));
    }
    for (i, clip) in ["131_01", "131_02", "131_03"].into_iter().enumerate() {
        let mut c = CmuSpec::new(clip, 920 + i as u64);
        c.shuffle = true;
        c.start = 0;
        c.step = 1;
        c.frames = usize::MAX;
        v.push(FixtureSpec::cmu(c, None, None));
    }
    // The frame count ends each name, so a benchmark can pick the paper's sizes.
    for f in &mut v {
        let frames = match &f.kind {
            FixtureKind::Synthetic(s) => s.frames.to_string(),
            FixtureKind::Cmu(_) => "all".to_owned(),
        };
        f.stem = format!("{}_{frames}f", f.stem);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_say_what_they_test() {
        let c = catalogue();
        let mut stems: Vec<&str> = c.iter().map(|f| f.stem.as_str()).collect();
        assert!(
            stems.contains(
                &"bon-odori_n11_shuffled_no-right-upper-arm_no-left-forearm_no-left-thigh_no-right-shin"
            ),
            "{stems:#?}"
        );
        assert!(stems.contains(&"kata_n15_shuffled_z-down_in"));
        stems.sort_unstable();
        let n = stems.len();
        stems.dedup();
        assert_eq!(stems.len(), n, "duplicate stems");
    }

    #[test]
    fn every_variant_is_covered() {
        let c = catalogue();
        let has = |f: &dyn Fn(&str) -> bool| c.iter().any(|x| f(&x.stem));
        for m in Motion::ALL {
            assert!(has(&|s: &str| s.starts_with(m.slug())), "{}", m.slug());
        }
        for token in [
            "_n15",
            "_n13",
            "_n11",
            "shuffled",
            "anonymous",
            "z-down",
            "z-up",
            "y-up",
            "_in",
            "_cm",
            "_m",
            "noise-",
            "angle-noise",
            "zero-records",
            "frozen",
            "flips",
            "drift",
            "facing-away",
            "240hz",
            "cmu-",
        ] {
            assert!(
                has(&|s: &str| s.contains(token)),
                "no fixture tests {token}"
            );
        }
        let everywhere: Vec<_> = c.iter().filter(|f| f.everywhere).collect();
        assert!(everywhere.iter().any(|f| f.stem.contains("shuffled")));
        assert!(everywhere.iter().any(|f| f.stem.contains("_no-")));
    }

    #[test]
    fn catalogue_respects_the_preconditions_and_heights() {
        for f in catalogue().into_iter().chain(full_catalogue()) {
            if let FixtureKind::Synthetic(s) = &f.kind {
                assert!((1.45..=1.90).contains(&s.height_m), "{}", f.stem);
                assert!(s.missing.iter().all(|p| p.may_be_missing()), "{}", f.stem);
                // Never both segments of one limb.
                for p in &s.missing {
                    let (limb, place) = p.limb().unwrap();
                    let other = Part::limb_part(p.side().unwrap(), limb, 1 - place).unwrap();
                    assert!(!s.missing.contains(&other), "{}", f.stem);
                }
                let n = s.present().len();
                assert!((11..=15).contains(&n), "{}", f.stem);
                assert!(s.frames <= 5000);
            }
        }
    }
}
