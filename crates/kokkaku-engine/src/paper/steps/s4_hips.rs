//! Step 4, hips.
//!
//! Input: head and chest. Output: the chest keeps exactly the head–chest edge (added back if
//! step 1 deleted it) and its 3 other edges with the smallest m (taken from the complete graph
//! by smallest m where fewer survive); its other edges are deleted. Of those 3 neighbours the
//! one with the smallest mean height is the hips.

use kokkaku_model::Part;

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let (head, chest) = (st.head.ok_or("no head")?, st.chest.ok_or("no chest")?);
    let by_m = |st: &PaperState, v: &mut Vec<usize>| {
        v.sort_by(|&a, &b| st.m(chest, a).total_cmp(&st.m(chest, b)).then(a.cmp(&b)));
    };
    let mut surviving: Vec<usize> = st
        .neighbours(chest)
        .into_iter()
        .filter(|&j| j != head)
        .collect();
    by_m(st, &mut surviving);
    let mut keep: Vec<usize> = surviving.iter().copied().take(3).collect();
    let mut note = String::new();
    if keep.len() < 3 {
        let mut rest: Vec<usize> = (0..st.n())
            .filter(|&j| {
                j != chest && j != head && !keep.contains(&j) && st.m(chest, j).is_finite()
            })
            .collect();
        by_m(st, &mut rest);
        let added = 3 - keep.len();
        keep.extend(rest.into_iter().take(added));
        note = format!("; {added} edge(s) taken from the complete graph");
    }
    for j in st.neighbours(chest) {
        if j != head && !keep.contains(&j) {
            st.remove_edge(chest, j);
        }
    }
    st.add_edge(chest, head);
    for &j in &keep {
        st.add_edge(chest, j);
    }
    let hips = keep
        .iter()
        .copied()
        .min_by(|&a, &b| st.h[a].total_cmp(&st.h[b]).then(a.cmp(&b)))
        .ok_or("the chest has no other neighbour")?;
    st.hips = Some(hips);
    st.set(hips, Part::Hips);
    Ok(format!(
        "chest keeps {keep:?} and the head; hips: sensor {hips}{note}"
    ))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::state;

    #[test]
    fn the_chest_keeps_four_edges_and_the_lowest_is_the_hips() {
        // 0 head, 1 chest; 2, 3 arms (m 0.2, 0.25); 4 hips (m 0.3, lowest); 5 far (m 0.6).
        let mut st = state(
            &[1.7, 1.4, 1.2, 1.2, 1.0, 0.9],
            &[
                (1, 2, 0.2, 0.0),
                (1, 3, 0.25, 0.0),
                (1, 4, 0.3, 0.0),
                (1, 5, 0.6, 0.0),
                (0, 1, 0.2, 9.0),
            ],
        );
        st.g.clear_edges();
        for (a, b) in [(1, 2), (1, 3), (1, 4), (1, 5)] {
            st.add_edge(a, b);
        }
        st.head = Some(0);
        st.chest = Some(1);
        super::run(&mut st).unwrap();
        assert_eq!(st.hips, Some(4));
        assert!(st.has_edge(0, 1), "head–chest edge comes back");
        assert!(!st.has_edge(1, 5));
    }
}
