//! Step 7, left and right.
//!
//! Input: hips, the two hands and the two feet. Output: each pair split into left and right
//! by the sign of c = (a × b) · up, with a = s1 − s0 and b = s2 − s0 the mean positions
//! relative to the hips projected on the horizontal plane: c < 0 means s1 is left. This holds
//! in our right-handed y-up frame when hands and feet are, on average, in front of the hips
//! (the paper's own sign is the opposite, its axes being left-handed).

use kokkaku_model::{Limb, Part, Side};

use super::super::{PaperState, StepResult};

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let hips = st.hips.ok_or("no hips")?;
    let s0 = st.mean_pos[hips];
    let up = st.up;
    let flat = |v: glam::DVec3| v - up * v.dot(up);
    let mut note = Vec::new();
    for (limb, pair) in [(Limb::Arm, st.hands.clone()), (Limb::Leg, st.feet.clone())] {
        let [s1, s2] = pair[..] else {
            return Err("no pair of extremities".into());
        };
        let a = flat(st.mean_pos[s1] - s0);
        let b = flat(st.mean_pos[s2] - s0);
        let c = a.cross(b).dot(up);
        let (left, right) = if c < 0.0 { (s1, s2) } else { (s2, s1) };
        let part = |side| Part::limb_part(side, limb, 2).ok_or("no such part");
        st.set(left, part(Side::Left)?);
        st.set(right, part(Side::Right)?);
        note.push(format!(
            "{limb:?}: left {left}, right {right} (c = {c:.3e})"
        ));
    }
    Ok(note.join("; "))
}

#[cfg(test)]
mod tests {
    use glam::DVec3;
    use kokkaku_model::Part;

    use super::super::fixture::state;

    #[test]
    fn a_performer_facing_plus_z_has_the_left_hand_at_plus_x() {
        let mut st = state(&[1.0; 5], &[]);
        st.hips = Some(0);
        st.mean_pos = vec![
            DVec3::ZERO,
            DVec3::new(0.3, 0.0, 0.2),
            DVec3::new(-0.3, 0.0, 0.2),
            DVec3::new(-0.1, -0.9, 0.1),
            DVec3::new(0.1, -0.9, 0.1),
        ];
        st.hands = vec![1, 2];
        st.feet = vec![3, 4];
        super::run(&mut st).unwrap();
        assert_eq!(st.parts[1], Some(Part::LeftHand));
        assert_eq!(st.parts[2], Some(Part::RightHand));
        assert_eq!(st.parts[4], Some(Part::LeftFoot));
    }
}
