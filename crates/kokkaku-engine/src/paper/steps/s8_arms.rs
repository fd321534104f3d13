//! Step 8, arms.
//!
//! Input: chest and the labelled hands. Output: the nodes strictly between the chest and each
//! hand on the pruned graph (shortest path): two, the one nearer the chest (smaller m) is the
//! upper arm and the other the forearm; one, it is the upper arm if nearer the chest than the
//! hand, else the forearm; any other count leaves the arm's middle undecided, with a warning.

use kokkaku_model::{Limb, Part};

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let chest = st.chest.ok_or("no chest")?;
    let hands = st.hands.clone();
    Ok(chains(st, chest, &hands, Limb::Arm))
}

/// Labels the middle of each chain from `hub` to the given extremities; shared with step 9.
pub(crate) fn chains(st: &mut PaperState, hub: usize, ends: &[usize], limb: Limb) -> String {
    let mut notes = Vec::new();
    for &end in ends {
        let Some(side) = st.parts[end].and_then(Part::side) else {
            continue;
        };
        let part = |place| Part::limb_part(side, limb, place);
        let Some(path) = shortest_path(st, hub, end) else {
            st.warnings
                .push(format!("paper: no path from sensor {hub} to sensor {end}"));
            continue;
        };
        if path.len() < 2 {
            st.warnings.push(format!(
                "paper: sensor {end} is the hub itself; its limb is undecided"
            ));
            continue;
        }
        let inner = &path[1..path.len() - 1];
        match *inner {
            [a, b] => {
                let (near, far) = if st.m(hub, a) <= st.m(hub, b) {
                    (a, b)
                } else {
                    (b, a)
                };
                if let (Some(p0), Some(p1)) = (part(0), part(1)) {
                    st.set(near, p0);
                    st.set(far, p1);
                }
            }
            [a] => {
                let place = usize::from(st.m(a, hub) >= st.m(a, end));
                if let Some(p) = part(place) {
                    st.set(a, p);
                }
            }
            _ => st.warnings.push(format!(
                "paper: {} nodes between sensor {hub} and sensor {end}, not 1 or 2",
                inner.len()
            )),
        }
        notes.push(format!("{side:?} {limb:?}: {inner:?}"));
    }
    notes.join("; ")
}

/// Breadth-first shortest path (fewest edges; ties by lower sensor index).
fn shortest_path(st: &PaperState, from: usize, to: usize) -> Option<Vec<usize>> {
    let n = st.n();
    let mut prev = vec![usize::MAX; n];
    let mut seen = vec![false; n];
    let mut queue = std::collections::VecDeque::from([from]);
    seen[from] = true;
    while let Some(v) = queue.pop_front() {
        if v == to {
            let mut path = vec![to];
            let mut c = to;
            while c != from {
                c = prev[c];
                path.push(c);
            }
            path.reverse();
            return Some(path);
        }
        for u in st.neighbours(v) {
            if !seen[u] {
                seen[u] = true;
                prev[u] = v;
                queue.push_back(u);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use kokkaku_model::Part;

    use super::super::fixture::state;

    #[test]
    fn a_two_node_arm_splits_by_distance_from_the_chest() {
        let mut st = state(
            &[1.4, 1.3, 1.1, 1.0],
            &[
                (0, 1, 0.2, 0.0),
                (1, 2, 0.3, 0.0),
                (2, 3, 0.25, 0.0),
                (0, 2, 0.45, 9.0),
            ],
        );
        st.g.clear_edges();
        for (a, b) in [(0, 1), (1, 2), (2, 3)] {
            st.add_edge(a, b);
        }
        st.chest = Some(0);
        st.hands = vec![3];
        st.parts[3] = Some(Part::LeftHand);
        super::run(&mut st).unwrap();
        assert_eq!(st.parts[1], Some(Part::LeftUpperArm));
        assert_eq!(st.parts[2], Some(Part::LeftForearm));
    }
}
