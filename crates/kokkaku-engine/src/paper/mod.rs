//! `--method paper`: the nine steps of Yukawa (2022) exactly as `labelling.md` states them.
//!
//! Input: a [`CleanTake`] (the paper has no cleaning; the engine still masks dropouts, which
//! only removes samples that are not data). Output: a part for every sensor the steps could
//! decide, `None` for the rest, with a warning for every step whose preconditions did not
//! hold, and a trace of the graph after every step.
//!
//! The graph is a petgraph `StableUnGraph`: node indices stay valid while edges go. Node `k`
//! carries sensor index `k`.

mod steps;

use glam::DVec3;
use kokkaku_model::{Axis, Part, SignedAxis};
use petgraph::stable_graph::{EdgeIndex, NodeIndex, StableUnGraph};
use petgraph::visit::{EdgeRef, IntoEdgeReferences};

use crate::clean::CleanTake;
use crate::stats::{PairTable, mean_heights, pair_stats};
use crate::trace::{TraceStep, step};
use crate::{LabelOptions, MethodResult, UpChoice};

/// Everything the steps read and write.
pub(crate) struct PaperState {
    /// Node `k` is sensor `k`; edge weight is the mean distance `m`.
    pub(crate) g: StableUnGraph<usize, f64>,
    pub(crate) stats: PairTable,
    /// Mean height per sensor.
    pub(crate) h: Vec<f64>,
    /// Mean position per sensor.
    pub(crate) mean_pos: Vec<DVec3>,
    pub(crate) up: DVec3,
    pub(crate) parts: Vec<Option<Part>>,
    pub(crate) head: Option<usize>,
    pub(crate) chest: Option<usize>,
    pub(crate) hips: Option<usize>,
    pub(crate) hands: Vec<usize>,
    pub(crate) feet: Vec<usize>,
    pub(crate) warnings: Vec<String>,
}

impl PaperState {
    pub(crate) fn n(&self) -> usize {
        self.h.len()
    }

    /// Mean distance between sensors `i` and `j` (complete graph).
    pub(crate) fn m(&self, i: usize, j: usize) -> f64 {
        self.stats.get(i, j).mean
    }

    pub(crate) fn node(i: usize) -> NodeIndex {
        NodeIndex::new(i)
    }

    pub(crate) fn edge(&self, i: usize, j: usize) -> Option<EdgeIndex> {
        self.g.find_edge(Self::node(i), Self::node(j))
    }

    pub(crate) fn has_edge(&self, i: usize, j: usize) -> bool {
        self.edge(i, j).is_some()
    }

    pub(crate) fn add_edge(&mut self, i: usize, j: usize) {
        if !self.has_edge(i, j) {
            let w = self.m(i, j);
            self.g.add_edge(Self::node(i), Self::node(j), w);
        }
    }

    pub(crate) fn remove_edge(&mut self, i: usize, j: usize) {
        if let Some(e) = self.edge(i, j) {
            self.g.remove_edge(e);
        }
    }

    /// The neighbours of sensor `i`, sorted by index.
    pub(crate) fn neighbours(&self, i: usize) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .g
            .neighbors(Self::node(i))
            .map(NodeIndex::index)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    pub(crate) fn degree(&self, i: usize) -> usize {
        self.neighbours(i).len()
    }

    /// Surviving edges as sensor pairs.
    pub(crate) fn edges(&self) -> Vec<(usize, usize)> {
        (&self.g)
            .edge_references()
            .map(|e| (e.source().index(), e.target().index()))
            .collect()
    }

    /// Sets a part and records it.
    pub(crate) fn set(&mut self, i: usize, p: Part) {
        self.parts[i] = Some(p);
    }

    fn trace(&self, name: &str, note: String) -> TraceStep {
        step(name, &self.parts, self.edges(), note)
    }
}

/// The outcome of one step: a note for the trace, or the reason the steps stop here.
pub(crate) type StepResult = Result<String, String>;

/// One step of the pipeline.
type Step = fn(&mut PaperState) -> StepResult;

/// Runs the nine steps.
pub(crate) fn run(take: &CleanTake<'_>, opts: &LabelOptions) -> MethodResult {
    let up_axis = match opts.up {
        UpChoice::Axis(a) => a,
        UpChoice::Auto => SignedAxis::new(Axis::Y, false),
    };
    let up = up_axis.unit();
    let n = take.sensors();
    let stats = pair_stats(take);
    let h = mean_heights(take, up, None);
    let mean_pos = (0..n)
        .map(|i| {
            let (mut s, mut c) = (DVec3::ZERO, 0usize);
            for t in 0..take.frames() {
                if take.valid(i, t) {
                    s += take.position(i, t);
                    c += 1;
                }
            }
            if c > 0 { s / c as f64 } else { DVec3::ZERO }
        })
        .collect();
    let mut g = StableUnGraph::with_capacity(n, n * n / 2);
    for i in 0..n {
        g.add_node(i);
    }
    let mut st = PaperState {
        g,
        stats,
        h,
        mean_pos,
        up,
        parts: vec![None; n],
        head: None,
        chest: None,
        hips: None,
        hands: Vec::new(),
        feet: Vec::new(),
        warnings: Vec::new(),
    };
    let mut trace = Vec::new();
    let all: [(&str, Step); 10] = [
        ("s1_prune", steps::s1_prune::run),
        ("s2_head", steps::s2_head::run),
        ("s3_chest", steps::s3_chest::run),
        ("s4_hips", steps::s4_hips::run),
        ("s5a_hips_edges", steps::s5_body_plan::hips_edges),
        ("s5b_cross_edges", steps::s5_body_plan::cross_edges),
        ("s5c_triangles", steps::s5_body_plan::triangles),
        ("s6_extremities", steps::s6_extremities::run),
        ("s7_sides", steps::s7_sides::run),
        ("s8_arms", steps::s8_arms::run),
    ];
    let mut stopped = false;
    for (name, f) in all
        .into_iter()
        .chain(std::iter::once(("s9_legs", steps::s9_legs::run as Step)))
    {
        match f(&mut st) {
            Ok(note) => trace.push(st.trace(name, note)),
            Err(why) => {
                st.warnings
                    .push(format!("paper step {name} cannot go on: {why}"));
                trace.push(st.trace(name, format!("stopped: {why}")));
                stopped = true;
                break;
            }
        }
    }
    let _ = stopped;
    let confidence = st
        .parts
        .iter()
        .map(|p| if p.is_some() { 1.0 } else { 0.0 })
        .collect();
    MethodResult {
        parts: st.parts,
        confidence,
        warnings: st.warnings,
        trace,
        up: up_axis,
        up_margin: 0.0,
        reflected: false,
    }
}
