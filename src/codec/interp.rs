//! Estimating unmasked FAPs for groups with `fap_mask_type == 2` ("masked, interpolate";
//! overview §2.1, `docs/BITSTREAM.md` §7). The standard's normative rule is not public; fbaview
//! follows the recommendation of §7.3, from the two implementations known:
//!
//! 1. left/right symmetry: an unmasked FAP whose mirror FAP (`FAP_LR_PAIRS`) is decoded in this
//!    plane takes the mirror's value (the reference-derived decoder's `interpolateLR`);
//! 2. otherwise inner/outer lips: an unmasked lip FAP takes its inner or outer twin's value
//!    (`FAP_INNER_OUTER_LIP`, Xface's `adjustFAPs`; 12 → 59 and 13 → 60 only inner to outer).
//!
//! Only FAPs of type-2 groups are estimated, and only from FAPs the plane really decoded; type-1
//! groups keep previous values, as the standard says. Documented in `docs/FORMATS.md`.

use crate::standard::fap::{FAP_INNER_OUTER_LIP, FAP_LR_PAIRS};

/// The FAPs (0-based index) an estimate may copy from, in order of preference.
fn sources(i: usize) -> impl Iterator<Item = usize> {
    let n = i as u8 + 1;
    let lr = FAP_LR_PAIRS.iter().filter_map(move |&(l, r)| {
        if l == n {
            Some(r)
        } else if r == n {
            Some(l)
        } else {
            None
        }
    });
    let lips = FAP_INNER_OUTER_LIP
        .iter()
        .enumerate()
        .filter_map(move |(k, &(inner, outer))| {
            let one_way = k >= 8;
            if inner == n && !one_way {
                Some(outer)
            } else if outer == n {
                Some(inner)
            } else {
                None
            }
        });
    lr.chain(lips).map(|m| usize::from(m) - 1)
}

/// Fills unmasked FAPs of type-2 groups. `decoded[i]` says FAP index `i` was decoded in this
/// plane (it becomes true for estimated ones); `faps` holds the values.
pub fn estimate(
    groups: &[Vec<usize>],
    mask_types: &[u8],
    decoded: &mut [bool; 68],
    faps: &mut [f32; 68],
) {
    let really = *decoded;
    for (g, members) in groups.iter().enumerate() {
        if mask_types.get(g) != Some(&2) {
            continue;
        }
        for &i in members {
            if i < 2 || really[i] {
                continue;
            }
            if let Some(src) = sources(i).find(|&s| really[s]) {
                faps[i] = faps[src];
                decoded[i] = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::part::PartKind;

    #[test]
    fn mirrors_left_right_then_inner_outer_only_in_type_2_groups() {
        let groups = PartKind::Fap.groups();
        let mut types = vec![1u8; 10];
        types[1] = 2; // group 2: inner lips, jaw
        types[7] = 2; // group 8: outer lips
        let mut decoded = [false; 68];
        let mut faps = [0f32; 68];
        // FAP 6 stretch_l_cornerlip decoded; FAP 7 (its mirror) not.
        decoded[5] = true;
        faps[5] = 120.0;
        // FAP 52 raise_b_midlip_o decoded; FAP 5 (inner twin) not.
        decoded[51] = true;
        faps[51] = -40.0;
        // FAP 32 (group 4, type 1) not decoded, mirror 31 decoded: must stay.
        decoded[30] = true;
        faps[30] = 77.0;
        estimate(&groups, &types, &mut decoded, &mut faps);
        assert!(decoded[6] && faps[6] == 120.0, "LR symmetry");
        assert!(decoded[4] && faps[4] == -40.0, "outer to inner");
        // FAP 53 (outer left corner, group 8): LR mirror 54 not decoded; inner twin 6 is.
        assert!(decoded[52] && faps[52] == 120.0, "inner to outer");
        assert!(!decoded[31], "type-1 groups keep their previous value");
        // FAP 13 -> 60 is one way: 60 decoded does not give 13 a value... (13's mirror 12 is
        // not decoded either).
        assert!(!decoded[12]);
    }
}
