//! Small literal states for the steps' unit tests.

use glam::DVec3;
use petgraph::stable_graph::StableUnGraph;

use super::super::PaperState;
use crate::stats::{PairStats, PairTable};

/// A state with the given heights and pairs `(i, j, m, v)`; pairs not given have m = 9 and
/// v = 9. The graph holds an edge for every pair given.
pub(crate) fn state(h: &[f64], pairs: &[(usize, usize, f64, f64)]) -> PaperState {
    let n = h.len();
    let mut cells = vec![
        PairStats {
            count: 10,
            mean: 9.0,
            var: 9.0,
            median: 9.0,
            mad: 0.0
        };
        n * n
    ];
    for &(i, j, m, v) in pairs {
        let s = PairStats {
            count: 10,
            mean: m,
            var: v,
            median: m,
            mad: 0.0,
        };
        cells[i * n + j] = s;
        cells[j * n + i] = s;
    }
    let mut g = StableUnGraph::default();
    for i in 0..n {
        g.add_node(i);
    }
    let mut st = PaperState {
        g,
        stats: PairTable::from_cells(n, cells),
        h: h.to_vec(),
        mean_pos: vec![DVec3::ZERO; n],
        up: DVec3::Y,
        parts: vec![None; n],
        head: None,
        chest: None,
        hips: None,
        hands: Vec::new(),
        feet: Vec::new(),
        warnings: Vec::new(),
    };
    for &(i, j, _, _) in pairs {
        st.add_edge(i, j);
    }
    st
}
