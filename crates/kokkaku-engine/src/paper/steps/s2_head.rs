//! Step 2, head.
//!
//! Input: mean heights h per sensor. Output: the sensor with the largest h is the head (ties:
//! the lower sensor index). Sensors with no valid sample (NaN height) are never chosen.

use kokkaku_model::Part;

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let head = (0..st.n())
        .filter(|&i| st.h[i].is_finite())
        .max_by(|&a, &b| st.h[a].total_cmp(&st.h[b]).then(b.cmp(&a)))
        .ok_or("no sensor has a valid sample")?;
    st.head = Some(head);
    st.set(head, Part::Head);
    Ok(format!("head: sensor {head} (h = {:.3})", st.h[head]))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::state;

    #[test]
    fn the_highest_sensor_is_the_head() {
        let mut st = state(&[0.5, 1.7, 1.2], &[]);
        super::run(&mut st).unwrap();
        assert_eq!(st.head, Some(1));
    }
}
