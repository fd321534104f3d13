//! Writers of kokkaku's outputs (BVH, labelled CSV, SVG): from a labelled recording to the
//! files today's tools open. Depends on the model only, never on a reader.
