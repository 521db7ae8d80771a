//! Parameter masks: which FAPs or BAPs a frame sets (overview sections 2.1 and 3.2).

/// A set of parameter indices (0-based: FAP n is index n-1, BAP n is index n-1), large enough
/// for all 296 BAPs.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct ParamMask([u64; 5]);

impl ParamMask {
    /// The empty mask.
    pub const EMPTY: ParamMask = ParamMask([0; 5]);

    /// The mask with the given indices set.
    pub fn from_indices(indices: &[usize]) -> Self {
        let mut m = ParamMask::EMPTY;
        for &i in indices {
            m.set(i, true);
        }
        m
    }

    /// The mask with indices `0..n` set.
    pub fn first_n(n: usize) -> Self {
        let mut m = ParamMask::EMPTY;
        for i in 0..n.min(320) {
            m.set(i, true);
        }
        m
    }

    #[inline]
    pub fn get(&self, i: usize) -> bool {
        i < 320 && self.0[i >> 6] >> (i & 63) & 1 == 1
    }

    #[inline]
    pub fn set(&mut self, i: usize, on: bool) {
        assert!(i < 320, "parameter index {i} out of mask range");
        let bit = 1u64 << (i & 63);
        if on {
            self.0[i >> 6] |= bit;
        } else {
            self.0[i >> 6] &= !bit;
        }
    }

    /// Number of set indices.
    pub fn count(&self) -> usize {
        self.0.iter().map(|w| w.count_ones() as usize).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.0.iter().all(|w| *w == 0)
    }

    /// Union.
    pub fn union(&self, other: &ParamMask) -> ParamMask {
        let mut out = *self;
        for (a, b) in out.0.iter_mut().zip(other.0) {
            *a |= b;
        }
        out
    }

    /// The set indices in ascending order.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.0.iter().enumerate().flat_map(|(w, &word)| {
            let mut bits = word;
            std::iter::from_fn(move || {
                if bits == 0 {
                    return None;
                }
                let b = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                Some(w * 64 + b)
            })
        })
    }
}

impl std::fmt::Debug for ParamMask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_set().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_get_iter_count() {
        let mut m = ParamMask::EMPTY;
        for i in [0, 63, 64, 185, 295] {
            m.set(i, true);
        }
        assert!(m.get(63) && m.get(64) && !m.get(65));
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![0, 63, 64, 185, 295]);
        assert_eq!(m.count(), 5);
        m.set(63, false);
        assert_eq!(m.count(), 4);
        assert_eq!(ParamMask::first_n(68).count(), 68);
        assert!(!ParamMask::first_n(68).get(68));
    }
}
