pub mod contact;
pub mod contact_forces;
pub mod coupling;
pub mod integrate;
pub mod neighbours;
pub mod output;
pub mod rng;
pub mod scene;
pub mod setup;

pub mod analysis;
pub mod analyze;
pub mod bench;
pub mod flow;
pub mod impact;
pub mod plots;
#[path = "../systems/mod.rs"]
pub mod systems;
