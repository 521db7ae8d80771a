//! Stream-level fields that the FBA bitstream (`docs/BITSTREAM.md` §4) and the `.epf` encoder
//! parameter files (overview Annex C) both carry: the frame rate, the time code and a group's
//! mask. They live here, in the hub both sides use, so that neither the codec nor the text
//! formats depend on the other.

/// `frame_rate seconds frequency_offset` (`FRR`, `BRR`; overview section 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRate {
    /// `frame_rate`, 0–255.
    pub rate: u8,
    /// `seconds`, 0–15: the fractional part in sixteenths.
    pub seconds: u8,
    /// `frequency_offset`: multiply by 1000/1001 (NTSC).
    pub frequency_offset: bool,
}

impl FrameRate {
    /// `(frame_rate + seconds/16)`, times 1000/1001 with the frequency offset, in floating
    /// point (the reference's integer division bug is not reproduced; `docs/BITSTREAM.md` §9).
    pub fn fps(&self) -> f64 {
        let base = f64::from(self.rate) + f64::from(self.seconds) / 16.0;
        if self.frequency_offset {
            base * 1000.0 / 1001.0
        } else {
            base
        }
    }
}

/// `TC h m marker s`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimeCode {
    pub hours: u8,
    pub minutes: u8,
    pub marker: bool,
    pub seconds: u8,
}

/// A group's mask type and, for types 1 and 2, its group mask in member order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GroupMask {
    /// `fap_mask_type` / `bap_mask_type`: 0 none, 1 masked (keep), 2 masked (interpolate;
    /// FAPs only), 3 all.
    pub mask_type: u8,
    /// One flag per group member when `mask_type` is 1 or 2, empty otherwise.
    pub mask: Vec<bool>,
}
