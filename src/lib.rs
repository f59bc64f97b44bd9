pub mod contact;
pub mod neighbours;
pub mod scene;
