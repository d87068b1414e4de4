//! Lag sums of the coloured-residual correction by FFT: the residual autocovariance at every
//! lag up to a cap ([`lagged_products`]), and the quadratic forms of columns with a symmetric
//! lag kernel ([`quadratic_forms`]), each in O(N log N) instead of O(N L). Both work within
//! segments (manoeuvres): no lag crosses a boundary. These are the kernels under the
//! coloured-residual standard errors of every estimator (Morelli 1999); they are public so
//! that they can be tested and used alone.
//!
//! Their multi-output forms serve output error (Morelli & Klein 1997, applied to the whitened
//! output sensitivities): the residual cross-covariances `C(l)[i][j] = sum_t e_i[t] e_j[t+l]`
//! of several channels ([`lagged_cross_products`]), and the quadratic forms
//! `M[a][b] = sum_i sum_j sum_t sum_s g_(i,a)[t] K_ij(s - t) g_(j,b)[s]` with the matrix
//! kernel `K(d) = C(d)` for `d >= 0` and `K(d) = C(-d)'` for `d < 0` ([`cross_quadratic_forms`]).
//! The kernel is not symmetric in `d`, so its transform is complex:
//! `M[a][b] = (1/n) sum_f Re(sum_ij K_ij(f) G_(i,a)(f) conj(G_(j,b)(f)))` over the full
//! spectrum of a circular layout on `n >= len + L` points.

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::{Arc, LazyLock, Mutex};

/// Lag sums of one series shorter than this are summed directly (exact and cheaper).
pub(crate) const DIRECT_MAX_LAG: usize = 48;
/// The quadratic forms of [`quadratic_forms`] are summed directly below this many lags: each
/// lag costs two passes over every column there, against a fixed number of transforms by FFT
/// (measured crossover on a 5000-sample, 5-column problem: about 12 lags).
const FORMS_DIRECT_MAX_LAG: usize = 12;

fn fft_len(n: usize) -> usize {
    n.next_power_of_two().max(16)
}

/// A segment whose lag sum would need one transform longer than this is summed in blocks
/// ([`LagSumForm::Blocks`]). One long transform leaves the caches and its time per sample
/// grows with the record; blocks of 8192 points stay in them. Measured at the cap of 1000
/// lags (`cargo bench -p aeroid-bench --features bench --bench lag_sums`, issue 19): at
/// 15 000 samples (a 16 384-point transform) the one transform is 2.6 times faster for the
/// products and 2.1 times for five columns' forms; at 30 000 (32 768 points) the blocks are
/// 2.2 and 1.4 times faster, at 1e6 samples 3.5 and 2.3 times. Segments up to about 15 000
/// samples (the paper's 50 s manoeuvres at 100 Hz, ATTAS) keep the one-transform sums bit
/// for bit.
pub const WHOLE_MAX_TRANSFORM: usize = 1 << 14;

/// [`WHOLE_MAX_TRANSFORM`] of output error's multi-output sums ([`lagged_cross_products`],
/// [`cross_quadratic_forms`]), whose one transform is shared by more products: at the cap
/// of 1000 lags (three channels; two channels' sensitivities to three parameters; `--bench
/// lag_sums`) the one transform is 1.1 and 1.5 times faster at 30 000 samples, the blocks 1.7
/// and 1.4 times faster at 120 000 and 5.1 and 2.4 times at 1e6. The limit sits between, at
/// 2^16 points (about 64 000 samples).
pub const CROSS_WHOLE_MAX_TRANSFORM: usize = 1 << 16;

/// The shortest transform of the blocked form (at the cap of 1000 lags a block of 8192
/// points carries 6192 new samples for the forms, 7192 for the products).
const BLOCK_MIN_TRANSFORM: usize = 1 << 13;

/// How the lag sums of one segment are computed (the results agree to rounding).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LagSumForm {
    /// One transform per segment up to [`WHOLE_MAX_TRANSFORM`] points, blocks beyond
    /// (what [`lagged_products`] and [`quadratic_forms`] do; for the multi-output sums
    /// [`CROSS_WHOLE_MAX_TRANSFORM`]).
    Auto,
    /// One transform per segment, of any length.
    Whole,
    /// Overlap-save blocks of this transform length (a power of two; it must exceed
    /// `2 L` for the forms and `L` for the products, `L` the lags).
    Blocks(usize),
}

impl LagSumForm {
    /// `Some(transform length)` when a segment whose whole transform would have `whole`
    /// points is summed in blocks (`Auto`: beyond `limit` points).
    fn blocks(self, whole: usize, lags: usize, limit: usize) -> Option<usize> {
        match self {
            LagSumForm::Auto if whole > limit => Some(block_len(lags)),
            LagSumForm::Blocks(n) => Some(n),
            _ => None,
        }
    }
}

/// The transform length of the blocked forms for `lags` lags: four times the lags or more (so
/// that at least half of every transform is new samples), at least [`BLOCK_MIN_TRANSFORM`].
fn block_len(lags: usize) -> usize {
    (4 * (lags + 1))
        .next_power_of_two()
        .max(BLOCK_MIN_TRANSFORM)
}

/// One planner for the process: a plan depends only on the length (and the CPU), so sharing
/// it changes no result, and planning (twiddles, radix choice) is paid once per length instead
/// of once per call or per thread. The lock is held only to look a plan up.
static PLANNER: LazyLock<Mutex<RealFftPlanner<f64>>> =
    LazyLock::new(|| Mutex::new(RealFftPlanner::new()));

fn planner() -> std::sync::MutexGuard<'static, RealFftPlanner<f64>> {
    // a panic while planning leaves the cache as it was: usable
    crate::lock_cache(&PLANNER)
}

/// `n` complex zeros: a transform's spectrum, input or scratch buffer. realfft's
/// `make_output_vec` and the like make the same zeros element by element; collected from
/// `repeat_n` they are one `memset` (issue 19).
fn zero_bins(n: usize) -> Vec<Complex<f64>> {
    std::iter::repeat_n(Complex::new(0.0, 0.0), n).collect()
}

fn forward_plan(n: usize) -> Arc<dyn RealToComplex<f64>> {
    planner().plan_fft_forward(n)
}

fn inverse_plan(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    planner().plan_fft_inverse(n)
}

thread_local! {
    /// The column spectra of the open [`with_column_spectra_cache`] scope on this thread.
    static SPECTRA: RefCell<Option<Vec<CachedSpectrum>>> = const { RefCell::new(None) };
}

/// One column's zero-padded transform, kept with the values it was computed from.
struct CachedSpectrum {
    values: Vec<f64>,
    n: usize,
    spectrum: Rc<[Complex<f64>]>,
}

/// Runs `f` with a cache of the column transforms of [`quadratic_forms`] open on this thread:
/// a column (compared by its bits, over the segment) that an earlier call in the scope
/// transformed at the same length is not transformed again. The equations of one model share
/// most regressors (Table 1's X, Z and M use 4, 5 and 5 of the same 5 columns), and their
/// transforms were about a third of the coloured-residual work (issue 19). A cached transform
/// is the one the call would compute (the same plan on the same input), so the cache changes
/// no result, only the work. Scopes nest (the inner one is separate); the cache is dropped at
/// the end of the scope, on a panic as well.
pub fn with_column_spectra_cache<R>(f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Vec<CachedSpectrum>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let outer = self.0.take();
            SPECTRA.with(|c| *c.borrow_mut() = outer);
        }
    }
    let outer = SPECTRA.with(|c| c.borrow_mut().replace(Vec::new()));
    let _restore = Restore(outer);
    f()
}

/// The zero-padded forward transform of `values` on `buf.len()` points, from the open cache
/// when it holds the same values at that length; `None` when the transform fails.
fn column_spectrum(
    values: &[f64],
    fwd: &dyn RealToComplex<f64>,
    buf: &mut [f64],
    scratch: &mut [Complex<f64>],
) -> Option<Rc<[Complex<f64>]>> {
    let n = buf.len();
    let same = |c: &CachedSpectrum| {
        c.n == n
            && c.values.len() == values.len()
            && c.values
                .iter()
                .zip(values)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    };
    let hit = SPECTRA.with(|c| {
        c.borrow()
            .as_ref()
            .and_then(|v| v.iter().find(|e| same(e)).map(|e| e.spectrum.clone()))
    });
    if hit.is_some() {
        return hit;
    }
    buf[..values.len()].copy_from_slice(values);
    buf[values.len()..].iter_mut().for_each(|v| *v = 0.0);
    // Made in place in the shared slice (a `Vec` turned into an `Rc<[_]>` is copied), from
    // the zeros of `zero_bins`.
    let mut spectrum: Rc<[Complex<f64>]> =
        std::iter::repeat_n(Complex::new(0.0, 0.0), fwd.complex_len()).collect();
    let out = Rc::get_mut(&mut spectrum).expect("a slice just made has no other owner");
    fwd.process_with_scratch(buf, out, scratch).ok()?;
    SPECTRA.with(|c| {
        if let Some(v) = c.borrow_mut().as_mut() {
            v.push(CachedSpectrum {
                values: values.to_vec(),
                n,
                spectrum: spectrum.clone(),
            });
        }
    });
    Some(spectrum)
}

/// `sum over segments of sum_t v[t] v[t+k]` for the lags `k` of `lags`, each sum directly:
/// per segment the crate's `dot(&seg[..len - k], &seg[k..])` (four accumulators over chunks
/// of four, the lanes added pairwise, then the remainder), the segments added in order. Eight
/// lags at a time share one pass over a segment; every sum has the bits of its own dot. The
/// short lags of the residual autocovariance are these.
///
/// ```
/// use ident_ls::lagsum::direct_lag_products;
/// let v = [1.0, 2.0, 3.0, 4.0, 5.0];
/// // segments [2, 3]: lag 1 is 1*2 + (3*4 + 4*5)
/// assert_eq!(direct_lag_products(&v, &[2, 3], 0..3), vec![55.0, 34.0, 15.0]);
/// ```
pub fn direct_lag_products(
    v: &[f64],
    segments: &[usize],
    lags: std::ops::Range<usize>,
) -> Vec<f64> {
    const G: usize = 8;
    let mut sums = vec![0.0; lags.len()];
    let mut start = 0;
    for &len in segments {
        let seg = &v[start..start + len];
        start += len;
        let mut k0 = lags.start;
        while k0 < lags.end {
            let out = &mut sums[k0 - lags.start..];
            if lags.end - k0 >= G && len >= k0 + G {
                for (s, d) in out.iter_mut().zip(lag_dots::<G>(seg, k0)) {
                    *s += d;
                }
                k0 += G;
            } else {
                if len > k0 {
                    out[0] += crate::solve::dot(&seg[..len - k0], &seg[k0..]);
                }
                k0 += 1;
            }
        }
    }
    sums
}

/// `dot(&seg[..len - k], &seg[k..])` for the `G` lags `k = k0..k0 + G` in one pass over the
/// segment (`len >= k0 + G`). Each lag keeps the four accumulators of the crate's `dot` and
/// its order (the chunks of four in turn, the lanes added pairwise, then the remainder), so
/// every result is that dot's to the bit; the lags share the loads of the segment, which is
/// read once instead of `G` times.
fn lag_dots<const G: usize>(seg: &[f64], k0: usize) -> [f64; G] {
    let len = seg.len();
    debug_assert!(len >= k0 + G);
    // chunks of four of lag k0 + g: (len - k0 - g) / 4; the last lag has the fewest
    let chunks = |g: usize| (len - k0 - g) / 4;
    let common = chunks(G - 1);
    let mut acc = [[0.0f64; 4]; G];
    for i in 0..common {
        let t = 4 * i;
        let x = &seg[t..t + 4];
        let w = &seg[t + k0..t + k0 + G + 3];
        for (g, a) in acc.iter_mut().enumerate() {
            let y = &w[g..g + 4];
            a[0] += x[0] * y[0];
            a[1] += x[1] * y[1];
            a[2] += x[2] * y[2];
            a[3] += x[3] * y[3];
        }
    }
    let mut out = [0.0f64; G];
    for (g, (o, a)) in out.iter_mut().zip(acc.iter_mut()).enumerate() {
        let k = k0 + g;
        for i in common..chunks(g) {
            let t = 4 * i;
            for j in 0..4 {
                a[j] += seg[t + j] * seg[t + j + k];
            }
        }
        let mut s = (a[0] + a[1]) + (a[2] + a[3]);
        for t in 4 * chunks(g)..len - k {
            s += seg[t] * seg[t + k];
        }
        *o = s;
    }
    out
}

/// `sum over segments of sum_t v[t] v[t+k]`, for k = 0..=cap (unnormalised).
pub fn lagged_products(v: &[f64], segments: &[usize], cap: usize) -> Vec<f64> {
    lagged_products_with(v, segments, cap, LagSumForm::Auto)
}

/// [`lagged_products`] in the given form.
///
/// In blocks of `n` points, block `j` holds the samples `t0..t0 + B` (`B = n - kmax`) and
/// its extension the samples `t0..t0 + n`, both zero-padded to `n` points (zero past the
/// segment's end). Their circular correlation `IFFT(conj(A_j) E_j)[k] = sum_t a[t] e[t + k]`
/// wraps for no `k <= kmax`, so it is the block's share of every lag; the product spectra of
/// all blocks are summed and inverted once. Two forward transforms per block, in cache
/// whatever the record's length.
///
/// # Panics
///
/// With [`LagSumForm::Blocks`] of a length that is not a power of two above the lags.
///
/// ```
/// use ident_ls::lagsum::{lagged_products, lagged_products_with, LagSumForm};
/// let v: Vec<f64> = (0..3000).map(|t| ((t * 37 % 101) as f64 - 50.0) / 50.0).collect();
/// let whole = lagged_products_with(&v, &[3000], 100, LagSumForm::Whole);
/// let blocks = lagged_products_with(&v, &[3000], 100, LagSumForm::Blocks(512));
/// for (a, b) in whole.iter().zip(&blocks) {
///     assert!((a - b).abs() <= 1e-12 * whole[0]);
/// }
/// assert_eq!(lagged_products(&v, &[3000], 100), whole); // short records: one transform
/// ```
pub fn lagged_products_with(
    v: &[f64],
    segments: &[usize],
    cap: usize,
    form: LagSumForm,
) -> Vec<f64> {
    let mut out = vec![0.0; cap + 1];
    let mut start = 0;
    for &len in segments {
        let seg = &v[start..start + len];
        start += len;
        let kmax = cap.min(len.saturating_sub(1));
        if kmax < DIRECT_MAX_LAG {
            for (k, o) in out.iter_mut().enumerate().take(kmax + 1) {
                *o += crate::solve::dot(&seg[..len - k], &seg[k..]);
            }
            continue;
        }
        let n = fft_len(len + kmax + 1);
        if let Some(nb) = form.blocks(n, kmax, WHOLE_MAX_TRANSFORM) {
            products_in_blocks(seg, kmax, nb, &mut out);
            continue;
        }
        let fwd = forward_plan(n);
        let inv = inverse_plan(n);
        let mut buf = vec![0.0; n];
        buf[..len].copy_from_slice(seg);
        let mut spec = zero_bins(fwd.complex_len());
        if fwd.process(&mut buf, &mut spec).is_err() {
            continue;
        }
        for z in spec.iter_mut() {
            *z = Complex::new(z.norm_sqr(), 0.0);
        }
        let mut r = inv.make_output_vec();
        if inv.process(&mut spec, &mut r).is_err() {
            continue;
        }
        let scale = 1.0 / n as f64;
        for k in 0..=kmax {
            out[k] += r[k] * scale;
        }
    }
    out
}

/// The quadratic forms `M[a][c] = sum_t sum_s h_a[t] acov[|t - s|] h_c[s]` over `|t - s| <= L`
/// within each segment (no lag crosses a boundary), `L = acov.len() - 1`, for the columns
/// `cols` (each of the segments' total length). Returned row-major, `p x p`, symmetric.
///
/// Short kernels are summed directly. Long ones go through the frequency domain: with the
/// kernel laid out circularly on `n >= len + L` points, the circular convolution equals the
/// truncated lag sum at every sample of the segment, and by Parseval
/// `M[a][c] = (1/n) sum_f Re(H_a(f) conj(H_c(f))) K(f)` with `K` real (the kernel is
/// symmetric). That is `p + 1` forward transforms per segment and no inverse one.
pub fn quadratic_forms<C: AsRef<[f64]>>(cols: &[C], acov: &[f64], segments: &[usize]) -> Vec<f64> {
    quadratic_forms_with(cols, acov, segments, LagSumForm::Auto)
}

/// [`quadratic_forms`] in the given form.
///
/// In blocks of `n` points (overlap-save), each block of `B = n - 2 L` samples is convolved
/// with the kernel from the block and its `L` samples either side (zero beyond the segment):
/// with that window at the start of `n` points, the circular convolution does not wrap at the
/// block's own samples, so there it is the truncated lag sum `g_c[t] = sum_s acov[|t - s|]
/// h_c[s]`; then `M[a][c] += sum_t h_a[t] g_c[t]` over the block. A forward and an inverse
/// transform per column and block, and `p^2 B` products; the block's `p x p` share is
/// symmetrised before it is added.
///
/// # Panics
///
/// With [`LagSumForm::Blocks`] of a length that is not a power of two above twice the lags.
///
/// ```
/// use ident_ls::lagsum::{quadratic_forms_with, LagSumForm};
/// let cols: Vec<Vec<f64>> = (0..2)
///     .map(|j| (0..2000).map(|t| (((t + 7 * j) * 37 % 101) as f64 - 50.0) / 50.0).collect())
///     .collect();
/// let acov: Vec<f64> = (0..60).map(|k| (-(k as f64) / 15.0).exp()).collect();
/// let whole = quadratic_forms_with(&cols, &acov, &[2000], LagSumForm::Whole);
/// let blocks = quadratic_forms_with(&cols, &acov, &[2000], LagSumForm::Blocks(256));
/// for (a, b) in whole.iter().zip(&blocks) {
///     assert!((a - b).abs() <= 1e-12 * whole[0]);
/// }
/// ```
pub fn quadratic_forms_with<C: AsRef<[f64]>>(
    cols: &[C],
    acov: &[f64],
    segments: &[usize],
    form: LagSumForm,
) -> Vec<f64> {
    let p = cols.len();
    let l = acov.len().saturating_sub(1);
    let mut mid = vec![0.0; p * p];
    // the pairs of columns `a <= c` whose transforms' weighted cross sums make `mid`
    let pairs: Vec<(usize, usize)> = (0..p).flat_map(|a| (a..p).map(move |c| (a, c))).collect();
    let longest = segments.iter().copied().max().unwrap_or(0);
    let mut g = vec![0.0; longest];
    let mut start = 0;
    for &len in segments {
        let range = start..start + len;
        start += len;
        let lk = l.min(len.saturating_sub(1));
        if lk < FORMS_DIRECT_MAX_LAG {
            let g = &mut g[..len];
            for c in 0..p {
                let h = &cols[c].as_ref()[range.clone()];
                let r0 = acov[0];
                g.iter_mut().zip(h).for_each(|(gi, hi)| *gi = r0 * hi);
                for (k, &rk) in acov.iter().enumerate().take(lk + 1).skip(1) {
                    g[k..]
                        .iter_mut()
                        .zip(&h[..len - k])
                        .for_each(|(gi, hi)| *gi += rk * hi);
                    g[..len - k]
                        .iter_mut()
                        .zip(&h[k..])
                        .for_each(|(gi, hi)| *gi += rk * hi);
                }
                for a in 0..p {
                    mid[a * p + c] += crate::solve::dot(&cols[a].as_ref()[range.clone()], g);
                }
            }
            continue;
        }
        let n = fft_len(len + lk);
        if let Some(nb) = form.blocks(n, lk, WHOLE_MAX_TRANSFORM) {
            forms_in_blocks(cols, range, &acov[..=lk], nb, &mut mid);
            continue;
        }
        let fwd = forward_plan(n);
        let mut buf = vec![0.0; n];
        buf[0] = acov[0];
        for k in 1..=lk {
            buf[k] = acov[k];
            buf[n - k] = acov[k];
        }
        let mut kern = zero_bins(fwd.complex_len());
        let mut scratch = zero_bins(fwd.get_scratch_len());
        if fwd
            .process_with_scratch(&mut buf, &mut kern, &mut scratch)
            .is_err()
        {
            continue;
        }
        let bins = kern.len();
        let Some(spectra) = (0..p)
            .map(|c| {
                column_spectrum(
                    &cols[c].as_ref()[range.clone()],
                    &*fwd,
                    &mut buf,
                    &mut scratch,
                )
            })
            .collect::<Option<Vec<Rc<[Complex<f64>]>>>>()
        else {
            continue;
        };
        // Bins 0 and n/2 appear once in the full spectrum, the others twice (conjugate pairs).
        // The weight (1 or 2, a power of two) is folded into the kernel: `(w c) k` and
        // `c (w k)` are the same double.
        let weighted: Vec<f64> = kern
            .iter()
            .enumerate()
            .map(|(f, k)| {
                if f == 0 || 2 * f == n {
                    k.re
                } else {
                    2.0 * k.re
                }
            })
            .collect();
        let scale = 1.0 / n as f64;
        // Four pairs at once, each with its own accumulator summed in bin order (the sums of
        // one pair at a time, with the additions of four independent chains interleaved
        // instead of waiting on one).
        let spec = |c: usize| &spectra[c][..bins];
        for block in pairs.chunks(4) {
            let acc: [f64; 4] = match *block {
                [p0, p1, p2, p3] => weighted_cross_sums::<4>(
                    [spec(p0.0), spec(p1.0), spec(p2.0), spec(p3.0)],
                    [spec(p0.1), spec(p1.1), spec(p2.1), spec(p3.1)],
                    &weighted,
                ),
                [p0, p1, p2] => {
                    let [x, y, z] = weighted_cross_sums::<3>(
                        [spec(p0.0), spec(p1.0), spec(p2.0)],
                        [spec(p0.1), spec(p1.1), spec(p2.1)],
                        &weighted,
                    );
                    [x, y, z, 0.0]
                }
                [p0, p1] => {
                    let [x, y] = weighted_cross_sums::<2>(
                        [spec(p0.0), spec(p1.0)],
                        [spec(p0.1), spec(p1.1)],
                        &weighted,
                    );
                    [x, y, 0.0, 0.0]
                }
                [p0] => {
                    let [x] = weighted_cross_sums::<1>([spec(p0.0)], [spec(p0.1)], &weighted);
                    [x, 0.0, 0.0, 0.0]
                }
                _ => unreachable!("chunks of one to four pairs"),
            };
            for (&(a, c), &v) in block.iter().zip(&acc) {
                mid[a * p + c] += v * scale;
                if c != a {
                    mid[c * p + a] += v * scale;
                }
            }
        }
    }
    mid
}

/// The forward transform of `values` placed at `at` in `buf.len()` points, zero elsewhere,
/// into `out`; `false` when the transform fails.
fn padded_forward(
    fwd: &dyn RealToComplex<f64>,
    values: &[f64],
    at: usize,
    buf: &mut [f64],
    out: &mut [Complex<f64>],
    scratch: &mut [Complex<f64>],
) -> bool {
    buf[..at].iter_mut().for_each(|v| *v = 0.0);
    buf[at..at + values.len()].copy_from_slice(values);
    buf[at + values.len()..].iter_mut().for_each(|v| *v = 0.0);
    fwd.process_with_scratch(buf, out, scratch).is_ok()
}

/// One segment's lag products in blocks of `n` points (see [`lagged_products_with`]), added
/// to `out[..=kmax]`. A failed transform leaves `out` as it was (as the whole form does).
fn products_in_blocks(seg: &[f64], kmax: usize, n: usize, out: &mut [f64]) {
    assert!(
        n.is_power_of_two() && n > kmax,
        "blocked lag products need a power-of-two transform longer than the {kmax} lags, got {n}"
    );
    let len = seg.len();
    let step = n - kmax;
    let fwd = forward_plan(n);
    let inv = inverse_plan(n);
    let mut buf = vec![0.0; n];
    let mut scratch = zero_bins(fwd.get_scratch_len());
    let mut a = zero_bins(fwd.complex_len());
    let mut e = zero_bins(fwd.complex_len());
    let mut sum = vec![Complex::new(0.0, 0.0); a.len()];
    let mut t0 = 0;
    while t0 < len {
        let b = step.min(len - t0);
        let w = n.min(len - t0);
        if !padded_forward(&*fwd, &seg[t0..t0 + b], 0, &mut buf, &mut a, &mut scratch)
            || !padded_forward(&*fwd, &seg[t0..t0 + w], 0, &mut buf, &mut e, &mut scratch)
        {
            return;
        }
        for ((s, a), e) in sum.iter_mut().zip(&a).zip(&e) {
            *s += a.conj() * e;
        }
        t0 += step;
    }
    // the DC and Nyquist bins of a real correlation are real
    let bins = sum.len();
    sum[0].im = 0.0;
    sum[bins - 1].im = 0.0;
    let mut r = inv.make_output_vec();
    let mut iscratch = zero_bins(inv.get_scratch_len());
    if inv
        .process_with_scratch(&mut sum, &mut r, &mut iscratch)
        .is_err()
    {
        return;
    }
    let scale = 1.0 / n as f64;
    for (o, rk) in out.iter_mut().zip(&r).take(kmax + 1) {
        *o += rk * scale;
    }
}

/// One segment's quadratic forms in overlap-save blocks of `n` points (see
/// [`quadratic_forms_with`]), added to `mid`; `kernel` is `acov[..=L]`. A failed transform
/// leaves `mid` as it was (as the one-transform form does).
fn forms_in_blocks<C: AsRef<[f64]>>(
    cols: &[C],
    range: std::ops::Range<usize>,
    kernel: &[f64],
    n: usize,
    mid: &mut [f64],
) {
    let p = cols.len();
    let lk = kernel.len() - 1;
    assert!(
        n.is_power_of_two() && n > 2 * lk,
        "blocked quadratic forms need a power-of-two transform longer than twice the {lk} lags, got {n}"
    );
    let (s0, len) = (range.start, range.len());
    let step = n - 2 * lk;
    let fwd = forward_plan(n);
    let inv = inverse_plan(n);
    let mut buf = vec![0.0; n];
    let mut scratch = zero_bins(fwd.get_scratch_len());
    let mut iscratch = zero_bins(inv.get_scratch_len());
    let mut spec = zero_bins(fwd.complex_len());
    let mut out = inv.make_output_vec();
    // The kernel laid out circularly; its spectrum is real (the kernel is symmetric).
    buf[0] = kernel[0];
    for k in 1..=lk {
        buf[k] = kernel[k];
        buf[n - k] = kernel[k];
    }
    if fwd
        .process_with_scratch(&mut buf, &mut spec, &mut scratch)
        .is_err()
    {
        return;
    }
    let kern: Vec<f64> = spec.iter().map(|z| z.re).collect();
    let bins = kern.len();
    let scale = 1.0 / n as f64;
    let mut g = vec![0.0; p * step];
    let mut local = vec![0.0; p * p];
    // the segment's share, added to `mid` once every transform has succeeded
    let mut share = vec![0.0; p * p];
    let mut t0 = 0;
    while t0 < len {
        let b = step.min(len - t0);
        // the window: samples t0 - lk .. t0 + b + lk of the segment, local index
        // i = sample - (t0 - lk)
        let lo = t0.saturating_sub(lk);
        let hi = (t0 + b + lk).min(len);
        let off = lo + lk - t0;
        for c in 0..p {
            let window = &cols[c].as_ref()[s0 + lo..s0 + hi];
            if !padded_forward(&*fwd, window, off, &mut buf, &mut spec, &mut scratch) {
                return;
            }
            for (z, k) in spec.iter_mut().zip(&kern) {
                *z *= *k;
            }
            spec[0].im = 0.0;
            spec[bins - 1].im = 0.0;
            if inv
                .process_with_scratch(&mut spec, &mut out, &mut iscratch)
                .is_err()
            {
                return;
            }
            g[c * step..c * step + b]
                .iter_mut()
                .zip(&out[lk..lk + b])
                .for_each(|(gi, oi)| *gi = oi * scale);
        }
        for a in 0..p {
            let ha = &cols[a].as_ref()[s0 + t0..s0 + t0 + b];
            for c in 0..p {
                local[a * p + c] = crate::solve::dot(ha, &g[c * step..c * step + b]);
            }
        }
        for a in 0..p {
            for c in a..p {
                let v = 0.5 * (local[a * p + c] + local[c * p + a]);
                share[a * p + c] += v;
                if c != a {
                    share[c * p + a] += v;
                }
            }
        }
        t0 += step;
    }
    mid.iter_mut().zip(&share).for_each(|(m, v)| *m += v);
}

/// `sum_f Re(a_f conj(c_f)) w_f` for `W` pairs `(a[j], c[j])` at once, each summed in bin
/// order.
#[inline(always)]
fn weighted_cross_sums<const W: usize>(
    a: [&[Complex<f64>]; W],
    c: [&[Complex<f64>]; W],
    w: &[f64],
) -> [f64; W] {
    let mut acc = [0.0f64; W];
    // Every slice cut to the bins first, so that the loop below has no bounds checks (the
    // same operations in the same order).
    let n = w.len();
    let a = a.map(|s| &s[..n]);
    let c = c.map(|s| &s[..n]);
    for f in 0..n {
        let wf = w[f];
        for j in 0..W {
            let (h, g) = (a[j][f], c[j][f]);
            let cross = h.re * g.re + h.im * g.im;
            acc[j] += cross * wf;
        }
    }
    acc
}

/// Cross lag products of several channels (each of the segments' total length):
/// `out[l][i * nx + j] = sum over segments of sum_t ch_i[t] ch_j[t + l]`, l = 0..=cap
/// (unnormalised; `nx = channels.len()`). Lags shorter than the direct limit in every segment
/// are summed directly; otherwise each segment goes through one forward transform per channel
/// and one inverse transform per channel pair (`conj(E_i) E_j` holds `C_ij` at the positive
/// lags and `C_ji` at the negative ones). A segment past [`CROSS_WHOLE_MAX_TRANSFORM`] goes
/// in blocks ([`lagged_cross_products_with`]).
pub fn lagged_cross_products(
    channels: &[Vec<f64>],
    segments: &[usize],
    cap: usize,
) -> Vec<Vec<f64>> {
    lagged_cross_products_with(channels, segments, cap, LagSumForm::Auto)
}

/// [`lagged_cross_products`] in the given form. In blocks of `n` points, as
/// [`lagged_products_with`]: block `j` of channel `i` (`n - kmax` samples) and the window of
/// `n` samples from the block's start of channel `j'`, both zero-padded; the product spectra
/// `conj(A_i) E_j'` of every ordered pair are summed over the blocks and inverted once each.
///
/// # Panics
///
/// With [`LagSumForm::Blocks`] of a length that is not a power of two above the lags.
pub fn lagged_cross_products_with(
    channels: &[Vec<f64>],
    segments: &[usize],
    cap: usize,
    form: LagSumForm,
) -> Vec<Vec<f64>> {
    let nx = channels.len();
    let mut out = vec![vec![0.0; nx * nx]; cap + 1];
    let mut start = 0;
    for &len in segments {
        let range = start..start + len;
        start += len;
        let kmax = cap.min(len.saturating_sub(1));
        if len == 0 {
            continue;
        }
        if kmax < DIRECT_MAX_LAG {
            for (l, c) in out.iter_mut().enumerate().take(kmax + 1) {
                for t in 0..len - l {
                    for i in 0..nx {
                        let a = channels[i][range.start + t];
                        for j in 0..nx {
                            c[i * nx + j] += a * channels[j][range.start + t + l];
                        }
                    }
                }
            }
            continue;
        }
        let n = fft_len(len + kmax + 1);
        if let Some(nb) = form.blocks(n, kmax, CROSS_WHOLE_MAX_TRANSFORM) {
            cross_products_in_blocks(channels, range, kmax, nb, &mut out);
            continue;
        }
        let fwd = forward_plan(n);
        let inv = inverse_plan(n);
        let mut buf = vec![0.0; n];
        let mut scratch = zero_bins(fwd.get_scratch_len());
        let bins = n / 2 + 1;
        let mut spectra = vec![Complex::new(0.0, 0.0); nx * bins];
        let mut failed = false;
        for (i, spec) in spectra.chunks_exact_mut(bins).enumerate() {
            buf[..len].copy_from_slice(&channels[i][range.clone()]);
            buf[len..].iter_mut().for_each(|v| *v = 0.0);
            failed |= fwd
                .process_with_scratch(&mut buf, spec, &mut scratch)
                .is_err();
        }
        if failed {
            continue;
        }
        let mut prod = zero_bins(inv.complex_len());
        let mut r = inv.make_output_vec();
        let mut iscratch = zero_bins(inv.get_scratch_len());
        let scale = 1.0 / n as f64;
        for i in 0..nx {
            for j in i..nx {
                let (ei, ej) = (
                    &spectra[i * bins..(i + 1) * bins],
                    &spectra[j * bins..(j + 1) * bins],
                );
                for f in 0..bins {
                    prod[f] = ei[f].conj() * ej[f];
                }
                // the DC and Nyquist bins of a real signal's product are real
                prod[0].im = 0.0;
                prod[bins - 1].im = 0.0;
                if inv
                    .process_with_scratch(&mut prod, &mut r, &mut iscratch)
                    .is_err()
                {
                    continue;
                }
                for (l, c) in out.iter_mut().enumerate().take(kmax + 1) {
                    c[i * nx + j] += r[l] * scale;
                    if j != i {
                        // sum_t e_i[t] e_j[t - l] = sum_t e_j[t] e_i[t + l]
                        c[j * nx + i] += r[(n - l) % n] * scale;
                    }
                }
            }
        }
    }
    out
}

/// The multi-output quadratic forms of the module documentation:
/// `M[a][b] = sum_i sum_j sum_t sum_s g[i * np + a][t] K_ij(s - t) g[j * np + b][s]` within
/// each segment, `K(d)[i][j] = kernel[d][i * nx + j]` for `0 <= d <= L` and
/// `K(-d) = K(d)'`, zero beyond `L = kernel.len() - 1`. `cols` holds `nx * np` columns (channel
/// `i`'s sensitivity to parameter `a` at index `i * np + a`), each of the segments' total
/// length; `kernel[d]` is `nx x nx` row-major. Returned row-major, `np x np`, symmetrised.
///
/// `K(-0) = K(0)'` asks for a symmetric `K(0)` (a cross-covariance at lag 0 is); a `K(0)` that
/// is not enters by its symmetric part `(K(0) + K(0)') / 2`, which is what symmetrising `M`
/// makes of it, so that every form below gives the same `M` (the one-transform form sums only
/// `M`'s upper triangle).
///
/// Kernels shorter than the direct limit are summed directly (per sample `t`:
/// `h_t = sum_l K(l) g_(t+l) + K(l)' g_(t-l)`, then `M += g_t' h_t`); longer ones by
/// `nx * np + nx * nx` forward transforms per segment and a sum over the bins; a segment past
/// [`CROSS_WHOLE_MAX_TRANSFORM`] in blocks ([`cross_quadratic_forms_with`]).
pub fn cross_quadratic_forms(
    cols: &[Vec<f64>],
    nx: usize,
    np: usize,
    kernel: &[Vec<f64>],
    segments: &[usize],
) -> Vec<f64> {
    cross_quadratic_forms_with(cols, nx, np, kernel, segments, LagSumForm::Auto)
}

/// [`cross_quadratic_forms`] in the given form. In overlap-save blocks of `n` points, as
/// [`quadratic_forms_with`]: for each block of `B = n - 2 L` samples,
/// `h_(i,b)[t] = sum_j sum_d K_ij(d) g_(j,b)[t + d]` from the window of the block and its `L`
/// samples either side (the spectrum `sum_j conj(K_ij(f)) G_(j,b)(f)` inverted, with `K_ij`
/// laid out circularly), then `M[a][b] += sum_i sum_t g_(i,a)[t] h_(i,b)[t]` over the block.
///
/// # Panics
///
/// With [`LagSumForm::Blocks`] of a length that is not a power of two above twice the lags,
/// and when a kernel matrix has fewer than `nx * nx` entries or `cols` fewer than `nx * np`
/// columns (the shapes above; the crate's callers build them).
pub fn cross_quadratic_forms_with(
    cols: &[Vec<f64>],
    nx: usize,
    np: usize,
    kernel: &[Vec<f64>],
    segments: &[usize],
    form: LagSumForm,
) -> Vec<f64> {
    let mut mid = vec![0.0; np * np];
    if kernel.is_empty() {
        return mid;
    }
    // K(0) by its symmetric part (see above); a symmetric K(0) is used as it is, bit for bit.
    let symmetrised;
    let kernel = match symmetric_part(&kernel[0], nx) {
        Some(k0) => {
            symmetrised = std::iter::once(k0)
                .chain(kernel[1..].iter().cloned())
                .collect::<Vec<_>>();
            &symmetrised[..]
        }
        None => kernel,
    };
    let l = kernel.len() - 1;
    let mut start = 0;
    for &len in segments {
        let s0 = start;
        start += len;
        if len == 0 {
            continue;
        }
        let lk = l.min(len - 1);
        if lk < FORMS_DIRECT_MAX_LAG {
            cross_forms_direct(cols, nx, np, &kernel[..=lk], s0, len, &mut mid);
            continue;
        }
        let n = fft_len(len + lk);
        if let Some(nb) = form.blocks(n, lk, CROSS_WHOLE_MAX_TRANSFORM) {
            cross_forms_in_blocks(cols, nx, np, &kernel[..=lk], s0..s0 + len, nb, &mut mid);
            continue;
        }
        let fwd = forward_plan(n);
        let bins = n / 2 + 1;
        let mut buf = vec![0.0; n];
        let mut scratch = zero_bins(fwd.get_scratch_len());
        let mut failed = false;
        let Some(kern) = matrix_kernel_spectra(&kernel[..=lk], nx, &*fwd, &mut buf, &mut scratch)
        else {
            continue;
        };
        let mut spectra = vec![Complex::new(0.0, 0.0); nx * np * bins];
        for (c, spec) in spectra.chunks_exact_mut(bins).enumerate() {
            buf[..len].copy_from_slice(&cols[c][s0..s0 + len]);
            buf[len..].iter_mut().for_each(|v| *v = 0.0);
            failed |= fwd
                .process_with_scratch(&mut buf, spec, &mut scratch)
                .is_err();
        }
        if failed {
            continue;
        }
        // Bins 0 and n/2 appear once in the full spectrum, the others twice (conjugate pairs,
        // whose terms are complex conjugates of each other).
        let scale = 1.0 / n as f64;
        let mut q = vec![Complex::new(0.0, 0.0); nx * np];
        let mut acc = vec![0.0; np * np];
        for f in 0..bins {
            let w = if f == 0 || 2 * f == n { 1.0 } else { 2.0 };
            // q[i][b] = sum_j K_ij(f) conj(G_(j,b)(f))
            for i in 0..nx {
                for b in 0..np {
                    let mut z = Complex::new(0.0, 0.0);
                    for j in 0..nx {
                        z +=
                            kern[(i * nx + j) * bins + f] * spectra[(j * np + b) * bins + f].conj();
                    }
                    q[i * np + b] = z;
                }
            }
            // M[a][b] += w Re(sum_i G_(i,a)(f) q[i][b]), upper triangle
            for a in 0..np {
                for b in a..np {
                    let mut re = 0.0;
                    for i in 0..nx {
                        let g = spectra[(i * np + a) * bins + f];
                        let z = q[i * np + b];
                        re += g.re * z.re - g.im * z.im;
                    }
                    acc[a * np + b] += w * re;
                }
            }
        }
        for a in 0..np {
            for b in a..np {
                let v = acc[a * np + b] * scale;
                mid[a * np + b] += v;
                if b != a {
                    mid[b * np + a] += v;
                }
            }
        }
    }
    for a in 0..np {
        for b in a + 1..np {
            let m = 0.5 * (mid[a * np + b] + mid[b * np + a]);
            mid[a * np + b] = m;
            mid[b * np + a] = m;
        }
    }
    mid
}

/// `(K + K') / 2` of the row-major `nx x nx` matrix `k`, or `None` when `k` is symmetric
/// (compared by bits, so a NaN entry counts as asymmetric and spreads to its mirror, as it
/// would through the symmetrised `M`).
fn symmetric_part(k: &[f64], nx: usize) -> Option<Vec<f64>> {
    let symmetric =
        (0..nx).all(|i| (i + 1..nx).all(|j| k[i * nx + j].to_bits() == k[j * nx + i].to_bits()));
    if symmetric {
        return None;
    }
    Some(
        (0..nx * nx)
            .map(|e| {
                let (i, j) = (e / nx, e % nx);
                0.5 * (k[i * nx + j] + k[j * nx + i])
            })
            .collect(),
    )
}

/// The spectra of the matrix kernel `K_ij` (`kernel[d]`, `d = 0..=L`, row-major `nx x nx`)
/// laid out circularly on `buf.len()` points: `K_ij(d)` at index `d`, `K_ij(-d) = K_ji(d)` at
/// index `n - d`. Pair `(i, j)` at `(i * nx + j) * bins`; `None` when a transform fails.
fn matrix_kernel_spectra(
    kernel: &[Vec<f64>],
    nx: usize,
    fwd: &dyn RealToComplex<f64>,
    buf: &mut [f64],
    scratch: &mut [Complex<f64>],
) -> Option<Vec<Complex<f64>>> {
    let n = buf.len();
    let bins = n / 2 + 1;
    let lk = kernel.len() - 1;
    let mut kern = vec![Complex::new(0.0, 0.0); nx * nx * bins];
    for i in 0..nx {
        for j in 0..nx {
            buf.iter_mut().for_each(|v| *v = 0.0);
            buf[0] = kernel[0][i * nx + j];
            for d in 1..=lk {
                buf[d] = kernel[d][i * nx + j];
                buf[n - d] = kernel[d][j * nx + i];
            }
            let spec = &mut kern[(i * nx + j) * bins..(i * nx + j + 1) * bins];
            fwd.process_with_scratch(buf, spec, scratch).ok()?;
        }
    }
    Some(kern)
}

/// One segment's cross lag products in blocks of `n` points (see
/// [`lagged_cross_products_with`]), added to `out[..=kmax]`.
fn cross_products_in_blocks(
    channels: &[Vec<f64>],
    range: std::ops::Range<usize>,
    kmax: usize,
    n: usize,
    out: &mut [Vec<f64>],
) {
    assert!(
        n.is_power_of_two() && n > kmax,
        "blocked cross products need a power-of-two transform longer than the {kmax} lags, got {n}"
    );
    let nx = channels.len();
    let (s0, len) = (range.start, range.len());
    let step = n - kmax;
    let fwd = forward_plan(n);
    let inv = inverse_plan(n);
    let bins = n / 2 + 1;
    let mut buf = vec![0.0; n];
    let mut scratch = zero_bins(fwd.get_scratch_len());
    let mut a = vec![Complex::new(0.0, 0.0); nx * bins];
    let mut e = vec![Complex::new(0.0, 0.0); nx * bins];
    // sums[(i * nx + j) * bins + f] = sum over blocks of conj(A_i(f)) E_j(f)
    let mut sums = vec![Complex::new(0.0, 0.0); nx * nx * bins];
    let mut t0 = 0;
    while t0 < len {
        let b = step.min(len - t0);
        let w = n.min(len - t0);
        for i in 0..nx {
            let ch = &channels[i][s0 + t0..];
            let (ai, ei) = (
                &mut a[i * bins..(i + 1) * bins],
                &mut e[i * bins..(i + 1) * bins],
            );
            if !padded_forward(&*fwd, &ch[..b], 0, &mut buf, ai, &mut scratch)
                || !padded_forward(&*fwd, &ch[..w], 0, &mut buf, ei, &mut scratch)
            {
                return;
            }
        }
        for i in 0..nx {
            for j in 0..nx {
                let s = &mut sums[(i * nx + j) * bins..(i * nx + j + 1) * bins];
                let (ai, ej) = (&a[i * bins..(i + 1) * bins], &e[j * bins..(j + 1) * bins]);
                for ((s, ai), ej) in s.iter_mut().zip(ai).zip(ej) {
                    *s += ai.conj() * ej;
                }
            }
        }
        t0 += step;
    }
    let mut r = inv.make_output_vec();
    let mut iscratch = zero_bins(inv.get_scratch_len());
    let scale = 1.0 / n as f64;
    // every pair inverted before any is added, so a failed transform leaves `out` as it was
    let mut share = vec![vec![0.0; nx * nx]; kmax + 1];
    for (ij, s) in sums.chunks_exact_mut(bins).enumerate() {
        // the DC and Nyquist bins of a real correlation are real
        s[0].im = 0.0;
        s[bins - 1].im = 0.0;
        if inv.process_with_scratch(s, &mut r, &mut iscratch).is_err() {
            return;
        }
        for (c, rl) in share.iter_mut().zip(&r) {
            c[ij] = rl * scale;
        }
    }
    for (o, c) in out.iter_mut().zip(&share) {
        o.iter_mut().zip(c).for_each(|(o, v)| *o += v);
    }
}

/// One segment's multi-output quadratic forms in overlap-save blocks of `n` points (see
/// [`cross_quadratic_forms_with`]), added to `mid` (each block's `np x np` share in full; the
/// caller symmetrises). A failed transform leaves `mid` as it was.
fn cross_forms_in_blocks(
    cols: &[Vec<f64>],
    nx: usize,
    np: usize,
    kernel: &[Vec<f64>],
    range: std::ops::Range<usize>,
    n: usize,
    mid: &mut [f64],
) {
    let lk = kernel.len() - 1;
    assert!(
        n.is_power_of_two() && n > 2 * lk,
        "blocked cross forms need a power-of-two transform longer than twice the {lk} lags, got {n}"
    );
    let (s0, len) = (range.start, range.len());
    let step = n - 2 * lk;
    let fwd = forward_plan(n);
    let inv = inverse_plan(n);
    let bins = n / 2 + 1;
    let mut buf = vec![0.0; n];
    let mut scratch = zero_bins(fwd.get_scratch_len());
    let mut iscratch = zero_bins(inv.get_scratch_len());
    // the kernel spectra, conjugated (the correlation's)
    let Some(mut kern) = matrix_kernel_spectra(kernel, nx, &*fwd, &mut buf, &mut scratch) else {
        return;
    };
    kern.iter_mut().for_each(|z| *z = z.conj());
    let scale = 1.0 / n as f64;
    let mut x = vec![Complex::new(0.0, 0.0); nx * np * bins];
    let mut spec = vec![Complex::new(0.0, 0.0); bins];
    let mut out = inv.make_output_vec();
    let mut h = vec![0.0; nx * np * step];
    // the segment's share, added to `mid` once every transform has succeeded
    let mut share = vec![0.0; np * np];
    let mut t0 = 0;
    while t0 < len {
        let b = step.min(len - t0);
        let lo = t0.saturating_sub(lk);
        let hi = (t0 + b + lk).min(len);
        let off = lo + lk - t0;
        for (c, xc) in x.chunks_exact_mut(bins).enumerate() {
            let window = &cols[c][s0 + lo..s0 + hi];
            if !padded_forward(&*fwd, window, off, &mut buf, xc, &mut scratch) {
                return;
            }
        }
        for i in 0..nx {
            for bb in 0..np {
                spec.iter_mut().for_each(|z| *z = Complex::new(0.0, 0.0));
                for j in 0..nx {
                    let k = &kern[(i * nx + j) * bins..(i * nx + j + 1) * bins];
                    let xj = &x[(j * np + bb) * bins..(j * np + bb + 1) * bins];
                    for ((z, k), xj) in spec.iter_mut().zip(k).zip(xj) {
                        *z += k * xj;
                    }
                }
                spec[0].im = 0.0;
                spec[bins - 1].im = 0.0;
                if inv
                    .process_with_scratch(&mut spec, &mut out, &mut iscratch)
                    .is_err()
                {
                    return;
                }
                let hib = &mut h[(i * np + bb) * step..(i * np + bb) * step + b];
                hib.iter_mut()
                    .zip(&out[lk..lk + b])
                    .for_each(|(hv, o)| *hv = o * scale);
            }
        }
        for a in 0..np {
            for bb in 0..np {
                let mut v = 0.0;
                for i in 0..nx {
                    let g = &cols[i * np + a][s0 + t0..s0 + t0 + b];
                    v += crate::solve::dot(g, &h[(i * np + bb) * step..(i * np + bb) * step + b]);
                }
                share[a * np + bb] += v;
            }
        }
        t0 += step;
    }
    mid.iter_mut().zip(&share).for_each(|(m, v)| *m += v);
}

/// The direct form of [`cross_quadratic_forms`] on one segment (samples `s0..s0 + len`).
fn cross_forms_direct(
    cols: &[Vec<f64>],
    nx: usize,
    np: usize,
    kernel: &[Vec<f64>],
    s0: usize,
    len: usize,
    mid: &mut [f64],
) {
    let mut hrow = vec![0.0; nx * np];
    for t in 0..len {
        hrow.iter_mut().for_each(|v| *v = 0.0);
        for (l, c) in kernel.iter().enumerate() {
            for (sign, ok) in [(1i64, t + l < len), (-1, l > 0 && t >= l)] {
                if !ok {
                    continue;
                }
                let k = (s0 as i64 + t as i64 + sign * l as i64) as usize;
                for i in 0..nx {
                    for j in 0..nx {
                        // K(l)[i][j] for +l, K(l)'[i][j] = K(l)[j][i] for -l.
                        let cij = if sign > 0 {
                            c[i * nx + j]
                        } else {
                            c[j * nx + i]
                        };
                        if cij == 0.0 {
                            continue;
                        }
                        for p in 0..np {
                            hrow[i * np + p] += cij * cols[j * np + p][k];
                        }
                    }
                }
            }
        }
        let k = s0 + t;
        for i in 0..nx {
            for a in 0..np {
                let g = cols[i * np + a][k];
                if g == 0.0 {
                    continue;
                }
                for b in 0..np {
                    mid[a * np + b] += g * hrow[i * np + b];
                }
            }
        }
    }
}
