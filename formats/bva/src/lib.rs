//! BVA
