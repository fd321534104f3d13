//! Step 1, graph and pruning.
//!
//! Input: an edgeless graph with one node per sensor and the pair statistics.
//! Output: the complete graph (edge weight: mean distance m) less every edge whose distance
//! variance v exceeds V, the mean of v over all edges. Pairs never valid together get no edge.

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let n = st.n();
    let mut vs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let s = st.stats.get(i, j);
            if s.count > 0 {
                vs.push(s.var);
            }
        }
    }
    if vs.is_empty() {
        return Err("no pair of sensors is valid in a common frame".into());
    }
    let mean_v = vs.iter().sum::<f64>() / vs.len() as f64;
    let mut kept = 0;
    for i in 0..n {
        for j in i + 1..n {
            let s = *st.stats.get(i, j);
            if s.count > 0 && s.var <= mean_v {
                st.add_edge(i, j);
                kept += 1;
            }
        }
    }
    Ok(format!(
        "V = {mean_v:.3e}; kept {kept} of {} edges",
        vs.len()
    ))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::state;

    #[test]
    fn edges_with_more_than_mean_variance_go() {
        // Variances 1, 1, 4 (pair 1–2): mean 2, so only 1–2 goes.
        let mut st = state(
            &[0.0, 1.0, 2.0],
            &[(0, 1, 1.0, 1.0), (0, 2, 1.0, 1.0), (1, 2, 1.0, 4.0)],
        );
        st.g.clear_edges();
        super::run(&mut st).unwrap();
        assert!(st.has_edge(0, 1) && st.has_edge(0, 2) && !st.has_edge(1, 2));
    }
}
