//! Step 5, pruning by the body plan: (a) the hips' edges, (b) cross edges between the legs,
//! (c) triangles.
//!
//! Input: head, chest and hips decided; the chest holds 4 edges.
//! Output: (a) the hips keep the chest–hips edge and their 2 other edges with the smallest m;
//! (b) every node below the hips (visited from the highest down) with degree 3 or more keeps
//! exactly one edge upward — to the hips if it has one, else to its nearest clearly higher
//! neighbour (height rise over a quarter of their distance) — and its edges to lower nodes;
//! (c) no triangle is left: triangles are broken one at a time, longest edge first. Longer
//! loops survive (as in the paper).

use super::super::{PaperState, StepResult};

pub(crate) fn hips_edges(st: &mut PaperState) -> StepResult {
    let (chest, hips) = (st.chest.ok_or("no chest")?, st.hips.ok_or("no hips")?);
    let mut others: Vec<usize> = st
        .neighbours(hips)
        .into_iter()
        .filter(|&j| j != chest)
        .collect();
    others.sort_by(|&a, &b| st.m(hips, a).total_cmp(&st.m(hips, b)).then(a.cmp(&b)));
    let keep: Vec<usize> = others.iter().copied().take(2).collect();
    for &j in &others[keep.len()..] {
        st.remove_edge(hips, j);
    }
    st.add_edge(hips, chest);
    Ok(format!("hips keep the chest and {keep:?}"))
}

pub(crate) fn cross_edges(st: &mut PaperState) -> StepResult {
    let hips = st.hips.ok_or("no hips")?;
    let hh = st.h[hips];
    let mut below: Vec<usize> = (0..st.n()).filter(|&i| st.h[i] < hh).collect();
    below.sort_by(|&a, &b| st.h[b].total_cmp(&st.h[a]).then(a.cmp(&b)));
    let mut removed = 0;
    for v in below {
        let nb = st.neighbours(v);
        if nb.len() < 3 {
            continue;
        }
        let up_edge = if nb.contains(&hips) {
            Some(hips)
        } else {
            nb.iter()
                .copied()
                .filter(|&u| st.h[u] - st.h[v] > 0.25 * st.m(u, v))
                .min_by(|&a, &b| st.m(v, a).total_cmp(&st.m(v, b)).then(a.cmp(&b)))
        };
        for u in nb {
            if Some(u) != up_edge && st.h[u] >= st.h[v] {
                st.remove_edge(u, v);
                removed += 1;
            }
        }
    }
    Ok(format!("{removed} cross edge(s) deleted"))
}

// Every step has the same signature, so that the pipeline can run them in a list.
#[allow(clippy::unnecessary_wraps)]
pub(crate) fn triangles(st: &mut PaperState) -> StepResult {
    let mut removed = 0;
    loop {
        let mut worst: Option<(f64, usize, usize)> = None;
        for (a, b) in st.edges() {
            let (a, b) = (a.min(b), a.max(b));
            let na = st.neighbours(a);
            let in_triangle = st.neighbours(b).iter().any(|c| na.contains(c));
            if in_triangle {
                let m = st.m(a, b);
                if worst.is_none_or(|(wm, wa, wb)| {
                    m > wm || (m.total_cmp(&wm).is_eq() && (a, b) < (wa, wb))
                }) {
                    worst = Some((m, a, b));
                }
            }
        }
        match worst {
            Some((_, a, b)) => {
                st.remove_edge(a, b);
                removed += 1;
            }
            None => break,
        }
    }
    Ok(format!("{removed} triangle edge(s) deleted"))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::state;

    #[test]
    fn the_longest_edge_of_a_triangle_goes() {
        let mut st = state(
            &[0.0; 4],
            &[
                (0, 1, 1.0, 0.0),
                (1, 2, 1.0, 0.0),
                (0, 2, 1.5, 0.0),
                (2, 3, 1.0, 0.0),
            ],
        );
        super::triangles(&mut st).unwrap();
        assert!(!st.has_edge(0, 2));
        assert_eq!(st.edges().len(), 3);
    }

    #[test]
    fn a_left_right_edge_between_knees_goes_but_the_thighs_stay() {
        // 0 hips (h 1.0); 1, 2 knees (h 0.5); 3, 4 feet (h 0.1); knees joined left–right.
        let mut st = state(
            &[1.0, 0.5, 0.5, 0.1, 0.1],
            &[
                (0, 1, 0.5, 0.0),
                (0, 2, 0.5, 0.0),
                (1, 2, 0.2, 0.0),
                (1, 3, 0.4, 0.0),
                (2, 4, 0.4, 0.0),
            ],
        );
        st.hips = Some(0);
        super::cross_edges(&mut st).unwrap();
        assert!(!st.has_edge(1, 2));
        assert!(st.has_edge(0, 1) && st.has_edge(0, 2) && st.has_edge(1, 3));
    }

    #[test]
    fn the_hips_keep_the_chest_and_two_legs() {
        let mut st = state(
            &[1.4, 1.0, 0.5, 0.5, 0.9],
            &[
                (0, 1, 0.45, 0.0),
                (1, 2, 0.3, 0.0),
                (1, 3, 0.3, 0.0),
                (1, 4, 0.35, 0.0),
            ],
        );
        st.chest = Some(0);
        st.hips = Some(1);
        super::hips_edges(&mut st).unwrap();
        assert!(st.has_edge(0, 1) && st.has_edge(1, 2) && st.has_edge(1, 3) && !st.has_edge(1, 4));
    }
}
