//! dakota: under construction.
pub mod deck;
