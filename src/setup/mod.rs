//! From a scene to a plain initial state, with every check that needs more than the scene's
//! own numbers: the grains and the bed (`dem`), the flow (`flow`), and the checks (`checks`).
//! No ECS here: the plugins spawn and insert what these return.

pub mod checks;
pub mod dem;
pub mod flow;

pub use dem::*;
