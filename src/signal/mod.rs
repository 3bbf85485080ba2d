//! signal: under construction.
