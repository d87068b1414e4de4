//! The integration tests of aero-model, one test binary (`cargo test -p aero-model --test integration`).

mod atmosphere;
mod fastmath;
mod matrix;
mod model;
mod modes;
mod sensors;
