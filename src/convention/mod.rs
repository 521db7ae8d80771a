//! Producer conventions: everything that turns a file's numbers into joint rotations, root motion
//! and feature-point displacements, as the player its maker used read them.
//!
//! The overview fixes units and axes (`mpeg4`), but the public files were written for players that
//! read them their own way: VREng divides its angles by 1745 or 555 to get degrees and composes
//! each joint's rotations in its own order with its own signs; Greta turns every BAP
//! counter-clockwise about the body axis. A [`Convention`] is that reading as data (the tables
//! are in [`table`], each entry with its source); [`detect`] names the convention a file's own
//! bytes point to (version token, mask length, header quirks), with the evidence; and
//! [`Convention::pose_options`] turns a convention, a file version and its mask length into the
//! body reading the rig uses. The face side is a scale on FAP values per version.

mod detect;
pub mod table;

pub use detect::{Choice, Detection, FileDetection, Reading, detect, detect_each, detect_files};

use crate::anim::BapAngleUnit;
use crate::body::{JointTable, PoseOptions, RootTranslation};

/// The conventions fbaview knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ConventionId {
    /// The overview's own reading (the default for `.fba` and for files nothing identifies).
    #[default]
    Mpeg4,
    /// Greta's players (C++ and Java) and writers.
    Greta,
    /// VREng's player (`philippedax/vreng`).
    Vreng,
    /// Xface's player (`.fap` only).
    Xface,
}

impl ConventionId {
    /// Every convention, in the order `info` lists them.
    pub const ALL: [ConventionId; 4] = [
        ConventionId::Mpeg4,
        ConventionId::Greta,
        ConventionId::Vreng,
        ConventionId::Xface,
    ];

    /// The convention's table entry.
    pub fn convention(self) -> &'static Convention {
        table::get(self)
    }

    /// The name used on the command line and in `info`.
    pub fn name(self) -> &'static str {
        self.convention().name
    }
}

impl std::fmt::Display for ConventionId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ConventionId {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ConventionId::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = ConventionId::ALL.iter().map(|c| c.name()).collect();
                format!("unknown convention `{s}` (expected {})", names.join(", "))
            })
    }
}

/// The command line's `--convention NAME`: the names and, in `--help` and shell completions, whose
/// reading each is. An unknown name is refused by clap with the list of known ones.
impl clap::ValueEnum for ConventionId {
    fn value_variants<'a>() -> &'a [Self] {
        &ConventionId::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(self.convention().player))
    }
}

/// A value that depends on the header's version token.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ByVersion<T: 'static> {
    /// `(version, value)`: the first whose version equals the header's wins.
    pub versions: &'static [(&'static str, T)],
    /// For any other version, and for files without a header.
    pub otherwise: T,
}

impl<T: Copy> ByVersion<T> {
    /// The value for `version`.
    pub fn get(&self, version: Option<&str>) -> T {
        version
            .and_then(|v| self.versions.iter().find(|(k, _)| *k == v.trim()))
            .map_or(self.otherwise, |(_, t)| *t)
    }
}

/// A value that depends on the header's version token and the file's mask length (the two
/// things a player's reader decides its BAP numbering by).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ByLayout<T: 'static> {
    /// `(version, mask length, value)`: the first whose version equals the header's and whose
    /// mask length equals the file's wins; `None` matches anything.
    pub layouts: &'static [(Option<&'static str>, Option<usize>, T)],
    /// For any other file.
    pub otherwise: T,
}

impl<T: Copy> ByLayout<T> {
    /// The same value for every file.
    pub const fn always(t: T) -> Self {
        ByLayout {
            layouts: &[],
            otherwise: t,
        }
    }

    /// The value for a file with header version `version` and `mask_len`-entry masks.
    pub fn get(&self, version: Option<&str>, mask_len: Option<usize>) -> T {
        let version = version.map(str::trim);
        self.layouts
            .iter()
            .find(|(v, n, _)| {
                v.is_none_or(|v| version == Some(v)) && n.is_none_or(|n| mask_len == Some(n))
            })
            .map_or(self.otherwise, |(_, _, t)| *t)
    }
}

/// What each BAP number moves: the joints (axes, signs, order) and the root translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyTable {
    /// Joints, axes, signs and composition order.
    pub joints: JointTable,
    /// Root translation BAPs, unit and axes.
    pub translation: RootTranslation,
}

/// One producer's reading of BAP and FAP values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convention {
    /// Which convention.
    pub id: ConventionId,
    /// The name on the command line (`mpeg4`, `greta`, `vreng`, `xface`).
    pub name: &'static str,
    /// Whose reading it is, in a few words (`VREng's player`).
    pub player: &'static str,
    /// Where the reading is written: the producer's file and function, or the overview's section.
    pub source: &'static str,
    /// Unit of rotational BAP values, by header version.
    pub bap_angle_unit: ByVersion<BapAngleUnit>,
    /// What each BAP moves, by header version and mask length (a player whose numbering changed
    /// over its history has one table per numbering, chosen the way its readers chose).
    pub bap_tables: ByLayout<BodyTable>,
    /// Factor applied to FAP values before they move the face, by header version.
    pub fap_scale: ByVersion<f32>,
    /// `(from, to)` FAP numbers, applied in order to each frame: where FAP `to` is 0 and FAP
    /// `from` is not, `to` takes `from`'s value (Xface's inner/outer lip copies).
    pub fap_copies: &'static [(u8, u8)],
    /// Whether the convention reads `.bap` files (Xface plays faces only).
    pub reads_bap: bool,
}

/// A convention's face reading resolved for one header version: what [`FapReading::apply`] does
/// to each frame's FAP values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FapReading {
    /// Factor on every value.
    pub scale: f32,
    /// [`Convention::fap_copies`].
    pub copies: &'static [(u8, u8)],
}

impl FapReading {
    /// Values as written (the overview's reading).
    pub const AS_WRITTEN: FapReading = FapReading {
        scale: 1.0,
        copies: &[],
    };

    /// Whether [`apply`](Self::apply) leaves every value as it is.
    pub fn is_as_written(&self) -> bool {
        self.scale == 1.0 && self.copies.is_empty()
    }

    /// Applies the reading to one frame's FAP values (FAP n at `faps[n - 1]`).
    pub fn apply(&self, faps: &mut [f32]) {
        if self.scale != 1.0 {
            faps.iter_mut().for_each(|v| *v *= self.scale);
        }
        for &(from, to) in self.copies {
            let (f, t) = (usize::from(from) - 1, usize::from(to) - 1);
            if let (Some(&vf), Some(&vt)) = (faps.get(f), faps.get(t))
                && vt == 0.0
                && vf != 0.0
            {
                faps[t] = vf;
            }
        }
    }
}

impl Convention {
    /// The face reading for a file with header version `version`.
    pub fn fap_reading(&self, version: Option<&str>) -> FapReading {
        FapReading {
            scale: self.fap_scale.get(version),
            copies: self.fap_copies,
        }
    }

    /// Applies the face reading to one frame's FAP values (FAP n at `faps[n - 1]`).
    pub fn read_faps(&self, version: Option<&str>, faps: &mut [f32]) {
        self.fap_reading(version).apply(faps);
    }

    /// The body reading for a file with header version `version` and `mask_len`-entry masks.
    pub fn pose_options(&self, version: Option<&str>, mask_len: Option<usize>) -> PoseOptions {
        let table = self.bap_tables.get(version, mask_len);
        PoseOptions {
            joints: table.joints,
            angle_unit: self.bap_angle_unit.get(version),
            translation: table.translation,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BapMeaning;

    /// What a BAP number does follows the numbering the detected layout picks: VREng's old
    /// `3.2` files with 296-entry masks move the root by 170-172 and the head by 48-50; the
    /// standard reading names the table's joints (`docs/FORMATS.md`, "VREng's numbering").
    #[test]
    fn a_baps_meaning_follows_the_players_numbering() {
        let old = ConventionId::Vreng
            .convention()
            .pose_options(Some("3.2"), Some(296));
        assert_eq!(old.meaning(170), BapMeaning::Translation { along: 0 });
        assert_eq!(old.meaning(172), BapMeaning::Translation { along: 2 });
        assert_eq!(old.meaning(48), BapMeaning::Rotation { joint: "vc1" });
        assert_eq!(old.meaning(181), BapMeaning::Nothing);
        let new = ConventionId::Vreng
            .convention()
            .pose_options(Some("3.2"), Some(186));
        assert_eq!(new.meaning(181), BapMeaning::Translation { along: 0 });
        assert_eq!(new.meaning(51), BapMeaning::Rotation { joint: "vc1" });
        // VREng's player turns no vertebra between vc1 and vc4.
        assert_eq!(new.meaning(54), BapMeaning::Nothing);
        let mpeg4 = ConventionId::Mpeg4.convention().pose_options(None, None);
        assert_eq!(
            mpeg4.meaning(170),
            BapMeaning::Rotation {
                joint: crate::standard::bap::bap(170).unwrap().joint.unwrap()
            }
        );
        assert_eq!(mpeg4.meaning(183), BapMeaning::Translation { along: 2 });
        assert_eq!(mpeg4.meaning(200), BapMeaning::Nothing);
    }

    #[test]
    fn names_parse_and_round_trip() {
        for c in ConventionId::ALL {
            assert_eq!(c.name().parse::<ConventionId>(), Ok(c));
            assert_eq!(c.convention().id, c);
        }
        assert!("visage".parse::<ConventionId>().is_err());
        assert_eq!(ConventionId::default(), ConventionId::Mpeg4);
    }

    #[test]
    fn mpeg4_is_the_default_reading() {
        assert_eq!(
            ConventionId::Mpeg4
                .convention()
                .pose_options(Some("3.1"), Some(186)),
            PoseOptions::default()
        );
    }

    #[test]
    fn vreng_units_follow_the_version() {
        let v = ConventionId::Vreng.convention();
        assert_eq!(
            v.pose_options(Some("3.1"), Some(186)).angle_unit,
            BapAngleUnit::Deg1745
        );
        assert_eq!(
            v.pose_options(Some("3.2"), Some(186)).angle_unit,
            BapAngleUnit::Deg555
        );
        assert_eq!(v.fap_scale.get(Some("2.0")), 1.0 / 20.0);
        assert_eq!(v.fap_scale.get(Some("2.1")), 1.0);
        let m = ConventionId::Mpeg4.convention();
        assert_eq!(
            m.pose_options(Some("3.2"), Some(296)).angle_unit,
            BapAngleUnit::Rad1e5
        );
    }

    /// VREng's table follows its readers: `3.2` with 296 entries only the old ones read (old
    /// numbering, root translation at 170), `3.2` otherwise only the new ones, `3.1` both.
    #[test]
    fn vreng_tables_follow_version_and_mask_length() {
        let v = ConventionId::Vreng.convention();
        let joints = |version, len| v.pose_options(Some(version), len).joints;
        assert_eq!(joints("3.2", Some(296)), table::VRENG_OLD_TABLE.joints);
        assert_eq!(
            v.pose_options(Some("3.2"), Some(296)).translation.baps,
            [170, 171, 172]
        );
        assert_eq!(joints("3.2", Some(186)), table::VRENG_TABLE.joints);
        assert_eq!(joints("3.2", None), table::VRENG_TABLE.joints);
        assert_eq!(joints("3.1", Some(186)), table::VRENG_EITHER_TABLE.joints);
        assert_eq!(joints("3.1", Some(296)), table::VRENG_EITHER_TABLE.joints);
        assert_eq!(v.pose_options(None, None).translation.baps, [181, 182, 183]);
        // The other conventions have one table.
        let m = ConventionId::Mpeg4.convention();
        assert_eq!(
            m.pose_options(Some("3.2"), Some(296)),
            m.pose_options(None, None)
        );
    }

    #[test]
    fn xface_copies_outer_lip_values_onto_unset_inner_ones() {
        let x = ConventionId::Xface.convention();
        let mut faps = [0.0f32; 68];
        faps[51] = -300.0; // raise_b_midlip_o (52)
        faps[4] = 0.0; // raise_b_midlip (5) unset
        faps[11] = 40.0; // raise_l_cornerlip (12) -> raise_l_cornerlip_o (59)
        faps[58] = 0.0;
        x.read_faps(Some("2.1"), &mut faps);
        assert_eq!(faps[4], -300.0);
        assert_eq!(faps[58], 40.0);
        // One way only for the corners: 59 does not copy back onto 12.
        let mut faps = [0.0f32; 68];
        faps[58] = 25.0;
        x.read_faps(None, &mut faps);
        assert_eq!(faps[11], 0.0);
        let mut faps = [10.0f32; 68];
        ConventionId::Vreng
            .convention()
            .read_faps(Some("2.0"), &mut faps);
        assert!(faps.iter().all(|v| *v == 0.5));
    }
}
