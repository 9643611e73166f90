//! A small seeded pseudo-random generator whose whole state is a serializable struct.
//!
//! xoshiro256** (Blackman & Vigna, 2018) seeded through SplitMix64, so every `u64` seed,
//! including 0, gives a valid, well-mixed state. The generator drives the Gaussian increments
//! dW of the internal-resistance process, eq. (5): because its state is part of the FMU state,
//! save/restore replays the same noise sequence bit for bit.
//!
//! Exact algorithm (for independent re-implementation):
//! - SplitMix64: `z = (s += 0x9E3779B97F4A7C15); z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9;
//!   z = (z ^ (z >> 27)) * 0x94D049BB133111EB; return z ^ (z >> 31)` (wrapping arithmetic);
//!   the four xoshiro words are four consecutive SplitMix64 outputs from `s = seed`.
//! - xoshiro256**: `result = rotl(s1 * 5, 7) * 9; t = s1 << 17; s2 ^= s0; s3 ^= s1;
//!   s1 ^= s2; s0 ^= s3; s2 ^= t; s3 = rotl(s3, 45)`.
//! - [`Rng::next_f64`] = `(next_u64() >> 11) * 2^-53`, uniform in [0, 1).
//! - [`Rng::normal`] (Marsaglia's polar method, both values of a pair used): if a value is
//!   held from the previous call, return it and hold none. Otherwise repeat
//!   `u = 2 next_f64() - 1`, `v = 2 next_f64() - 1`, `s = u^2 + v^2` until `0 < s < 1`;
//!   with `m = sqrt(-2 ln(s) / s)` return `u m` and hold `v m` for the next call.
//!   (One `ln` and one `sqrt` per two normals, no trigonometric function.)

use serde::{Deserialize, Serialize};

/// The largest |value| [`Rng::normal`] can return: `sqrt(2 * 104 * ln 2)`.
const MAX_NORMAL: f64 = 12.011_104;

/// xoshiro256** state, and the second normal of the last polar pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// A generator seeded from `seed` through SplitMix64.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Rng { s, spare: None }
    }

    /// Next raw 64-bit output of xoshiro256**.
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

    /// Uniform in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Checks of a restored generator: a held value must be one the polar method can give
    /// (finite, `|z| <= sqrt(2 * 104 * ln 2) = 12.01`: `|u m| <= sqrt(-2 ln s)` and
    /// `s >= 2^-104`).
    pub fn validate(&self) -> Result<(), String> {
        match self.spare {
            Some(z) if z.is_nan() || z.abs() > MAX_NORMAL => Err(format!(
                "the random generator holds {z}, which its normal draws cannot give"
            )),
            _ => Ok(()),
        }
    }

    /// Standard normal N(0, 1) by Marsaglia's polar method (always finite).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.next_f64() - 1.0;
            let v = 2.0 * self.next_f64() - 1.0;
            let s = u * u + v * v;
            // 0 < s < 1: ln(s) finite and negative; s >= 2^-104 because u, v are multiples
            // of 2^-52, so m is finite too.
            if s > 0.0 && s < 1.0 {
                let m = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * m);
                return u * m;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_different_seed_different() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        let mut c = Rng::new(43);
        let mut differs = false;
        for _ in 0..1000 {
            let x = a.next_u64();
            assert_eq!(x, b.next_u64());
            differs |= x != c.next_u64();
        }
        assert!(differs);
        assert_eq!(a, b);
    }

    #[test]
    fn splitmix_reference_value() {
        // Reference: SplitMix64 from seed 0 gives 0xE220A8397B1DCDAF first
        // (Vigna's splitmix64.c).
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn uniform_and_normal_moments() {
        let mut r = Rng::new(7);
        let n = 200_000;
        let (mut su, mut sn, mut sn2) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = r.next_f64();
            assert!((0.0..1.0).contains(&u));
            su += u;
            let z = r.normal();
            assert!(z.is_finite());
            sn += z;
            sn2 += z * z;
        }
        let nf = n as f64;
        // Standard errors: uniform mean 0.00065, normal mean 0.0022, variance ~0.0032.
        assert!((su / nf - 0.5).abs() < 0.004);
        assert!((sn / nf).abs() < 0.012);
        assert!((sn2 / nf - 1.0).abs() < 0.02);
    }

    #[test]
    fn normal_pairs_have_the_gaussian_shape_and_no_correlation() {
        // Both values of each polar pair are used: check the tails, the fourth moment and
        // the correlation of consecutive draws (within a pair and across pairs).
        let mut r = Rng::new(99);
        let n = 200_000;
        let z: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let nf = n as f64;
        let tail = z.iter().filter(|x| x.abs() > 1.959964).count() as f64 / nf;
        let m4 = z.iter().map(|x| x.powi(4)).sum::<f64>() / nf;
        let lag = |k: usize| z.iter().zip(&z[k..]).map(|(a, b)| a * b).sum::<f64>() / nf;
        // Standard errors: tail fraction 0.0005, fourth moment 0.022, lag products 0.0022.
        assert!((tail - 0.05).abs() < 0.003, "P(|z| > 1.96) = {tail}");
        assert!((m4 - 3.0).abs() < 0.12, "E z^4 = {m4}");
        assert!(
            lag(1).abs() < 0.012 && lag(2).abs() < 0.012,
            "{} {}",
            lag(1),
            lag(2)
        );
    }

    #[test]
    fn serde_round_trip_continues_identically() {
        let mut r = Rng::new(1234);
        for _ in 0..17 {
            r.next_u64();
        }
        r.normal(); // hold the second value of a pair: it is part of the state
        r.validate().unwrap();
        for bad in ["1e300", "null"] {
            let mut v: serde_json::Value = serde_json::to_value(&r).unwrap();
            v["spare"] = serde_json::from_str(bad).unwrap();
            let restored: Rng = serde_json::from_value(v).unwrap();
            assert_eq!(restored.validate().is_ok(), bad == "null", "{bad}");
        }
        let json = serde_json::to_string(&r).unwrap();
        let mut r2: Rng = serde_json::from_str(&json).unwrap();
        for _ in 0..100 {
            assert_eq!(r.normal().to_bits(), r2.normal().to_bits());
        }
    }
}
