//! Bit-for-bit tests of the resampling's ends computed from the cumulative weights that
//! pass 3 stores (`mark_ends`, AVX2 and portable) against the resampling's own loop.

use super::cloud::ParticleCloud;
use super::resample::{mark_ends, mark_ends_portable};
use super::rng::ParticleRng;
use crate::tracking::state::{GaussianState, StateMatrix, StateVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The cumulative sums `w_0 + .. + w_j`, added in order.
/// The bits of a slice of `f64`, element by element.
type Bits = fn(&[f64]) -> Vec<u64>;

/// The Gaussian the resampling tests draw their clouds from, and a slice's bits.
pub(super) fn resample_fixture() -> (GaussianState, Bits) {
    let state = GaussianState::new(
        StateVector::new(1.0, -2.0, 0.5, 0.25),
        StateMatrix::from_diagonal(&StateVector::new(4.0, 1.0, 0.25, 0.01)),
    );
    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }
    (state, bits)
}

fn cumulative(w: &[f64]) -> Vec<f64> {
    let mut cum = 0.0;
    w.iter()
        .map(|&v| {
            cum += v;
            cum
        })
        .collect()
}

/// `mark_ends` (AVX2 where the processor has it) gives the marks of the portable loop, over
/// cumulative weights with runs of equal values (zero weights), values past the end of the
/// range (a sum above 1), below its start, a NaN, and counts that leave every remainder of
/// the blocks of four.
#[test]
fn mark_ends_gives_the_same_marks_as_the_portable_loop() {
    for n in [1usize, 3, 4, 5, 16, 203, 1024, 1027] {
        let w: Vec<f64> = (0..n)
            .map(|i| match i % 7 {
                0 | 1 => 0.0,
                2 => 1e-300,
                3 => 3.0 / n as f64,
                _ => (i as f64 * 0.37).sin().abs() / n as f64,
            })
            .collect();
        let mut cases = vec![cumulative(&w)];
        let mut odd = cumulative(&w);
        odd[n / 2] = f64::NAN;
        odd[n - 1] = 2.5;
        odd[0] = -1.0;
        cases.push(odd);
        for cums in &cases {
            for shift in [0.0, 0.25, 0.999_999] {
                let mut a = vec![0u32; n + 1];
                let mut b = vec![0u32; n + 1];
                mark_ends(cums, shift, &mut a);
                mark_ends_portable(cums, shift, &mut b, 0);
                assert_eq!(a, b, "n {n}, shift {shift}");
            }
        }
    }
}

/// Resampling from the cumulative weights stored beforehand (`cums_ready`, as pass 3 of the
/// fused update stores them) gives the same particles, weights and generator state as
/// resampling that sums them itself.
#[test]
fn resampling_from_stored_sums_gives_the_same_particles() {
    let (state, bits) = resample_fixture();
    for n in [16usize, 203, 1024] {
        let mut rng = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(n as u64));
        let mut base = ParticleCloud::from_gaussian(&state, n, &mut rng).unwrap();
        for (i, l) in base.logw.iter_mut().enumerate() {
            *l = if i % 11 == 0 {
                -((i as f64 * 0.3).sin() * 4.0).powi(2)
            } else {
                -900.0
            };
        }
        base.normalise().unwrap();
        for seed in 0..4u64 {
            let (mut a, mut b) = (base.clone(), base.clone());
            let mut ra = ParticleRng::from_rng(&mut ChaCha8Rng::seed_from_u64(50 + seed));
            let mut rb = ra.clone();
            a.scratch[0] = cumulative(&a.w);
            a.resample_systematic(&mut ra, true);
            b.resample_systematic(&mut rb, false);
            for (p, q) in [(&a.x, &b.x), (&a.y, &b.y), (&a.vx, &b.vx), (&a.vy, &b.vy)] {
                assert_eq!(bits(p), bits(q));
            }
            assert_eq!(bits(&a.w), bits(&b.w));
            assert_eq!(bits(&a.logw), bits(&b.logw));
            assert_eq!(ra.uniform().to_bits(), rb.uniform().to_bits());
        }
    }
}

/// Pass 3 with the cumulative sums gives the same moment sums and normalised weights as
/// without them, and sums that are the normalised weights added in order.
#[test]
fn pass3_stores_the_cumulative_sums_of_the_normalised_weights() {
    use super::simd::scale_and_moment_sums;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for n in [4usize, 7, 1024, 1027] {
        let cols: [Vec<f64>; 4] = std::array::from_fn(|k| {
            (0..n)
                .map(|i| (i as f64 * (0.3 + k as f64)).cos())
                .collect()
        });
        let w0: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect();
        let l0: Vec<f64> = (0..n).map(|i| -(i as f64) * 0.01).collect();
        let c = [&cols[0][..], &cols[1][..], &cols[2][..], &cols[3][..]];
        let o = [cols[0][0], cols[1][0], cols[2][0], cols[3][0]];
        let (mut wa, mut la) = (w0.clone(), l0.clone());
        let (mut wb, mut lb) = (w0.clone(), l0.clone());
        let mut cums = vec![0.0; n];
        let inv = 1.0 / w0.iter().sum::<f64>();
        let a = scale_and_moment_sums(c, &mut wa, &mut la, (inv, 0.5), o, Some(&mut cums));
        let b = scale_and_moment_sums(c, &mut wb, &mut lb, (inv, 0.5), o, None);
        assert_eq!(bits(&wa), bits(&wb));
        assert_eq!(bits(&la), bits(&lb));
        assert_eq!(bits(&a.1), bits(&b.1));
        for (p, q) in a.0.iter().zip(&b.0) {
            assert_eq!(bits(p), bits(q));
        }
        assert_eq!(bits(&cums), bits(&cumulative(&wa)));
    }
}
