//! theory: under construction.
