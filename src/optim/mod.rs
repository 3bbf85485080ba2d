//! optim: under construction.
