//! Bit-exact port of the random number generator MiniGrid uses.
//!
//! `gymnasium.utils.seeding.np_random(seed)` (gymnasium 1.4.0) builds
//! `numpy.random.Generator(numpy.random.PCG64(numpy.random.SeedSequence(seed)))`.
//! MiniGrid 3.2.0 draws every layout decision from that generator, almost always through
//! `Generator.integers(low, high)` (default `int64` dtype, `size=None`). This module
//! reproduces, for numpy 2.4.6:
//!
//! * [`SeedSequence`]: numpy's entropy pool (`hashmix`/`mix`, pool size 4) and
//!   `generate_state`;
//! * the PCG64 bit generator (128-bit LCG, XSL-RR output) including numpy's
//!   `next_uint32`, which hands out the low half of a 64-bit draw and buffers the high
//!   half for the next 32-bit request;
//! * `Generator.integers` (Lemire's nearly-divisionless rejection method, with numpy's
//!   32-bit path for ranges that fit in 32 bits) and `Generator.random`.
//!
//! The buffered high half is shared by everything that asks for 32 bits, so interleaving
//! 32-bit-range and 64-bit-range `integers` calls and `random` calls reproduces numpy
//! exactly only when the calls are made in the same order as in Python.

/// `SeedSequence` hash constants (numpy `bit_generator.pyx`).
const INIT_A: u32 = 0x43b0_d7e5;
const MULT_A: u32 = 0x931e_8875;
const INIT_B: u32 = 0x8b51_f9dd;
const MULT_B: u32 = 0x58f3_8ded;
const MIX_MULT_L: u32 = 0xca01_f9dd;
const MIX_MULT_R: u32 = 0x4973_f715;
const XSHIFT: u32 = 16;
/// numpy's default `SeedSequence` pool size (in 32-bit words).
const POOL_SIZE: usize = 4;

/// PCG's default 128-bit LCG multiplier (`PCG_DEFAULT_MULTIPLIER_128`).
const PCG_MULT: u128 = 0x2360_ed05_1fc6_5da4_4385_df64_9fcc_f645;

/// numpy's `hashmix` with multiplier `mult`: `MULT_A` while mixing entropy into the pool,
/// `MULT_B` in `generate_state` (which numpy writes out inline with the same four steps).
#[inline]
fn hashmix(value: u32, hash_const: &mut u32, mult: u32) -> u32 {
    let mut v = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(mult);
    v = v.wrapping_mul(*hash_const);
    v ^ (v >> XSHIFT)
}

#[inline]
fn mix(x: u32, y: u32) -> u32 {
    let r = MIX_MULT_L
        .wrapping_mul(x)
        .wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    r ^ (r >> XSHIFT)
}

/// numpy's `SeedSequence(seed)` for a non-negative integer seed with no spawn key.
///
/// Only the mixed entropy pool is kept; that is all `generate_state` needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedSequence {
    /// The mixed entropy pool (`SeedSequence.pool`).
    pub pool: [u32; POOL_SIZE],
}

impl SeedSequence {
    /// Builds `SeedSequence(seed)`: the seed is split into little-endian 32-bit words
    /// (one word for seeds below 2**32, two otherwise) and mixed into the pool.
    pub fn new(seed: u64) -> Self {
        // `_coerce_to_uint32_array(int)`: little-endian 32-bit words, at least one.
        let words = [seed as u32, (seed >> 32) as u32];
        let n_words = if seed >> 32 == 0 { 1 } else { 2 };
        let entropy = &words[..n_words];

        let mut hash_const = INIT_A;
        let mut pool = [0u32; POOL_SIZE];
        for (i, slot) in pool.iter_mut().enumerate() {
            let e = entropy.get(i).copied().unwrap_or(0);
            *slot = hashmix(e, &mut hash_const, MULT_A);
        }
        for i_src in 0..POOL_SIZE {
            for i_dst in 0..POOL_SIZE {
                if i_src != i_dst {
                    let h = hashmix(pool[i_src], &mut hash_const, MULT_A);
                    pool[i_dst] = mix(pool[i_dst], h);
                }
            }
        }
        // Entropy longer than the pool (never for a u64 seed) would be mixed in here.
        for &e in entropy.iter().skip(POOL_SIZE) {
            for slot in pool.iter_mut() {
                let h = hashmix(e, &mut hash_const, MULT_A);
                *slot = mix(*slot, h);
            }
        }
        SeedSequence { pool }
    }

    /// `generate_state(N, np.uint32)`: fills `out` with 32-bit state words.
    pub fn generate_state_u32(&self, out: &mut [u32]) {
        let mut hash_const = INIT_B;
        for (i, o) in out.iter_mut().enumerate() {
            *o = hashmix(self.pool[i % POOL_SIZE], &mut hash_const, MULT_B);
        }
    }

    /// `generate_state(4, np.uint64)`: the four words PCG64 seeds itself from
    /// (pairs of 32-bit words joined little-endian: `w[2i] | w[2i+1] << 32`).
    pub fn generate_state_u64x4(&self) -> [u64; 4] {
        let mut w = [0u32; 8];
        self.generate_state_u32(&mut w);
        let mut out = [0u64; 4];
        for (i, o) in out.iter_mut().enumerate() {
            *o = u64::from(w[2 * i]) | (u64::from(w[2 * i + 1]) << 32);
        }
        out
    }
}

/// numpy's `PCG64` bit generator (PCG XSL-RR 128/64) with numpy's 32-bit buffering.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcg64 {
    state: u128,
    inc: u128,
    /// numpy's `has_uint32`: whether `uinteger` holds an unused upper half.
    has_uint32: bool,
    /// numpy's `uinteger`: the buffered upper 32 bits of the last 64-bit draw made
    /// on behalf of `next_u32`.
    uinteger: u32,
}

impl Pcg64 {
    /// `PCG64(seed_seq)`: `s = generate_state(4, uint64)`, state = `s[0] << 64 | s[1]`,
    /// increment seed = `s[2] << 64 | s[3]`, then PCG's `srandom_r`.
    pub fn from_seed_sequence(ss: &SeedSequence) -> Self {
        let s = ss.generate_state_u64x4();
        let initstate = (u128::from(s[0]) << 64) | u128::from(s[1]);
        let initseq = (u128::from(s[2]) << 64) | u128::from(s[3]);
        let mut rng = Pcg64 {
            state: 0,
            inc: (initseq << 1) | 1,
            has_uint32: false,
            uinteger: 0,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(initstate);
        rng.step();
        rng
    }

    /// The raw 128-bit `(state, inc)` pair, as in `PCG64().state['state']`.
    pub fn state(&self) -> (u128, u128) {
        (self.state, self.inc)
    }

    /// The buffered upper half numpy's `next_uint32` will return next, if any
    /// (`state['has_uint32']` / `state['uinteger']` of numpy's `PCG64`).
    pub fn buffered_u32(&self) -> Option<u32> {
        self.has_uint32.then_some(self.uinteger)
    }

    #[inline]
    fn step(&mut self) {
        self.state = self.state.wrapping_mul(PCG_MULT).wrapping_add(self.inc);
    }

    /// Next 64-bit output (numpy `next_uint64` / `random_raw()`): advance, then XSL-RR.
    /// Does not touch the 32-bit buffer.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        let s = self.state;
        let xored = ((s >> 64) as u64) ^ (s as u64);
        xored.rotate_right((s >> 122) as u32)
    }

    /// Next 32-bit output (numpy `pcg64_next32`): if a high half is buffered, return it;
    /// otherwise draw 64 bits, buffer the high half and return the low half.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if self.has_uint32 {
            self.has_uint32 = false;
            return self.uinteger;
        }
        let next = self.next_u64();
        self.has_uint32 = true;
        self.uinteger = (next >> 32) as u32;
        next as u32
    }
}

/// `numpy.random.Generator(PCG64(SeedSequence(seed)))`, i.e. gymnasium's `np_random(seed)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NpRandom {
    bitgen: Pcg64,
}

impl NpRandom {
    /// Same generator as `gymnasium.utils.seeding.np_random(seed)` (and hence
    /// `env.reset(seed=seed)` in MiniGrid).
    pub fn from_seed(seed: u64) -> Self {
        NpRandom {
            bitgen: Pcg64::from_seed_sequence(&SeedSequence::new(seed)),
        }
    }

    /// The underlying bit generator.
    pub fn bit_generator(&self) -> &Pcg64 {
        &self.bitgen
    }

    /// Raw 64-bit draw (`g.bit_generator.random_raw()`).
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.bitgen.next_u64()
    }

    /// Raw 32-bit draw (numpy's `next_uint32`, with the buffered upper half).
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        self.bitgen.next_u32()
    }

    /// `Generator.random()`: `(next_u64 >> 11) * 2**-53`, in `[0, 1)`.
    #[inline]
    pub fn random(&mut self) -> f64 {
        (self.bitgen.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// `Generator.integers(low, high)` with the default `int64` dtype, `size=None`,
    /// `endpoint=False`: a uniform integer in `[low, high)`.
    ///
    /// Follows numpy's `random_bounded_uint64_fill` (Lemire, unmasked) on the inclusive
    /// range `rng = high - 1 - low`:
    /// * `rng == 0`: returns `low`, consumes nothing;
    /// * `rng < 2**32 - 1`: 32-bit Lemire on [`next_u32`](Self::next_u32) draws
    ///   (so two such calls can share one 64-bit draw);
    /// * `rng == 2**32 - 1`: `low + next_u32()`;
    /// * `rng == 2**64 - 1`: `low + next_u64()`;
    /// * otherwise 64-bit Lemire on [`next_u64`](Self::next_u64) draws.
    ///
    /// # Panics
    /// If `low >= high` (numpy raises `ValueError`).
    #[inline]
    pub fn integers(&mut self, low: i64, high: i64) -> i64 {
        assert!(low < high, "integers: low ({low}) >= high ({high})");
        let rng = (high as u64).wrapping_sub(low as u64).wrapping_sub(1);
        let off = low as u64;
        let val = if rng == 0 {
            0
        } else if rng < u64::from(u32::MAX) {
            u64::from(self.bounded_lemire_u32(rng as u32))
        } else if rng == u64::from(u32::MAX) {
            u64::from(self.bitgen.next_u32())
        } else if rng == u64::MAX {
            self.bitgen.next_u64()
        } else {
            self.bounded_lemire_u64(rng)
        };
        off.wrapping_add(val) as i64
    }

    /// numpy `buffered_bounded_lemire_uint32` (`rng` inclusive, `rng != u32::MAX`).
    #[inline]
    fn bounded_lemire_u32(&mut self, rng: u32) -> u32 {
        let rng_excl = rng + 1;
        let mut m = u64::from(self.bitgen.next_u32()) * u64::from(rng_excl);
        let mut leftover = m as u32;
        if leftover < rng_excl {
            let threshold = (u32::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = u64::from(self.bitgen.next_u32()) * u64::from(rng_excl);
                leftover = m as u32;
            }
        }
        (m >> 32) as u32
    }

    /// numpy `bounded_lemire_uint64` (`rng` inclusive, `rng != u64::MAX`).
    #[inline]
    fn bounded_lemire_u64(&mut self, rng: u64) -> u64 {
        let rng_excl = rng + 1;
        let mut m = u128::from(self.bitgen.next_u64()) * u128::from(rng_excl);
        let mut leftover = m as u64;
        if leftover < rng_excl {
            let threshold = (u64::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = u128::from(self.bitgen.next_u64()) * u128::from(rng_excl);
                leftover = m as u64;
            }
        }
        (m >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    //! Every expected value below was printed by real numpy 2.4.6 (CPython 3.11, x86_64),
    //! with `g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))`.
    use super::*;

    #[test]
    fn np_rng_seed_sequence_pool_and_state() {
        // (seed, SeedSequence(seed).pool, SeedSequence(seed).generate_state(4, np.uint64))
        let cases: &[(u64, [u32; 4], [u64; 4])] = &[
            (
                0,
                [0xfe40eb07, 0x4f363a36, 0x4eb2009d, 0xc89a7aa7],
                [
                    0xdb2cd7e7b0f478be,
                    0xabf4641a2c71ba49,
                    0x20c6ed6d9d7b8d41,
                    0x2c4099de223c39d4,
                ],
            ),
            (
                1,
                [0xa137e185, 0x0de2fab1, 0x950eae78, 0x54dd0a81],
                [
                    0x672d8ee56d6791ff,
                    0x8ae19ca14eb1072c,
                    0x4915796d1322fc4a,
                    0xd0cc2bdcaba049bd,
                ],
            ),
            (
                42,
                [0x631d3606, 0x07ae90ae, 0x6fc4be28, 0x2ced5c75],
                [
                    0x9f1e2e6dcd540ab7,
                    0xd57873dc79fb94b6,
                    0x7d282a1b64d420b7,
                    0x336579714692d5ff,
                ],
            ),
            (
                100000,
                [0x734b4a40, 0x4805f277, 0x36e13d41, 0xd93f8862],
                [
                    0x10f419922c5b568e,
                    0xf22bd50c2485cc61,
                    0x2002daf4cb9cdf69,
                    0xb33e3259a58ec17a,
                ],
            ),
            (
                1 << 40,
                [0x2aba3c55, 0x7ae0ccd4, 0x38f09356, 0xbb7fc03b],
                [
                    0xdbc8086944f01ab8,
                    0xa81239e01699b3aa,
                    0xf50bdb2a254be6f3,
                    0x4b95fbd7a198a28b,
                ],
            ),
        ];
        for &(seed, pool, state) in cases {
            let ss = SeedSequence::new(seed);
            assert_eq!(ss.pool, pool, "pool, seed {seed}");
            assert_eq!(ss.generate_state_u64x4(), state, "state, seed {seed}");
        }
        // u64::MAX (two full entropy words).
        assert_eq!(
            SeedSequence::new(u64::MAX).generate_state_u64x4(),
            [
                0xaebca151928cad0d,
                0x119c30448638dc7a,
                0x1bbb155659e642a7,
                0xa76b11e3e8c4a8f6
            ]
        );
    }

    #[test]
    fn np_rng_pcg64_seeded_state() {
        // PCG64(SeedSequence(seed)).state['state'] -> (state, inc)
        let p0 = Pcg64::from_seed_sequence(&SeedSequence::new(0));
        assert_eq!(
            p0.state(),
            (
                0x1aa1b5345996452d09585eb7a69561e3,
                0x418ddadb3af71a82588133bc447873a9
            )
        );
        let p42 = Pcg64::from_seed_sequence(&SeedSequence::new(42));
        assert_eq!(
            p42.state(),
            (
                0xcea44f6798798f2aacbc7c9d68860ac8,
                0xfa505436c9a8416e66caf2e28d25abff
            )
        );
    }

    #[test]
    fn np_rng_raw_u64() {
        // [g.bit_generator.random_raw() for _ in range(6)]
        let cases: &[(u64, [u64; 6])] = &[
            (
                0,
                [
                    0xa30febcfd9c2825f,
                    0x4510bdf882d9d721,
                    0x0a7d3da94ecde8b8,
                    0x043b27b61342f01d,
                    0xd0327a782cde513b,
                    0xe9aa5979a6401c4e,
                ],
            ),
            (
                1,
                [
                    0x8306bdf37922e4ff,
                    0xf35196bbc152a866,
                    0x24e7a4f608ec18cd,
                    0xf2dab0aed2ac6fd2,
                    0x4fd42fa03fcd72a9,
                    0x6c5f1f45de787048,
                ],
            ),
            (
                42,
                [
                    0xc621fbcd16d92688,
                    0x705a5661a791ffc1,
                    0xdbcd12c26eda1624,
                    0xb286b60e1600888d,
                    0x181c01b5339381eb,
                    0xf9c262ed86c7538c,
                ],
            ),
            (
                100000,
                [
                    0x203d426f28c01e11,
                    0x77f1f55a658f5194,
                    0xff5e178c04eb69aa,
                    0xd1f926b2070f988b,
                    0x033ced31b1a1cb54,
                    0x9291b6c13589128a,
                ],
            ),
            (
                1 << 40,
                [
                    0x5c5e0425ec260d81,
                    0xa0d45a56612db3e2,
                    0xfec759e7cb2453d6,
                    0x2860731250ae7ce4,
                    0xb0ba60719d9c5278,
                    0x78e5feee6febea3f,
                ],
            ),
            (
                u64::MAX,
                [
                    0xae163a7a8c47568f,
                    0xd86659f5f3382359,
                    0x01e52b195bc2d24a,
                    0,
                    0,
                    0,
                ],
            ),
        ];
        for &(seed, want) in cases {
            let mut g = NpRandom::from_seed(seed);
            let n = if seed == u64::MAX { 3 } else { 6 };
            for (i, &w) in want.iter().take(n).enumerate() {
                assert_eq!(g.next_u64(), w, "seed {seed} draw {i}");
            }
        }
    }

    #[test]
    fn np_rng_u32_buffers_upper_half() {
        let mut g = NpRandom::from_seed(42);
        let got: Vec<u32> = (0..7).map(|_| g.next_u32()).collect();
        assert_eq!(got, SEED42_U32);
        // low half first, then the buffered high half of the same 64-bit draw
        let mut g = NpRandom::from_seed(0);
        assert_eq!(g.next_u32(), 0xd9c2825f);
        assert_eq!(g.bit_generator().buffered_u32(), Some(0xa30febcf));
        assert_eq!(g.next_u32(), 0xa30febcf);
        assert_eq!(g.bit_generator().buffered_u32(), None);
        // a 64-bit draw does not clear the buffer
        let _ = g.next_u32(); // low of draw 2, buffers 0x4510bdf8
        assert_eq!(g.next_u64(), 0x0a7d3da94ecde8b8);
        assert_eq!(g.next_u32(), 0x4510bdf8);
    }

    #[test]
    fn np_rng_integers_spans_seed0() {
        for &(span, want) in SEED0_SPANS {
            let mut g = NpRandom::from_seed(0);
            let got: Vec<i64> = (0..12).map(|_| g.integers(0, span)).collect();
            assert_eq!(got, want, "span {span}");
        }
    }

    #[test]
    fn np_rng_integers_negative_and_extreme_seed42() {
        let mut g = NpRandom::from_seed(42);
        for &(low, high, want) in SEED42_NEG {
            let got: Vec<i64> = (0..4).map(|_| g.integers(low, high)).collect();
            assert_eq!(got, want, "[{low}, {high})");
        }
    }

    #[derive(Clone, Copy, Debug)]
    enum Op {
        /// integers(low, high) -> expected
        I(i64, i64, i64),
        /// random() -> expected f64 bits
        U(u64),
        /// random_raw() -> expected
        R(u64),
    }

    fn run_ops(seed: u64, ops: &[Op]) {
        let mut g = NpRandom::from_seed(seed);
        for (k, op) in ops.iter().enumerate() {
            match *op {
                Op::I(low, high, want) => {
                    assert_eq!(
                        g.integers(low, high),
                        want,
                        "seed {seed} op {k}: I({low}, {high})"
                    )
                }
                Op::U(bits) => assert_eq!(g.random().to_bits(), bits, "seed {seed} op {k}: U"),
                Op::R(want) => assert_eq!(g.next_u64(), want, "seed {seed} op {k}: R"),
            }
        }
    }

    #[test]
    fn np_rng_interleaved_mixed_ranges() {
        run_ops(1, MIXED_SEED1);
        run_ops(100000, MIXED_SEED100000);
        run_ops(1 << 40, MIXED_SEED2POW40);
    }

    #[test]
    fn np_rng_random_seed0() {
        let mut g = NpRandom::from_seed(0);
        for (i, &bits) in SEED0_RANDOM.iter().enumerate() {
            let v = g.random();
            assert_eq!(v.to_bits(), bits, "draw {i}: {v}");
        }
    }

    #[test]
    fn np_rng_span_one_consumes_nothing() {
        let mut a = NpRandom::from_seed(7);
        let mut b = NpRandom::from_seed(7);
        for _ in 0..5 {
            assert_eq!(a.integers(3, 4), 3);
        }
        assert_eq!(a, b);
        assert_eq!(a.next_u64(), b.next_u64());
    }

    #[test]
    #[should_panic]
    fn np_rng_empty_range_panics() {
        NpRandom::from_seed(0).integers(5, 5);
    }

    /// numpy 2.4.6: `g = Generator(PCG64(SeedSequence(0)))`, `[int(g.integers(0, span)) for _ in range(12)]`, fresh `g` per span.
    const SEED0_SPANS: &[(i64, [i64; 12])] = &[
        (1, [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]),
        (2, [1, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 1]),
        (3, [2, 1, 1, 0, 0, 0, 0, 0, 0, 2, 1, 2]),
        (7, [5, 4, 3, 1, 2, 0, 0, 0, 1, 5, 4, 6]),
        (8, [6, 5, 4, 2, 2, 0, 0, 0, 1, 6, 5, 7]),
        (19, [16, 12, 9, 5, 5, 0, 1, 0, 3, 15, 12, 17]),
        (
            2147483648,
            [
                1826701615, 1367864807, 1097657232, 579362556, 661058652, 87989972, 161576974,
                35492827, 376383645, 1746484540, 1394609703, 1960127676,
            ],
        ),
        (
            3221225472,
            [
                2740052423, 2051797211, 1646485848, 131984958, 242365461, 53239240, 564575468,
                2091914554, 2940191514, 1622296031, 1954110612, 3126981555,
            ],
        ),
        (
            4294967295,
            [
                3653403230, 2735729614, 2195314464, 1158725111, 1322117303, 175979944, 323153948,
                70985653, 752767290, 3492969079, 2789219405, 3920255352,
            ],
        ),
        (
            4294967296,
            [
                3653403231, 2735729615, 2195314465, 1158725112, 1322117304, 175979945, 323153949,
                70985654, 752767291, 3492969080, 2789219406, 3920255353,
            ],
        ),
        (
            4294967297,
            [
                2735729616, 1158725112, 175979945, 70985654, 3492969080, 3920255354, 2605480818,
                3133163872, 2334851560, 4016105480, 3504064334, 11761768,
            ],
        ),
        (
            4294967301,
            [
                2735729619, 1158725113, 175979945, 70985654, 3492969084, 3920255358, 2605480820,
                3133163875, 2334851562, 4016105484, 3504064337, 11761768,
            ],
        ),
        (
            1099511627776,
            [
                700346781657,
                296633628802,
                45050865998,
                18172327443,
                894200084524,
                1003585370534,
                667003089280,
                802089951224,
                597721999265,
                1028123002767,
                897040469319,
                3011012779,
            ],
        ),
        (
            4611686018427387905,
            [
                2937467307694268568,
                1244171615822312904,
                76220265684581383,
                3750546991322993743,
                4209342133973288724,
                2797613725383355552,
                3364209090780767889,
                2507027772408799216,
                3762460428626562515,
                3954079314478742908,
                154886128057050439,
                3364941820570367198,
            ],
        ),
        (
            i64::MAX,
            [
                5874934615388537134,
                2488343231644625808,
                377914054924498011,
                152440531369162766,
                7501093982645987484,
                8418684267946577446,
                5595227450766711102,
                6728418181561535777,
                5014055544817598430,
                8624520845998120949,
                7524920857253125029,
                25258205892266071,
            ],
        ),
    ];
    /// numpy 2.4.6: one `g = Generator(PCG64(SeedSequence(42)))`, then for each `(low, high)` 4 calls `int(g.integers(low, high))` in order.
    const SEED42_NEG: &[(i64, i64, [i64; 4])] = &[
        (-5, 5, [-5, 2, 1, -1]),
        (-1, 0, [-1, -1, -1, -1]),
        (-100, -90, [-96, -92, -100, -94]),
        (
            -1099511627776,
            1099511627776,
            [-892413449625, 1045904612109, 574252277624, 629062059887],
        ),
        (
            i64::MIN,
            i64::MAX,
            [
                -6860092642535747310,
                -915217906097603219,
                -2383355780799197144,
                7872424528909669038,
            ],
        ),
        (
            i64::MIN,
            0,
            [
                -3284764492796631293,
                -1634735580015079333,
                -5133597914646405359,
                -7127464764654442339,
            ],
        ),
        (
            -1,
            i64::MAX,
            [
                5115141816626912272,
                588610295420051414,
                7633550208585727286,
                5826075755539127445,
            ],
        ),
        (
            i64::MIN,
            -9223372036854775789,
            [
                -9223372036854775805,
                -9223372036854775794,
                -9223372036854775795,
                -9223372036854775802,
            ],
        ),
        (
            9223372036854775799,
            i64::MAX,
            [
                9223372036854775799,
                9223372036854775806,
                9223372036854775802,
                9223372036854775806,
            ],
        ),
        (
            -2147483648,
            2147483648,
            [764156336, 1195648015, 1116259600, -1311516764],
        ),
        (
            -3,
            4294967293,
            [1562964500, 2004551444, 2137998390, 188135738],
        ),
    ];
    /// numpy 2.4.6: one `g = Generator(PCG64(SeedSequence(1)))`; ops in order: `I(low, high)` = `int(g.integers(low, high))`,
    /// `U` = `g.random()` (expected stored as f64 bits), `R` = `g.bit_generator.random_raw()` (expected as u64 bits in an i64).
    const MIXED_SEED1: &[Op] = &[
        Op::I(1, 4294967297, 2032329984),
        Op::I(63, 2068562936, 1058735273),
        Op::I(0, 5, 3),
        Op::I(0, 1638124515, 1556977881),
        Op::I(-531, 4294966765, 149690042),
        Op::I(-3, 1193866226125482449, 1132560535369766818),
        Op::R(0x4fd42fa03fcd72a9),
        Op::I(0, 4294967301, 1818173255),
        Op::I(0, 303648020, 43773780),
        Op::I(1, 9, 3),
        Op::I(-3, 20, 16),
        Op::I(0, 4294967296, 1103772362),
        Op::I(0, 19, 7),
        Op::I(-3, 13, 7),
        Op::I(-3, 0, -2),
        Op::R(0x070e1d3215f30262),
        Op::I(-3, 405244766939161030, 305357244110524724),
        Op::I(-3, 1, 0),
        Op::R(0x54694c3ad14a9948),
        Op::I(0, 19, 10),
        Op::I(0, 11, 4),
        Op::I(1, 4294967302, 1302211878),
        Op::I(0, 5, 3),
        Op::I(-756, -755, -756),
        Op::I(1, 1099511627777, 498626202656),
        Op::I(0, 19, 18),
        Op::I(0, 4294967296, 575704705),
        Op::I(0, 1099511627776, 443227415906),
        Op::I(0, 8, 7),
        Op::I(-3, 16, 0),
        Op::I(1, 5, 3),
        Op::I(-3, 252681255893244, 189603087858083),
        Op::I(-3, 13, 1),
        Op::I(-54854536324, -54854536283, -54854536322),
        Op::I(173, 4294967474, 2083879542),
        Op::I(0, 2, 0),
        Op::I(-3, 2, -3),
        Op::I(1013472346023, 1013472346039, 1013472346038),
        Op::I(1, 4, 3),
        Op::I(0, 3, 2),
        Op::I(0, 11, 1),
        Op::I(214, 218, 216),
        Op::I(0, 16, 4),
        Op::I(1, 3221225473, 2979411403),
        Op::I(1, 17, 5),
        Op::I(-554, -535, -541),
        Op::I(0, 5, 0),
        Op::U(0x3fef09a1052a528a),
        Op::I(0, 4294967296, 1808685358),
        Op::I(0, 4294967301, 497639016),
        Op::I(0, 1099511627776, 685534236012),
        Op::I(-45, 4294967256, 3335828534),
        Op::R(0x9cedc8ca5ce3d0d6),
        Op::U(0x3fed5a80b758bab1),
        Op::I(0, 3, 1),
        Op::I(0, 1609343446, 687693402),
        Op::I(458, 1099511628234, 581190041729),
        Op::I(0, 19, 0),
        Op::I(150045534725, 150045534736, 150045534734),
        Op::I(0, 1099511627776, 68554087262),
        Op::I(0, 1, 0),
        Op::I(0, 3393417084657950844, 2176293966029959169),
        Op::R(0xda46254cc523677a),
        Op::R(0x97cafb893700032a),
        Op::I(0, 1099511627776, 285980168141),
        Op::I(673, 2951453661235464856, 2478871390252162697),
        Op::I(990388893772, 2089900521548, 1550585539808),
        Op::I(0, 3221225472, 1479624445),
        Op::U(0x3fe05933a5558ecd),
        Op::I(0, 8, 7),
        Op::I(-3, 5, 3),
        Op::I(-3, -1, -3),
        Op::I(1, 2, 1),
        Op::I(0, 5, 0),
        Op::I(0, 2147483648, 1170534942),
        Op::I(0, 3, 2),
        Op::U(0x3fe5dd7c80623560),
        Op::R(0xc97f2f66c26e363e),
        Op::I(737247338892, 737247338903, 737247338901),
        Op::I(1, 6, 1),
        Op::U(0x3fe9acf79af1c4dc),
        Op::I(654707209812, 654707209828, 654707209817),
        Op::I(0, 4, 0),
        Op::I(-3, 1, -2),
        Op::I(0, 3221225472, 708667650),
        Op::I(0, 16, 13),
        Op::I(522, 570, 554),
        Op::I(-3, 4294967293, 3699184445),
        Op::I(-3, 3, 2),
        Op::I(0, 31, 27),
        Op::I(0, 1245173237293800796, 587609352964393901),
        Op::R(0x462809029e0f298e),
        Op::I(0, 1099511627776, 7797548011),
        Op::R(0xa54df6f0d6966090),
        Op::I(1, 1149370904, 291202825),
        Op::I(0, 4294967301, 3588742462),
        Op::I(-3, -1, -2),
        Op::I(0, 8, 7),
        Op::U(0x3fcb8c44d6bc2a08),
        Op::R(0xa3ab38a8b14a60c3),
        Op::I(0, 4010363181487485792, 3228562261923298479),
        Op::U(0x3feed6644c5f42f7),
        Op::I(0, 19, 5),
        Op::I(1, 6, 5),
        Op::I(0, 3221225472, 484874417),
        Op::I(0, 16, 0),
        Op::U(0x3feca18328eb0a4e),
        Op::I(-3, 4294967298, 1815555289),
        Op::I(0, 1099511627776, 648164371859),
        Op::I(0, 968543859, 467043847),
        Op::I(0, 5, 4),
        Op::U(0x3fe58cfbbfcfabd0),
        Op::I(-296872730627, -296872730625, -296872730627),
        Op::I(0, 3, 1),
        Op::I(0, 4294967296, 3947455563),
        Op::I(-3, -1, -2),
        Op::I(-950, -946, -947),
        Op::U(0x3fec562e992edc85),
        Op::I(-3, 3221225469, 236061985),
        Op::R(0x3edc836d44a2361e),
        Op::I(1, 153864043, 104547683),
        Op::I(1, 4294967297, 3300755377),
        Op::R(0x363050e0e37325dd),
        Op::I(0, 8, 6),
        Op::U(0x3fb00e48225083b8),
        Op::I(-3, 4294967298, 3545443162),
        Op::I(326017845071, 326017845075, 326017845074),
        Op::R(0x2a1d25f175eb5bc0),
        Op::I(0, 3212075148539928399, 1017386793391725766),
        Op::I(0, 16, 0),
        Op::I(1, 4294967297, 2969269958),
        Op::I(-3, 4294967298, 766960374),
        Op::I(0, 4, 2),
        Op::I(-347, 3221225125, 1276430095),
        Op::I(1, 3221225473, 1614543313),
        Op::U(0x3fd0ccb69fa89d4a),
        Op::I(0, 48, 0),
        Op::I(0, 2147483648, 1190527098),
        Op::U(0x3fbb1da7779c1e08),
        Op::R(0xa216c52d5d3855ca),
        Op::I(-631051761665, -631051761649, -631051761659),
        Op::I(0, 19, 14),
        Op::I(0, 4294967296, 1633909797),
        Op::I(970877680392, 975172647693, 973992794139),
        Op::R(0xa763c34d8135de72),
        Op::U(0x3fdb993813ca3314),
        Op::I(0, 8, 7),
        Op::I(1, 5, 4),
        Op::U(0x3fe43a736d0a1f6a),
        Op::I(0, 1099511627776, 890906071829),
        Op::I(58, 101, 69),
        Op::I(0, 3186707351123275613, 1732514921966437243),
        Op::I(0, 6, 2),
        Op::R(0x3240833ddfe18980),
        Op::I(0, 3221225472, 3208795374),
        Op::I(393493453010, 394460113801, 393568012017),
        Op::I(1, 4294967297, 1044602466),
        Op::I(0, 4, 0),
        Op::I(516842149764, 516842149775, 516842149766),
        Op::I(0, 1099511627776, 80473335631),
    ];
    /// numpy 2.4.6: one `g = Generator(PCG64(SeedSequence(100000)))`; ops in order: `I(low, high)` = `int(g.integers(low, high))`,
    /// `U` = `g.random()` (expected stored as f64 bits), `R` = `g.bit_generator.random_raw()` (expected as u64 bits in an i64).
    const MIXED_SEED100000: &[Op] = &[
        Op::I(0, 1, 0),
        Op::I(0, 1099511627776, 138466717480),
        Op::I(0, 1099511627776, 515160496741),
        Op::U(0x3fefebc2f1809d6d),
        Op::I(-631, -623, -631),
        Op::I(0, 1, 0),
        Op::R(0x033ced31b1a1cb54),
        Op::I(0, 4294967301, 2459023044),
        Op::I(-3, 2, 1),
        Op::I(0, 1, 0),
        Op::I(0, 8, 3),
        Op::I(-3, 513154169, 107937824),
        Op::R(0x341950cb1fb5cfcf),
        Op::I(-3, -1, -3),
        Op::R(0xef4a09e547cc0326),
        Op::I(0, 1, 0),
        Op::I(0, 19, 11),
        Op::I(1, 15, 14),
        Op::U(0x3fbf5e2560eab7f8),
        Op::I(1, 6, 5),
        Op::U(0x3fc7a51b22480bec),
        Op::I(-932990656855, -930843173207, -932286298859),
        Op::I(356, 357, 356),
        Op::I(0, 1099511627776, 950955038192),
        Op::I(0, 4294967296, 2206582941),
        Op::I(-444624965723, -442477482075, -443336390360),
        Op::I(219, 230, 226),
        Op::U(0x3fec733f3acc9a4f),
        Op::I(-3, 13, 7),
        Op::I(0, 15, 2),
        Op::I(-3, 1099511627773, 503184375612),
        Op::I(0, 2, 0),
        Op::I(1, 9, 1),
        Op::I(0, 4294967296, 3526063984),
        Op::I(0, 11, 3),
        Op::I(0, 1, 0),
        Op::I(0, 19, 11),
        Op::I(0, 4, 1),
        Op::U(0x3fdae9935a777f78),
        Op::I(-3, 5, 2),
        Op::I(-3, 2147483645, 385231376),
        Op::I(1, 5, 3),
        Op::I(-769, 2147482879, 1784462354),
        Op::I(0, 4294967301, 931919666),
        Op::I(0, 2, 0),
        Op::I(0, 1, 0),
        Op::I(-1049515264697, -1049515264692, -1049515264696),
        Op::I(-3, 28, 7),
        Op::I(-804, 4294966497, 2920989065),
        Op::I(-3, -2, -3),
        Op::U(0x3feec428ad3c1ca1),
        Op::I(-394086357835, -394086357831, -394086357834),
        Op::I(-540, 2147483108, 1418432570),
        Op::I(0, 3221225472, 2981767327),
        Op::I(0, 4, 2),
        Op::I(-757, -717, -754),
        Op::I(1, 9, 3),
        Op::I(1, 12, 4),
        Op::I(917618415370, 917618415374, 917618415371),
        Op::I(0, 16, 12),
        Op::I(-411, 777778211, 684242751),
        Op::I(0, 3, 0),
        Op::I(-3, 27, 26),
        Op::I(0, 4294967301, 3218947067),
        Op::I(1, 1498845406, 5771110),
        Op::I(1, 20, 7),
        Op::I(0, 1099511627776, 7435366091),
        Op::I(-1060303698468, -1060303698464, -1060303698468),
        Op::I(1, 9, 3),
        Op::I(774, 776, 774),
        Op::R(0xd7ffb6df5752d8a0),
        Op::I(0, 2147483648, 1397682797),
        Op::I(-3, 2, -1),
        Op::I(0, 1099511627776, 682829502624),
        Op::I(1, 3221225473, 623075314),
        Op::I(356, 357, 356),
        Op::I(0, 2147483648, 856933233),
        Op::I(-3, 16, 8),
        Op::I(115, 120, 118),
        Op::I(0, 19, 13),
        Op::I(-3, 1, -2),
        Op::I(0, 4294967296, 1590251035),
        Op::U(0x3fedee7e849856b7),
        Op::I(-3, 2147483645, 2034752653),
        Op::I(-784923653515, -784923653510, -784923653515),
        Op::I(552703859149, 556998826445, 554869265705),
        Op::R(0x9fd624bac2df2e6e),
        Op::I(0, 1863140503, 1700760311),
        Op::R(0x485115966f0ee6f7),
        Op::I(1, 20, 5),
        Op::I(0, 456628852552521476, 330170143601062732),
        Op::I(0, 11, 8),
        Op::I(1, 4294967302, 4268358126),
        Op::I(0, 1, 0),
        Op::I(0, 1099511627776, 336709173488),
        Op::I(-3, -1, -2),
        Op::I(0, 4294967301, 859484038),
        Op::I(0, 29, 21),
        Op::I(0, 4, 0),
        Op::I(-3, 4294967298, 3689135271),
        Op::I(1, 2147483649, 469449635),
        Op::I(0, 358291006, 158171983),
        Op::U(0x3fe632de3b0dc267),
        Op::I(-200, 1099511627576, 933466692873),
        Op::I(1, 4294967302, 2801517512),
        Op::I(0, 4294967296, 2643150388),
        Op::I(0, 2147483648, 1420125033),
        Op::I(-3, 2, -2),
        Op::R(0xe775aab84228c53e),
        Op::I(0, 16, 15),
        Op::I(0, 2147483648, 1817487177),
        Op::I(0, 19, 2),
        Op::I(-3, 4294967298, 2955950900),
        Op::I(696, 4294967997, 2962410202),
        Op::I(0, 1083074854040317860, 983230000581815704),
        Op::I(0, 11, 3),
        Op::I(0, 16, 2),
        Op::I(1, 6, 4),
        Op::I(1, 4, 1),
        Op::I(-178407290382, -178407290366, -178407290367),
        Op::I(0, 4294967301, 3956276747),
        Op::I(0, 2147483648, 1217831007),
        Op::I(708152719365, 708152719406, 708152719399),
        Op::I(-3, 2147483645, 1324997343),
        Op::I(0, 5, 0),
        Op::U(0x3fe1082321893dbe),
        Op::U(0x3fcc0d7eaf3a7974),
        Op::I(909, 913, 912),
        Op::I(0, 16, 14),
        Op::I(0, 8, 5),
        Op::I(0, 4, 2),
        Op::I(0, 2, 1),
        Op::U(0x3fb8cac7097ff460),
        Op::I(-3, 13, 3),
        Op::I(1, 1426152450, 356395701),
        Op::I(-3, -1, -2),
        Op::I(0, 5, 2),
        Op::I(0, 2147483648, 371995982),
        Op::R(0xf00b8d3a325d549f),
        Op::I(-3, 8, -1),
        Op::I(-3, -2, -3),
        Op::I(-576536899156, -576393215865, -576422625301),
        Op::I(718, 722, 720),
        Op::I(0, 19, 4),
        Op::I(-3, 2, 0),
        Op::I(0, 2147483648, 1787688664),
        Op::I(828389069569, 828389069588, 828389069579),
        Op::I(0, 2, 0),
        Op::U(0x3fe7877412f7ca4b),
        Op::I(0, 905281170, 148840761),
        Op::I(1, 6, 2),
        Op::I(1, 6, 5),
        Op::I(-814, 2147482834, 955844479),
        Op::U(0x3fefba1f985aeeb6),
        Op::I(762482694184, 762482694189, 762482694184),
        Op::I(0, 19, 1),
        Op::I(0, 16, 7),
        Op::I(0, 16, 8),
        Op::I(193226792860, 195374276508, 194521063653),
        Op::U(0x3fe715a1d6a30579),
    ];
    /// numpy 2.4.6: one `g = Generator(PCG64(SeedSequence(1099511627776)))`; ops in order: `I(low, high)` = `int(g.integers(low, high))`,
    /// `U` = `g.random()` (expected stored as f64 bits), `R` = `g.bit_generator.random_raw()` (expected as u64 bits in an i64).
    const MIXED_SEED2POW40: &[Op] = &[
        Op::I(0, 3221225472, 2971437600),
        Op::I(0, 11, 3),
        Op::I(-821, 1110738223, 881396227),
        Op::I(0, 5, 4),
        Op::I(-833924650449, -833924650411, -833924650438),
        Op::U(0x3fe6174c0e33b38a),
        Op::I(0, 2, 0),
        Op::I(1, 9, 4),
        Op::I(-11647701527, -11647701511, -11647701520),
        Op::I(-3, 8, 7),
        Op::I(0, 3, 2),
        Op::I(-3, 747590230, 359784955),
        Op::I(-3, -2, -3),
        Op::I(1, 5, 3),
        Op::I(0, 2, 1),
        Op::I(661229487495, 665524454796, 661740466581),
        Op::I(455400584560, 455400584564, 455400584560),
        Op::I(0, 4, 2),
        Op::R(0x14638c7ec917e5a7),
        Op::I(0, 290231099, 66159078),
        Op::I(0, 528148400, 131910786),
        Op::I(-3, 1096573243658386136, 834224642860317989),
        Op::I(-792, -781, -783),
        Op::I(-3, 33, 9),
        Op::I(-419190991448, -419190991437, -419190991440),
        Op::I(-437002827232, -437002827230, -437002827231),
        Op::I(0, 4, 1),
        Op::I(-347714809982, -347714809980, -347714809981),
        Op::I(-146795574042, -146795574031, -146795574037),
        Op::I(-631, -628, -631),
        Op::I(0, 5, 1),
        Op::I(0, 1, 0),
        Op::I(0, 4, 1),
        Op::I(1, 1099511627777, 777998808740),
        Op::I(506, 525, 508),
        Op::I(1, 2914449882272823233, 2241795119616515373),
        Op::I(-224531090636, -224531090625, -224531090628),
        Op::I(0, 3221225472, 1292661212),
        Op::I(0, 1, 0),
        Op::R(0xea2d2009517f2176),
        Op::I(-3, 2, 1),
        Op::I(-6, 5, 2),
        Op::I(-349, -330, -345),
        Op::I(2, 270230673, 97628952),
        Op::I(0, 5, 3),
        Op::I(0, 32, 29),
        Op::I(1, 4294967297, 2765166157),
        Op::I(0, 3221225472, 996092851),
        Op::I(0, 1099511627776, 877120097156),
        Op::U(0x3fb063bbcd0e4b50),
        Op::I(1, 2147483649, 667557744),
        Op::I(-3, 1099511627773, 215573714264),
        Op::I(1, 12, 8),
        Op::I(-189709209557, 1493503238302592820, 1464332587089632381),
        Op::I(0, 8, 5),
        Op::I(-888143787488, -888143787480, -888143787487),
        Op::I(970870255847, 970870255855, 970870255852),
        Op::I(-3, 1099511627773, 948897788917),
        Op::I(0, 2, 1),
        Op::I(-3, 3221225469, 2729497666),
        Op::I(1, 74755132, 16255274),
        Op::I(0, 3, 0),
        Op::I(0, 11, 0),
        Op::I(374966356566, 2746859391150340807, 160837064066768088),
        Op::I(-3, 1, -1),
        Op::U(0x3fea97d48e2b765f),
        Op::I(0, 8, 2),
        Op::I(554040615257, 554040615276, 554040615265),
        Op::U(0x3fd46c631e74f0c0),
        Op::I(-3, 13, 7),
        Op::I(0, 2, 0),
        Op::I(-458378468865, -454083501569, -454929213307),
        Op::I(-787825560802, -787825560797, -787825560798),
        Op::U(0x3fe1a595c2548f81),
        Op::I(0, 11, 9),
        Op::R(0x7d77ec142fbd4a06),
        Op::I(126653829962, 126653829966, 126653829963),
        Op::I(0, 19, 5),
        Op::I(0, 2147483648, 1648968270),
        Op::I(654, 1099511628430, 209284377104),
        Op::I(-3, 5, 3),
        Op::I(0, 5, 2),
        Op::I(-16, 3236509112628580461, 1567061984308424966),
        Op::I(-3, 4294967293, 3714690167),
        Op::I(-3, 5, 4),
        Op::I(0, 4, 3),
        Op::I(0, 7, 2),
        Op::I(-396772530894, 702739096882, -315833333126),
        Op::I(0, 1, 0),
        Op::I(339, 355, 349),
        Op::I(-249, 2542939193121310557, 542188150915762955),
        Op::I(1, 9, 7),
        Op::I(-3, 1099511627773, 434904321982),
        Op::I(-329405997586, -329405997575, -329405997585),
        Op::I(974905850645, 978127076117, 977667848593),
        Op::I(0, 1912039540137169480, 783405743523367235),
        Op::I(1, 6, 4),
        Op::I(1, 20, 14),
        Op::I(395, 1099511628171, 768105120808),
        Op::I(-593, -591, -593),
        Op::I(-608, -589, -601),
        Op::I(1, 5, 3),
        Op::I(0, 4294967301, 3570309113),
        Op::I(904641328296, 904641328300, 904641328298),
        Op::I(564, 568, 565),
        Op::U(0x3fe491c9655ab253),
        Op::I(0, 3, 1),
        Op::I(0, 1099511627776, 329189754631),
        Op::I(-686, -683, -684),
        Op::I(0, 2, 1),
        Op::U(0x3fcd56f384680554),
        Op::U(0x3fc47c01ae819a3c),
        Op::I(637, 1099511628413, 1093655980738),
        Op::I(-1047336586120, -1045189102472, -1046413347093),
        Op::I(1, 2002882411802588018, 1824301595795967261),
        Op::U(0x3fe24cf59c6dc2f3),
        Op::I(1, 20, 14),
        Op::U(0x3fd7f4265507536c),
        Op::I(-3, 13, 9),
        Op::R(0x7ef76d517b1d6b93),
        Op::I(0, 4294967301, 3245866613),
        Op::U(0x3fe7629e569dc419),
        Op::I(0, 3221225472, 2356430351),
        Op::I(1, 2147483649, 1707650489),
        Op::I(0, 11, 0),
        Op::R(0xc226562ff6b4aec7),
        Op::I(15, 4294967316, 988522361),
        Op::I(0, 16, 9),
        Op::I(0, 19, 18),
        Op::I(-3, 1099511627773, 830902592377),
        Op::I(0, 4294967296, 371010676),
        Op::I(1, 6, 2),
        Op::I(0, 5, 1),
        Op::I(0, 4294967301, 896181341),
        Op::I(706, 4294968002, 616389088),
        Op::I(0, 4, 1),
        Op::I(436, 1099511628212, 1062800440471),
        Op::I(0, 4294967301, 243433061),
        Op::I(-3, 1667216852613022725, 1428681316694027961),
        Op::I(0, 5, 3),
        Op::I(0, 11, 4),
        Op::I(0, 2147483648, 808359282),
        Op::I(0, 8, 4),
        Op::I(-3, 16, 7),
        Op::I(1, 3221225473, 1185206732),
        Op::I(0, 1, 0),
        Op::I(1, 5, 2),
        Op::I(0, 5, 4),
        Op::I(1, 5, 4),
        Op::I(1, 5, 4),
        Op::I(0, 30, 11),
        Op::I(-3, 2147483645, 1959748866),
        Op::I(0, 1, 0),
        Op::I(0, 1099511627776, 1015397056286),
        Op::I(0, 4294967296, 642220873),
        Op::I(724, 1099511628500, 896734867151),
        Op::I(-419, -408, -410),
        Op::I(0, 2579540140341779834, 275469904471666983),
        Op::I(0, 19, 0),
        Op::I(0, 3221225472, 207659235),
    ];
    /// numpy 2.4.6: `g = Generator(PCG64(SeedSequence(0)))`; `[g.random() for _ in range(6)]` as f64 bits (repr in the comment).
    const SEED0_RANDOM: &[u64] = &[
        0x3fe461fd79fb3850, // 0.6369616873214543
        0x3fd1442f7e20b674, // 0.2697867137638703
        0x3fa4fa7b529d9bd0, // 0.04097352393619469
        0x3f90ec9ed84d0bc0, // 0.016527635528529094
        0x3fea064f4f059bca, // 0.8132702392002724
        0x3fed354b2f34c803, // 0.9127555772777217
    ];
    /// numpy 2.4.6: `g = Generator(PCG64(SeedSequence(42)))`; 7 x `int(g.integers(0, 2**32))` (= next_uint32: low half, then buffered high half).
    const SEED42_U32: [u32; 7] = [
        383329928, 3324115917, 2811363265, 1884968545, 1859786276, 3687649986, 369133709,
    ];
}
