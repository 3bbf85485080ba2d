//! dakota: under construction.
