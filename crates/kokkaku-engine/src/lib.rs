//! The labelling engine: turns a [`kokkaku_model::Recording`] into body-part labels and a
//! skeleton. Pure: it never reads files, never prints, never touches YAML.
