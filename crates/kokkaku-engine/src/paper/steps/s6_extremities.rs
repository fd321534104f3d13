//! Step 6, hands and feet.
//!
//! Input: the pruned graph and the head. Output: the nodes of degree 1 other than the head
//! are the extremities; there must be exactly four, and the two with the larger mean height
//! are the hands, the other two the feet. Otherwise the steps stop here.

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let head = st.head.ok_or("no head")?;
    let mut leaves: Vec<usize> = (0..st.n())
        .filter(|&i| i != head && st.degree(i) == 1)
        .collect();
    if leaves.len() != 4 {
        return Err(format!(
            "{} nodes of degree 1 besides the head, not 4: {leaves:?}",
            leaves.len()
        ));
    }
    leaves.sort_by(|&a, &b| st.h[b].total_cmp(&st.h[a]).then(a.cmp(&b)));
    st.hands = leaves[..2].to_vec();
    st.feet = leaves[2..].to_vec();
    Ok(format!("hands {:?}, feet {:?}", st.hands, st.feet))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::state;

    #[test]
    fn four_leaves_split_by_height() {
        // A star around 0 (chest) with head 1 and leaves 2..6.
        let mut st = state(
            &[1.4, 1.7, 1.0, 0.9, 0.1, 0.2],
            &[
                (0, 1, 1.0, 0.0),
                (0, 2, 1.0, 0.0),
                (0, 3, 1.0, 0.0),
                (0, 4, 1.0, 0.0),
                (0, 5, 1.0, 0.0),
            ],
        );
        st.head = Some(1);
        super::run(&mut st).unwrap();
        assert_eq!(st.hands, vec![2, 3]);
        assert_eq!(st.feet, vec![5, 4]);
    }
}
