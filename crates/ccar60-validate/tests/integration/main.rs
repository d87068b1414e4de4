//! The integration tests of ccar60-validate, one test binary (`cargo test -p ccar60-validate --test integration`).

mod fit;
mod tolerance;
mod validate;
