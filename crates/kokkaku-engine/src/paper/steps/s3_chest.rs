//! Step 3, chest.
//!
//! Input: the head. Output: the chest is the sensor with the smallest mean distance m to the
//! head over all sensors (the complete graph, not only surviving edges).

use kokkaku_model::Part;

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let head = st.head.ok_or("no head")?;
    let chest = (0..st.n())
        .filter(|&i| i != head && st.m(head, i).is_finite())
        .min_by(|&a, &b| st.m(head, a).total_cmp(&st.m(head, b)).then(a.cmp(&b)))
        .ok_or("no sensor is ever valid with the head")?;
    st.chest = Some(chest);
    st.set(chest, Part::Chest);
    Ok(format!(
        "chest: sensor {chest} (m = {:.3})",
        st.m(head, chest)
    ))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::state;

    #[test]
    fn the_chest_is_nearest_the_head_even_without_an_edge() {
        let mut st = state(&[1.7, 1.4, 1.0], &[(0, 2, 0.5, 0.0)]);
        st.head = Some(0);
        super::run(&mut st).unwrap();
        assert_eq!(st.chest, Some(2));
    }
}
