//! The integration tests of fcs-law, one test binary (`cargo test -p fcs-law --test integration`).

mod actuator;
mod closed_loop;
