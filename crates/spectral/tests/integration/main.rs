//! The integration tests of spectral, one test binary (`cargo test -p spectral --test integration`).

mod accuracy;
mod compare;
mod design;
mod response;
mod spectrum;
