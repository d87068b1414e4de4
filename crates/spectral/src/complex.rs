//! Complex arithmetic on [`num_complex::Complex64`] where this crate's results depend on the
//! exact formula.
//!
//! `num-complex` divides by `(a conj(b)) / |b|^2`; the frequency responses divide by Smith's
//! algorithm (Smith 1962, *Algorithm 116: Complex division*, CACM 5(8)), which does not
//! overflow for large parts, so [`div`] keeps it. `e^{i phi}` is built from `sin_cos` in
//! [`cis`]. The modulus is [`Complex64::norm`] (`hypot`), the argument [`Complex64::arg`]
//! (`atan2`), as before.

pub use num_complex::Complex64;

/// `e^{i phi}`.
#[inline]
pub(crate) fn cis(phi: f64) -> Complex64 {
    let (s, c) = phi.sin_cos();
    Complex64::new(c, s)
}

/// A real number.
#[inline]
pub(crate) const fn real(re: f64) -> Complex64 {
    Complex64::new(re, 0.0)
}

/// `z / w` by Smith's algorithm.
#[inline]
pub(crate) fn div(z: Complex64, w: Complex64) -> Complex64 {
    if w.re.abs() >= w.im.abs() {
        let r = w.im / w.re;
        let d = w.re + w.im * r;
        Complex64::new((z.re + z.im * r) / d, (z.im - z.re * r) / d)
    } else {
        let r = w.re / w.im;
        let d = w.re * r + w.im;
        Complex64::new((z.re * r + z.im) / d, (z.im * r - z.re) / d)
    }
}

/// `G(i omega)` per grid point as serde writes it: each value a `{ "re": .., "im": .. }` map
/// (the form of the crate's own complex type before `num-complex`).
#[cfg(feature = "serde")]
pub(crate) fn serialize_states<S, const N: usize>(
    states: &[[Complex64; N]],
    s: S,
) -> Result<S::Ok, S::Error>
where
    S: serde::Serializer,
{
    use serde::ser::{SerializeSeq, SerializeStruct, SerializeTuple};
    struct Z(Complex64);
    impl serde::Serialize for Z {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut st = s.serialize_struct("Complex", 2)?;
            st.serialize_field("re", &self.0.re)?;
            st.serialize_field("im", &self.0.im)?;
            st.end()
        }
    }
    struct Row<'a, const N: usize>(&'a [Complex64; N]);
    impl<const N: usize> serde::Serialize for Row<'_, N> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut t = s.serialize_tuple(N)?;
            for z in self.0 {
                t.serialize_element(&Z(*z))?;
            }
            t.end()
        }
    }
    let mut seq = s.serialize_seq(Some(states.len()))?;
    for row in states {
        seq.serialize_element(&Row(row))?;
    }
    seq.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smith_division_inverts_multiplication() {
        let a = Complex64::new(1.5, -2.25);
        for b in [
            Complex64::new(0.3, 7.0),
            Complex64::new(-4.0, 0.01),
            Complex64::new(1e-3, -1e3),
        ] {
            let q = div(a * b, b);
            assert!((q - a).norm() < 1e-12 * a.norm());
        }
        assert!((cis(0.7).norm() - 1.0).abs() < 1e-15);
        assert!((cis(0.7).arg() - 0.7).abs() < 1e-15);
        assert_eq!(real(2.5), Complex64::new(2.5, 0.0));
    }
}
