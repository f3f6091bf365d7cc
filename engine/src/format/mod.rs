//! Tree file formats.

pub mod json;
