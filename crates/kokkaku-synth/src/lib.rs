//! The synthetic performer: a kinematic body doing scripted motions with sensors strapped to
//! its segments, so tests have takes whose right labelling and joint centres are known.
