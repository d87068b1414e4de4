//! Fourier-transform regression (in progress).
