//! Shared helpers of the export tests: a synthetic take labelled and fitted, and a small
//! independent BVH reader with its forward kinematics (written from the BVH description, not
//! from the writer).
#![allow(dead_code, unreachable_pub, clippy::unwrap_used)]

use std::path::PathBuf;

use glam::{DMat3, DVec3};
use kokkaku_engine::{
    Handedness, LabelOptions, clean, cleaned_recording, estimate_skeleton, label_clean,
};
use kokkaku_model::{Labeling, Recording, Skeleton};

/// A recording labelled by the engine and its skeleton.
pub struct Fitted {
    pub recording: Recording,
    pub labeling: Labeling,
    pub skeleton: Skeleton,
}

/// Labels and fits a recording as `kokkaku convert` does.
pub fn fit(recording: &Recording) -> Fitted {
    let mut take = clean(recording, None, Handedness::Right);
    let outcome = label_clean(&mut take, &LabelOptions::default());
    let skeleton = estimate_skeleton(&take, &outcome.labeling).unwrap();
    Fitted {
        recording: cleaned_recording(&take),
        labeling: outcome.labeling,
        skeleton,
    }
}

/// As [`fit`], with the true labels (for tests of the writers, not of the labelling).
pub fn fit_truth(recording: &Recording, parts: &[kokkaku_model::Part]) -> Fitted {
    let mut take = clean(recording, None, Handedness::Right);
    let outcome = label_clean(&mut take, &LabelOptions::default());
    let mut labeling = outcome.labeling;
    for s in &mut labeling.sensors {
        s.part = Some(parts[s.index]);
    }
    let skeleton = estimate_skeleton(&take, &labeling).unwrap();
    Fitted {
        recording: cleaned_recording(&take),
        labeling,
        skeleton,
    }
}

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One joint of a parsed BVH.
#[derive(Debug)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    pub offset: DVec3,
    pub channels: Vec<String>,
    pub end: Option<DVec3>,
}

/// A parsed BVH.
#[derive(Debug)]
pub struct Bvh {
    pub joints: Vec<Joint>,
    pub frame_time: f64,
    pub frames: Vec<Vec<f64>>,
}

/// Parses the BVH text (whitespace-separated tokens, as the format is defined).
pub fn parse(text: &str) -> Bvh {
    let mut tok = text.split_whitespace().peekable();
    let mut joints: Vec<Joint> = Vec::new();
    let mut stack: Vec<Option<usize>> = Vec::new();
    let mut in_end = false;
    let num = |t: Option<&str>| -> f64 { t.unwrap().parse().unwrap() };
    assert_eq!(tok.next(), Some("HIERARCHY"));
    loop {
        match tok.next().unwrap() {
            "ROOT" | "JOINT" => {
                let name = tok.next().unwrap().to_owned();
                let parent = stack.last().copied().flatten();
                joints.push(Joint {
                    name,
                    parent,
                    offset: DVec3::ZERO,
                    channels: Vec::new(),
                    end: None,
                });
            }
            "End" => {
                assert_eq!(tok.next(), Some("Site"));
                in_end = true;
            }
            "{" => stack.push(if in_end { None } else { Some(joints.len() - 1) }),
            "}" => {
                let top = stack.pop().unwrap();
                if top.is_none() {
                    in_end = false;
                }
                if stack.is_empty() {
                    break;
                }
            }
            "OFFSET" => {
                let v = DVec3::new(num(tok.next()), num(tok.next()), num(tok.next()));
                if in_end {
                    let owner = stack.iter().rev().find_map(|x| *x).unwrap();
                    joints[owner].end = Some(v);
                } else {
                    joints.last_mut().unwrap().offset = v;
                }
            }
            "CHANNELS" => {
                let k: usize = tok.next().unwrap().parse().unwrap();
                let j = joints.last_mut().unwrap();
                j.channels = (0..k).map(|_| tok.next().unwrap().to_owned()).collect();
            }
            other => panic!("unexpected token {other}"),
        }
    }
    assert_eq!(tok.next(), Some("MOTION"));
    assert_eq!(tok.next(), Some("Frames:"));
    let n: usize = tok.next().unwrap().parse().unwrap();
    assert_eq!(tok.next(), Some("Frame"));
    assert_eq!(tok.next(), Some("Time:"));
    let frame_time = num(tok.next());
    let per: usize = joints.iter().map(|j| j.channels.len()).sum();
    let values: Vec<f64> = tok.map(|t| t.parse().unwrap()).collect();
    assert_eq!(values.len(), n * per, "values per frame");
    let frames = values.chunks(per).map(<[f64]>::to_vec).collect();
    Bvh {
        joints,
        frame_time,
        frames,
    }
}

fn axis_rotation(channel: &str, deg: f64) -> DMat3 {
    let a = deg.to_radians();
    match channel {
        "Xrotation" => DMat3::from_rotation_x(a),
        "Yrotation" => DMat3::from_rotation_y(a),
        "Zrotation" => DMat3::from_rotation_z(a),
        _ => DMat3::IDENTITY,
    }
}

impl Bvh {
    /// World position of every joint (and end site, by joint index) at a frame: the usual
    /// BVH semantics, `p = p_parent + W_parent·offset`, `W = W_parent·R₁·R₂·R₃` in channel order,
    /// root position from its position channels.
    pub fn world(&self, frame: usize) -> (Vec<DVec3>, Vec<Option<DVec3>>) {
        let vals = &self.frames[frame];
        let mut k = 0;
        let mut pos = Vec::with_capacity(self.joints.len());
        let mut rot: Vec<DMat3> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let mut local = DMat3::IDENTITY;
            let mut trans = j.offset;
            for c in &j.channels {
                let v = vals[k];
                k += 1;
                match c.as_str() {
                    "Xposition" => trans.x = v,
                    "Yposition" => trans.y = v,
                    "Zposition" => trans.z = v,
                    _ => local *= axis_rotation(c, v),
                }
            }
            let (p, w) = match j.parent {
                None => (trans, local),
                Some(pi) => (pos[pi] + rot[pi] * j.offset, rot[pi] * local),
            };
            pos.push(p);
            rot.push(w);
        }
        let ends = self
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| j.end.map(|e| pos[i] + rot[i] * e))
            .collect();
        (pos, ends)
    }
}
