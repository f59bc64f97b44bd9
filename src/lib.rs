pub mod contact;
pub mod neighbours;
pub mod scene;
pub mod rng;
pub mod setup;
pub mod contact_forces;
pub mod output;
pub mod integrate;

#[path = "../systems/mod.rs"]
pub mod systems;
pub mod impact;
pub mod bench;
