//! The cells. Each module holds one world, its configuration and its behaviours.

pub mod conveyor;
pub mod forging;
pub mod lamp;
pub mod lamp_designs;
pub mod nut_bolt;
pub mod pouring;
pub mod screwing;
pub mod screwing_designs;
