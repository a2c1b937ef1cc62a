//! A small seeded pseudo-random generator, bit-identical on every platform.

/// A seeded pseudo-random number generator: xoshiro256\*\* (Blackman and
/// Vigna, 2018) with its 256-bit state filled from the seed by SplitMix64
/// (Steele, Lea and Flood, 2014), as the xoshiro authors recommend.
///
/// Not cryptographic. Its purpose is reproducibility: the same seed gives the
/// same stream, bit for bit, on every platform and in every build, because
/// everything is integer arithmetic or correctly rounded IEEE 754 operations
/// (`+`, `−`, `×`, `÷`, `sqrt`). In particular [`normal`](Self::normal) uses
/// the polar form of the Box–Muller transform (no `sin`/`cos`) and a logarithm
/// written out in plain arithmetic here rather than the platform's `ln`, whose
/// last bit may differ between C libraries.
///
/// The stream is part of the contract: tests pin the first outputs for seed 0,
/// so changing the algorithm is a visible, deliberate change.
///
/// ```
/// use cqhb_mesh::synthetic::Rng;
/// let mut a = Rng::new(42);
/// let mut b = Rng::new(42);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.uniform();
/// assert!((0.0..1.0).contains(&x));
/// ```
#[derive(Debug, Clone)]
pub struct Rng {
    /// xoshiro256\*\* state; never all zero.
    s: [u64; 4],
    /// Second value of the last polar Box–Muller pair, returned by the next
    /// [`normal`](Self::normal) call.
    spare: Option<f64>,
}

impl Rng {
    /// A generator seeded with `seed`; every `u64` is a valid seed.
    ///
    /// The four state words are four consecutive SplitMix64 outputs started
    /// from `seed`. They cannot all be zero (SplitMix64's output function is
    /// a bijection of distinct consecutive counters), so the xoshiro state is
    /// valid.
    pub fn new(seed: u64) -> Rng {
        let mut counter = seed;
        let s = [
            splitmix64(&mut counter),
            splitmix64(&mut counter),
            splitmix64(&mut counter),
            splitmix64(&mut counter),
        ];
        Rng { s, spare: None }
    }

    /// A generator with the given raw xoshiro256\*\* state (for reference
    /// test vectors).
    #[cfg(test)]
    fn from_state(s: [u64; 4]) -> Rng {
        assert!(s != [0; 4], "the all-zero state is invalid");
        Rng { s, spare: None }
    }

    /// The next 64 uniformly distributed bits (xoshiro256\*\* step).
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform `f64` in $[0, 1)$: the top 53 bits of [`next_u64`](Self::next_u64)
    /// times $2^{-53}$, so every value is a multiple of $2^{-53}$ and exact.
    pub fn uniform(&mut self) -> f64 {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        (self.next_u64() >> 11) as f64 * SCALE
    }

    /// A uniform `f64` in $[lo, hi)$, computed as `lo + (hi − lo) · uniform()`.
    ///
    /// For `lo > hi` the roles swap (the result lies in $(hi, lo]$). Rounding
    /// can give exactly `hi` when `hi − lo` is large compared with the
    /// spacing of floats near `hi`.
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A uniform integer in $[0, n)$, without modulo bias (Lemire's
    /// multiply-and-reject method).
    ///
    /// # Panics
    /// If `n == 0`.
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "Rng::below(0): the range [0, 0) is empty");
        let mut m = u128::from(self.next_u64()) * u128::from(n);
        if (m as u64) < n {
            // Reject the few low products that would make some results more likely.
            let threshold = n.wrapping_neg() % n;
            while (m as u64) < threshold {
                m = u128::from(self.next_u64()) * u128::from(n);
            }
        }
        (m >> 64) as u64
    }

    /// A standard normal sample (mean 0, variance 1).
    ///
    /// Polar Box–Muller (Marsaglia's form): draw $u, v$ uniform in $[-1, 1)$
    /// until $0 < s = u^2 + v^2 < 1$, then $u \sqrt{-2 \ln s / s}$ and
    /// $v \sqrt{-2 \ln s / s}$ are two independent standard normals. The first
    /// is returned, the second is kept for the next call. The result is always
    /// finite (at most about 12 in magnitude).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let factor = (-2.0 * portable_ln(s) / s).sqrt();
                self.spare = Some(v * factor);
                return u * factor;
            }
        }
    }

    /// A direction uniformly distributed on the unit sphere: three
    /// [`normal`](Self::normal) samples, normalized (redrawn in the
    /// practically impossible case of a tiny vector).
    pub fn unit_vector(&mut self) -> [f64; 3] {
        loop {
            let g = [self.normal(), self.normal(), self.normal()];
            let n2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
            if n2 > 1e-20 {
                let n = n2.sqrt();
                return [g[0] / n, g[1] / n, g[2] / n];
            }
        }
    }

    /// Shuffles `items` in place, every permutation equally likely
    /// (Fisher–Yates, drawing with [`below`](Self::below)).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            items.swap(i, j);
        }
    }
}

/// One SplitMix64 step: advances `counter` by the golden-ratio increment and
/// returns the mixed value.
fn splitmix64(counter: &mut u64) -> u64 {
    *counter = counter.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *counter;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Natural logarithm of a finite positive `x`, from `+ − × ÷` only, so its
/// result is identical on every platform (accurate to a few ulps).
///
/// Writes $x = m \cdot 2^e$ with $m \in [\sqrt{1/2}, \sqrt 2)$, then
/// $\ln x = e \ln 2 + 2 \operatorname{atanh} t$ with $t = (m - 1)/(m + 1)$,
/// $|t| < 0.172$, summing the atanh series $t \sum_k t^{2k} / (2k + 1)$ to
/// twelve terms (the remainder is below $10^{-19}$). $\ln 2$ is split into a
/// high part with trailing zero bits (exact when multiplied by $e$) and a low
/// part, as in fdlibm.
fn portable_ln(x: f64) -> f64 {
    // fdlibm's ln2_hi (6.93147180369123816490e-01) and ln2_lo
    // (1.90821492927058770002e-10), given by their bits.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const TWO_POW_54: f64 = 18_014_398_509_481_984.0;
    const TERMS: usize = 12;
    debug_assert!(x > 0.0 && x.is_finite(), "portable_ln({x})");

    let (mut bits, mut e) = if x < f64::MIN_POSITIVE {
        // Subnormal: scale into the normal range first.
        ((x * TWO_POW_54).to_bits(), -54i64)
    } else {
        (x.to_bits(), 0i64)
    };
    e += ((bits >> 52) & 0x7ff) as i64 - 1023;
    bits = (bits & ((1u64 << 52) - 1)) | (1023u64 << 52);
    let mut m = f64::from_bits(bits);
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let mut series = 1.0 / (2 * TERMS + 1) as f64;
    for k in (0..TERMS).rev() {
        series = series * t2 + 1.0 / (2 * k + 1) as f64;
    }
    let e = e as f64;
    e * LN2_HI + (2.0 * t * series + e * LN2_LO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_reference_outputs_for_seed_0() {
        // Published first outputs of SplitMix64 started from 0.
        let mut c = 0u64;
        assert_eq!(splitmix64(&mut c), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut c), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(splitmix64(&mut c), 0x06c4_5d18_8009_454f);
    }

    #[test]
    fn xoshiro256starstar_matches_reference_vector() {
        // Reference outputs of xoshiro256** from the state [1, 2, 3, 4]
        // (the test vector of the `rand_xoshiro` crate).
        let mut r = Rng::from_state([1, 2, 3, 4]);
        let expected: [u64; 10] = [
            11520,
            0,
            1509978240,
            1215971899390074240,
            1216172134540287360,
            607988272756665600,
            16172922978634559625,
            8476171486693032832,
            10595114339597558777,
            2904607092377533576,
        ];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn rng_seed_0_first_outputs_are_pinned() {
        // Pinned so that any change of the stream is caught; other crates'
        // seeded tests depend on it.
        let mut r = Rng::new(0);
        let got: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
        assert_eq!(got, PINNED_U64_SEED_0);
        let mut r = Rng::new(0);
        assert_eq!(r.uniform().to_bits(), PINNED_UNIFORM_BITS_SEED_0);
        let mut r = Rng::new(0);
        let z: Vec<u64> = (0..3).map(|_| r.normal().to_bits()).collect();
        assert_eq!(z, PINNED_NORMAL_BITS_SEED_0);
    }

    const PINNED_U64_SEED_0: [u64; 4] = [
        11091344671253066420,
        13793997310169335082,
        1900383378846508768,
        7684712102626143532,
    ];
    /// Bits of 0.6012629994179048.
    const PINNED_UNIFORM_BITS_SEED_0: u64 = 0x3fe3_3d8b_e6d9_6ebe;
    /// Bits of 0.5981026483626094, 1.4634599192204392, -0.8950525532379916
    /// (an independent reimplementation with the C library's `log` agrees to
    /// within 2 ulps).
    const PINNED_NORMAL_BITS_SEED_0: [u64; 3] = [
        4603562449273866725,
        4609269656719519738,
        13829609173090531484,
    ];

    #[test]
    fn rng_same_seed_same_stream_different_seed_different_stream() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut c = Rng::new(8);
        let sa: Vec<u64> = (0..100).map(|_| a.next_u64()).collect();
        let sb: Vec<u64> = (0..100).map(|_| b.next_u64()).collect();
        let sc: Vec<u64> = (0..100).map(|_| c.next_u64()).collect();
        assert_eq!(sa, sb);
        assert_ne!(sa, sc);
        let mut a2 = a.clone();
        assert_eq!(a.normal().to_bits(), a2.normal().to_bits());
        assert_eq!(a.normal().to_bits(), a2.normal().to_bits());
    }

    #[test]
    fn rng_uniform_is_in_unit_interval_with_mean_one_half() {
        let mut r = Rng::new(1);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = r.uniform();
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        let mean = sum / n as f64;
        // Standard error is sqrt(1/12 / n) ≈ 0.0009.
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
    }

    #[test]
    fn rng_normal_has_mean_0_and_variance_1() {
        let mut r = Rng::new(2);
        let n = 100_000;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            assert!(z.is_finite());
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
        }
        let nf = n as f64;
        let mean = s1 / nf;
        let var = s2 / nf - mean * mean;
        let kurt = s4 / nf;
        // Standard errors: mean 0.0032, variance 0.0045, fourth moment 0.03.
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var - 1.0).abs() < 0.03, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.2, "fourth moment {kurt}");
    }

    #[test]
    fn rng_below_is_in_range_and_unbiased() {
        let mut r = Rng::new(3);
        let mut counts = [0usize; 6];
        for _ in 0..60_000 {
            let k = r.below(6);
            counts[k as usize] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "counts {counts:?}");
        }
        assert_eq!(r.below(1), 0);
        let big = u64::MAX - 3;
        for _ in 0..100 {
            assert!(r.below(big) < big);
        }
    }

    #[test]
    fn rng_unit_vector_and_shuffle() {
        let mut r = Rng::new(4);
        let mut mean = [0.0; 3];
        for _ in 0..10_000 {
            let u = r.unit_vector();
            let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
            assert!((n - 1.0).abs() < 1e-15);
            for k in 0..3 {
                mean[k] += u[k] / 10_000.0;
            }
        }
        for m in mean {
            assert!(m.abs() < 0.03, "mean direction {mean:?}");
        }
        let mut v: Vec<u32> = (0..50).collect();
        r.shuffle(&mut v);
        let mut sorted = v.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..50).collect::<Vec<u32>>());
        assert_ne!(v, sorted);
    }

    #[test]
    fn portable_ln_agrees_with_std_ln() {
        let mut r = Rng::new(5);
        let mut xs = vec![
            1.0,
            0.5,
            2.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-300,
            1.0 - f64::EPSILON,
            1.0 + f64::EPSILON,
            std::f64::consts::SQRT_2,
            1e300,
            f64::MAX,
        ];
        for _ in 0..10_000 {
            xs.push(r.uniform() + 1e-300);
            xs.push((r.uniform() * 1400.0 - 700.0).exp());
        }
        for x in xs {
            let a = portable_ln(x);
            let b = x.ln();
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300) + 1e-300,
                "ln({x}): {a} vs {b}"
            );
        }
        assert_eq!(portable_ln(1.0), 0.0);
    }
}
