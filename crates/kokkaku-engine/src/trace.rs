//! The per-step trace: the labelling graph as it stands after each step, for `--trace`,
//! pictures of the steps and snapshot tests of hard fixtures.

use kokkaku_model::Part;

/// The state after one labelling step.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceStep {
    /// The step's name (`s1_prune`, …, `plan_search`, …).
    pub name: String,
    /// Every sensor decided so far (sensor index, part), sorted by sensor index.
    pub decided: Vec<(usize, Part)>,
    /// The edges surviving after the step, as sorted sensor index pairs `(i, j)` with `i < j`,
    /// sorted.
    pub edges: Vec<(usize, usize)>,
    /// What the step found or did, in a line.
    pub note: String,
}

/// Builds a step from unsorted data.
pub(crate) fn step(
    name: &str,
    parts: &[Option<Part>],
    edges: impl IntoIterator<Item = (usize, usize)>,
    note: String,
) -> TraceStep {
    let mut e: Vec<(usize, usize)> = edges
        .into_iter()
        .map(|(a, b)| if a < b { (a, b) } else { (b, a) })
        .collect();
    e.sort_unstable();
    e.dedup();
    TraceStep {
        name: name.to_owned(),
        decided: parts
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (i, p)))
            .collect(),
        edges: e,
        note,
    }
}
