//! Deterministic mutation fuzzing on stable Rust, shared by the parser tests of every layer
//! (text maps and layout ids in world, datasets in tasks, configs and weight files in agents):
//! a seeded case stream ([`Mix`]), byte-level mutations of a valid input
//! ([`mutate_bytes`]) and the case count ([`cases`], `FNAV_FUZZ_CASES` for more). A case
//! that fails is reproduced by its index alone.

/// SplitMix64 as a stream: picks the cases, the same on every machine.
#[derive(Clone, Debug)]
pub struct Mix(pub u64);

impl Mix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// One of `from` (which must not be empty).
    pub fn pick<'a, T: ?Sized>(&mut self, from: &[&'a T]) -> &'a T {
        from[self.below(from.len())]
    }
}

/// The number of cases a fuzz test runs: `FNAV_FUZZ_CASES` when set, else `default`.
pub fn cases(default: u64) -> u64 {
    std::env::var("FNAV_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One mutation of `bytes`, chosen by `m`: bits flipped, a run set to 0x00 or 0xFF, the input
/// cut short, a block repeated or dropped, random bytes over a run, or a little-endian `u32`
/// field made 0, 1 or huge (a header's length, a shape, an offset). An empty input stays empty.
pub fn mutate_bytes(bytes: &mut Vec<u8>, m: &mut Mix) {
    let n = bytes.len();
    if n == 0 {
        return;
    }
    let run = |m: &mut Mix, i: usize, max: usize| (1 + m.below(max)).min(n - i);
    match m.next_u64() % 7 {
        0 => {
            for _ in 0..1 + m.below(4) {
                let i = m.below(n);
                bytes[i] ^= 1 << m.below(8);
            }
        }
        1 => {
            let i = m.below(n);
            let len = run(m, i, 8);
            let v = if m.next_u64().is_multiple_of(2) {
                0x00
            } else {
                0xFF
            };
            bytes[i..i + len].fill(v);
        }
        2 => bytes.truncate(m.below(n)),
        3 => {
            let i = m.below(n);
            let len = run(m, i, 64);
            let block = bytes[i..i + len].to_vec();
            bytes.splice(i..i, block);
        }
        4 => {
            let i = m.below(n);
            let len = run(m, i, 64);
            bytes.drain(i..i + len);
        }
        5 => {
            let i = m.below(n);
            let len = run(m, i, 16);
            for b in &mut bytes[i..i + len] {
                *b = m.next_u64() as u8;
            }
        }
        _ => {
            if n >= 4 {
                let i = m.below(n - 3);
                let v: u32 = [0, 1, u32::MAX, 0x7FFF_FFFF, 1 << 20][m.below(5)];
                bytes[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_splitmix64_and_mutations_change_the_input() {
        // Vigna's splitmix64.c seeded with 0: first output.
        assert_eq!(Mix(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let original: Vec<u8> = (0..=255).collect();
        let mut m = Mix(5);
        let changed = (0..200)
            .filter(|_| {
                let mut b = original.clone();
                mutate_bytes(&mut b, &mut m);
                b != original
            })
            .count();
        assert!(
            changed >= 190,
            "only {changed} of 200 mutations changed the input"
        );
        let mut empty = Vec::new();
        mutate_bytes(&mut empty, &mut m);
        assert!(empty.is_empty());
    }
}
