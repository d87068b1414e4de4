//! The integration tests of excitation, one test binary (`cargo test -p excitation --test integration`).

mod multisine;
mod properties;
mod signals;
