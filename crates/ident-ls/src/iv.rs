//! Instrumental variables (in progress).
