//! One module per subcommand.

pub(crate) mod convert;
pub(crate) mod formats;
pub(crate) mod inspect;
pub(crate) mod label;
pub(crate) mod render;
