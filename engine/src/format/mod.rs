//! Tree file formats.

pub mod btcpp;
pub mod json;
