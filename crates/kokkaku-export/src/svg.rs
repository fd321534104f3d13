//! SVG pictures of a labelled take, written by hand as text with fixed-decimal numbers, so
//! that the same take always gives the same bytes (snapshot-tested).
//!
//! - [`render_skeleton`]: front and top views at one frame: bones between the estimated joint
//!   centres (and to the end sites), joint centres as small rings, sensors as dots named by
//!   part (performer's left in blue, right in red, trunk in green).
//! - [`render_step`]: the labelling graph after one step, as the paper's figures draw it:
//!   every sensor a node at its place in the front view, the surviving edges, decided nodes
//!   named, the nodes this step decided highlighted.
//!
//! Views are the performer's own: "front" looks at the performer's front (their left on the
//! picture's right), "top" looks down with their front towards the bottom of the picture.
//! The facing comes from the hip joints (or the shoulders) at that frame.

use std::fmt::Write as _;

use glam::DVec3;
use kokkaku_model::{Labeling, Part, Recording, Side, SignedAxis, Skeleton};

use crate::motion::{Poses, fmt_num};

/// The labelling graph after one step (the CLI fills it from the engine's trace).
#[derive(Clone, Debug, PartialEq)]
pub struct GraphStep {
    /// The step's name.
    pub name: String,
    /// Sensors decided so far (sensor index, part).
    pub decided: Vec<(usize, Part)>,
    /// Surviving edges (sensor index pairs).
    pub edges: Vec<(usize, usize)>,
    /// What the step did, in a line.
    pub note: String,
}

const PANEL: f64 = 460.0;
const MARGIN: f64 = 40.0;
const HEAD: f64 = 56.0;

/// The first upright frame: the head at least 60 % of its largest height above the feet
/// (frame 0 without a labelled head and feet).
pub fn upright_frame(recording: &Recording, labeling: &Labeling, up: SignedAxis) -> usize {
    let (Some(h), Some(l), Some(r)) = (
        labeling.sensor_of(Part::Head),
        labeling.sensor_of(Part::LeftFoot),
        labeling.sensor_of(Part::RightFoot),
    ) else {
        return 0;
    };
    let poses = Poses::new(recording, up);
    let rise: Vec<f64> = (0..poses.frames)
        .map(|t| poses.at(h, t).1.y - 0.5 * (poses.at(l, t).1.y + poses.at(r, t).1.y))
        .collect();
    let best = rise.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    rise.iter().position(|x| *x >= 0.6 * best).unwrap_or(0)
}

/// The performer's left and forward (horizontal unit vectors) at a frame.
fn facing(points: &[(Part, DVec3)]) -> (DVec3, DVec3) {
    let at = |p: Part| points.iter().find(|(q, _)| *q == p).map(|x| x.1);
    let pairs = [
        (Part::LeftThigh, Part::RightThigh),
        (Part::LeftUpperArm, Part::RightUpperArm),
        (Part::LeftShin, Part::RightShin),
        (Part::LeftForearm, Part::RightForearm),
        (Part::LeftHand, Part::RightHand),
    ];
    for (a, b) in pairs {
        if let (Some(x), Some(y)) = (at(a), at(b)) {
            let mut left = x - y;
            left.y = 0.0;
            if left.length() > 1e-6 {
                let left = left.normalize();
                // left = up × forward, so forward = left × up.
                return (left, left.cross(DVec3::Y));
            }
        }
    }
    (DVec3::X, DVec3::Z)
}

/// A 2-D projection into one panel.
struct View {
    left: DVec3,
    forward: DVec3,
    top: bool,
    scale: f64,
    centre: (f64, f64),
    origin: (f64, f64),
}

impl View {
    fn raw(&self, p: DVec3) -> (f64, f64) {
        if self.top {
            (p.dot(self.left), p.dot(self.forward))
        } else {
            (p.dot(self.left), -p.y)
        }
    }

    fn xy(&self, p: DVec3) -> (f64, f64) {
        let (a, b) = self.raw(p);
        (
            self.origin.0 + PANEL / 2.0 + (a - self.centre.0) * self.scale,
            self.origin.1 + PANEL / 2.0 + (b - self.centre.1) * self.scale,
        )
    }
}

/// Views fitted to the points: one scale for both panels, each centred on its points.
fn views(points: &[DVec3], left: DVec3, forward: DVec3, panels: usize) -> Vec<View> {
    let mut vs: Vec<View> = (0..panels)
        .map(|k| View {
            left,
            forward,
            top: k == 1,
            scale: 1.0,
            centre: (0.0, 0.0),
            origin: (k as f64 * PANEL, HEAD),
        })
        .collect();
    let mut extent: f64 = 0.3;
    for v in &mut vs {
        let pts: Vec<(f64, f64)> = points.iter().map(|p| v.raw(*p)).collect();
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for (a, b) in &pts {
            lo = (lo.0.min(*a), lo.1.min(*b));
            hi = (hi.0.max(*a), hi.1.max(*b));
        }
        if pts.is_empty() {
            continue;
        }
        v.centre = (f64::midpoint(lo.0, hi.0), f64::midpoint(lo.1, hi.1));
        extent = extent.max(hi.0 - lo.0).max(hi.1 - lo.1);
    }
    let scale = (PANEL - 2.0 * MARGIN) / extent;
    for v in &mut vs {
        v.scale = scale;
    }
    vs
}

fn colour(part: Option<Part>) -> &'static str {
    match part.and_then(Part::side) {
        Some(Side::Left) => "#1f5fbf",
        Some(Side::Right) => "#c8332b",
        None if part.is_some() => "#2a8a3a",
        None => "#777777",
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn n(x: f64) -> String {
    fmt_num(x, 1)
}

fn header(out: &mut String, width: f64, height: f64, title: &str, subtitle: &str) {
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Arial, sans-serif\">",
        w = n(width),
        h = n(height)
    );
    let _ = writeln!(
        out,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>",
        n(width),
        n(height)
    );
    let _ = writeln!(
        out,
        "<text x=\"12\" y=\"22\" font-size=\"15\" font-weight=\"bold\" fill=\"#222222\">{}</text>",
        esc(&fit_line(title, width - 24.0, 15.0))
    );
    let _ = writeln!(
        out,
        "<text x=\"12\" y=\"42\" font-size=\"12\" fill=\"#444444\">{}</text>",
        esc(&fit_line(subtitle, width - 24.0, 12.0))
    );
}

/// `text` shortened in the middle with an ellipsis so that it fits `width` pixels at
/// `font_size`: archive paths run to a hundred characters and more, and an SVG text line
/// does not wrap, so a long one ran off the picture. The start (what the picture is) and
/// the end (the file name) are what a reader needs; the width per character is a
/// conservative average for the `DejaVu Sans` font, so a line that fits is never cut.
fn fit_line(text: &str, width: f64, font_size: f64) -> String {
    let max_chars = (width / (0.62 * font_size)).floor() as usize;
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= max_chars || max_chars < 16 {
        return text.to_owned();
    }
    let head = 10;
    let tail = max_chars - head - 1;
    let mut fitted: String = chars[..head].iter().collect();
    fitted.push('…');
    fitted.extend(&chars[chars.len() - tail..]);
    fitted
}

fn label(out: &mut String, (x, y): (f64, f64), part: Option<Part>, text: &str, bold: bool) {
    // Labels go outwards: the performer's right (picture left) to the left of the dot.
    let (dx, anchor) = if part.and_then(Part::side) == Some(Side::Right) {
        (-7.0, "end")
    } else {
        (7.0, "start")
    };
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"{anchor}\" fill=\"{}\"{}>{}</text>",
        n(x + dx),
        n(y + 4.0),
        colour(part),
        if bold { " font-weight=\"bold\"" } else { "" },
        esc(text)
    );
}

/// Front and top views of the labelled skeleton at `frame` (see the module doc). `recording`
/// is the cleaned recording; `skeleton` draws bones between joint centres where given
/// (without it, bones join the sensors along the labelled skeleton).
#[allow(clippy::too_many_lines)] // one drawing, in drawing order
pub fn render_skeleton(
    recording: &Recording,
    labeling: &Labeling,
    skeleton: Option<&Skeleton>,
    up: SignedAxis,
    frame: usize,
    title: &str,
) -> String {
    let poses = Poses::new(recording, up);
    let frame = frame.min(poses.frames.saturating_sub(1));
    let sensors: Vec<(usize, Option<Part>, DVec3)> = labeling
        .sensors
        .iter()
        .filter(|s| s.index < recording.sensors.len())
        .map(|s| (s.index, s.part, poses.at(s.index, frame).1))
        .collect();
    let (joints, ends) = match skeleton {
        Some(sk) => {
            let j = sk.world_joints(|i| poses.at(i, frame));
            let e = sk.world_end_sites(&j, |i| poses.at(i, frame));
            (j, e)
        }
        None => (
            sensors
                .iter()
                .filter_map(|(_, p, x)| p.map(|p| (p, *x)))
                .collect(),
            Vec::new(),
        ),
    };
    let (left, forward) = facing(&joints);
    let mut all: Vec<DVec3> = sensors.iter().map(|s| s.2).collect();
    all.extend(joints.iter().map(|j| j.1));
    all.extend(ends.iter().map(|j| j.1));
    let vs = views(&all, left, forward, 2);
    let mut out = String::new();
    let subtitle = format!(
        "frame {frame} · {} sensors · method {} · bones between {}",
        sensors.len(),
        labeling.method,
        if skeleton.is_some() {
            "estimated joint centres"
        } else {
            "sensors"
        }
    );
    header(&mut out, 2.0 * PANEL, PANEL + HEAD, title, &subtitle);
    let joint_at = |p: Part| joints.iter().find(|(q, _)| *q == p).map(|x| x.1);
    for (k, v) in vs.iter().enumerate() {
        let (ox, oy) = v.origin;
        let _ = writeln!(
            out,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#cccccc\"/>",
            n(ox + 4.0),
            n(oy),
            n(PANEL - 8.0),
            n(PANEL - 4.0)
        );
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" font-size=\"13\" fill=\"#222222\">{}</text>",
            n(ox + 12.0),
            n(oy + 18.0),
            if k == 0 {
                "front (performer's left on the right)"
            } else {
                "top (performer's front down)"
            }
        );
        // Bones.
        for (part, p) in &joints {
            let parent = skeleton.map_or_else(
                || labeling.skeleton.get(part).copied(),
                |s| s.parent_of(*part),
            );
            if let Some(q) = parent.and_then(joint_at) {
                let (a, b) = (v.xy(q), v.xy(*p));
                let _ = writeln!(
                    out,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"3\" stroke-linecap=\"round\"/>",
                    n(a.0),
                    n(a.1),
                    n(b.0),
                    n(b.1),
                    colour(Some(*part))
                );
            }
        }
        for (part, e) in &ends {
            if let Some(q) = joint_at(*part) {
                let (a, b) = (v.xy(q), v.xy(*e));
                let _ = writeln!(
                    out,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\" stroke-dasharray=\"4 3\"/>",
                    n(a.0),
                    n(a.1),
                    n(b.0),
                    n(b.1),
                    colour(Some(*part))
                );
            }
        }
        if skeleton.is_some() {
            for (_, p) in &joints {
                let (x, y) = v.xy(*p);
                let _ = writeln!(
                    out,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"#ffffff\" stroke=\"#333333\" stroke-width=\"1.5\"/>",
                    n(x),
                    n(y)
                );
            }
        }
        for (i, part, p) in &sensors {
            let xy = v.xy(*p);
            let _ = writeln!(
                out,
                "<circle cx=\"{}\" cy=\"{}\" r=\"4.5\" fill=\"{}\"/>",
                n(xy.0),
                n(xy.1),
                colour(*part)
            );
            let name = part.map_or_else(
                || format!("{} (unlabelled)", recording.sensors[*i].name),
                |p| p.name().to_owned(),
            );
            // Names only in the front view: the top view's dots overlap too much to read.
            if k == 0 {
                label(&mut out, xy, *part, &name, false);
            }
        }
    }
    out.push_str("</svg>\n");
    out
}

/// The labelling graph after one step (see the module doc): `index` is the step's number,
/// `previous` the step before (its decisions are not highlighted); `labeling`, the final
/// labels, sets the view's facing so that every step is drawn from the same side.
pub fn render_step(
    recording: &Recording,
    labeling: &Labeling,
    up: SignedAxis,
    frame: usize,
    step: &GraphStep,
    previous: Option<&GraphStep>,
    index: usize,
) -> String {
    let poses = Poses::new(recording, up);
    let frame = frame.min(poses.frames.saturating_sub(1));
    let pos: Vec<DVec3> = (0..recording.sensors.len())
        .map(|i| poses.at(i, frame).1)
        .collect();
    let part_of = |i: usize| step.decided.iter().find(|d| d.0 == i).map(|d| d.1);
    let decided_pts: Vec<(Part, DVec3)> = labeling
        .sensors
        .iter()
        .filter(|s| s.index < pos.len())
        .filter_map(|s| s.part.map(|p| (p, pos[s.index])))
        .collect();
    let (left, forward) = facing(&decided_pts);
    let vs = views(&pos, left, forward, 1);
    let Some(v) = vs.first() else {
        return String::new();
    };
    let fresh = |i: usize| {
        part_of(i).is_some() && previous.is_none_or(|p| !p.decided.iter().any(|d| d.0 == i))
    };
    let mut out = String::new();
    header(
        &mut out,
        PANEL + 180.0,
        PANEL + HEAD,
        &format!("step {index}: {}", step.name),
        &step.note,
    );
    for &(a, b) in &step.edges {
        if a < pos.len() && b < pos.len() {
            let (p, q) = (v.xy(pos[a]), v.xy(pos[b]));
            let _ = writeln!(
                out,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#999999\" stroke-width=\"1.5\"/>",
                n(p.0),
                n(p.1),
                n(q.0),
                n(q.1)
            );
        }
    }
    for (i, p) in pos.iter().enumerate() {
        let xy = v.xy(*p);
        let part = part_of(i);
        if fresh(i) {
            let _ = writeln!(
                out,
                "<circle cx=\"{}\" cy=\"{}\" r=\"9\" fill=\"none\" stroke=\"#f08c00\" stroke-width=\"3\"/>",
                n(xy.0),
                n(xy.1)
            );
        }
        let _ = writeln!(
            out,
            "<circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"{}\"/>",
            n(xy.0),
            n(xy.1),
            colour(part)
        );
        let name = &recording.sensors[i].name;
        let text = part.map_or_else(|| name.clone(), |p| format!("{name} {p}"));
        label(&mut out, xy, part, &text, fresh(i));
    }
    // Legend.
    let lx = PANEL + 10.0;
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#444444\">{} edges · {} of {} decided</text>",
        n(lx),
        n(HEAD + 20.0),
        step.edges.len(),
        step.decided.len(),
        pos.len()
    );
    let _ = writeln!(
        out,
        "<circle cx=\"{}\" cy=\"{}\" r=\"7\" fill=\"none\" stroke=\"#f08c00\" stroke-width=\"3\"/>",
        n(lx + 6.0),
        n(HEAD + 40.0)
    );
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#444444\">decided in this step</text>",
        n(lx + 20.0),
        n(HEAD + 44.0)
    );
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::fit_line;

    #[test]
    fn long_lines_are_cut_in_the_middle_and_short_ones_kept() {
        let short = "kokkaku · take.bva";
        assert_eq!(fit_line(short, 876.0, 15.0), short);
        let long = format!(
            "kokkaku · /archive/{}/bon-odori_take_017.bva",
            "deep/".repeat(40)
        );
        let fitted = fit_line(&long, 876.0, 15.0);
        assert!(fitted.chars().count() <= (876.0 / (0.62 * 15.0)) as usize);
        assert!(fitted.starts_with("kokkaku · …"), "{fitted}");
        assert!(fitted.ends_with("/bon-odori_take_017.bva"), "{fitted}");
    }
}
