//! The inspector's conventions section: the producer convention each track plays with, the
//! evidence the detection found in the file (or that the user chose it), what else fits and the
//! detection's note, and a choice per track that re-reads the animation at once
//! (`crate::convention`; `docs/FORMATS.md`, "Producer conventions").

use egui::RichText;

use crate::convention::{Choice, ConventionId, FileDetection};

/// Which track a row is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackSide {
    /// The FAP track.
    Face,
    /// The BAP track.
    Body,
}

/// One track's row: the file that brings it, what the detection found, what plays.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackConvention {
    /// Face or body.
    pub side: TrackSide,
    /// The file the track comes from, with its detection.
    pub file: FileDetection,
    /// The user's choice, when there is one.
    pub chosen: Option<ConventionId>,
}

impl TrackConvention {
    /// The convention the track plays with.
    #[cfg(test)]
    pub fn in_effect(&self) -> ConventionId {
        self.chosen.unwrap_or(self.file.detection.convention)
    }

    /// `vreng (version 3.2 with 186-entry masks: VREng's player)`, or `greta (chosen; the
    /// file points to vreng: …)`.
    pub fn summary(&self) -> String {
        let d = &self.file.detection;
        match self.chosen {
            Some(c) if c != d.convention => {
                format!("{c} (chosen; the file points to {})", d.line())
            }
            _ => d.line(),
        }
    }
}

/// The rows of the document's tracks: the face from the last file that brings one, the body
/// likewise (as the reading takes them).
pub fn tracks(files: &[FileDetection], choice: Choice) -> Vec<TrackConvention> {
    let face = files.iter().rev().find(|f| f.face);
    let body = files.iter().rev().find(|f| f.body);
    let mut out = Vec::new();
    if let Some(f) = face {
        out.push(TrackConvention {
            side: TrackSide::Face,
            file: f.clone(),
            chosen: choice.face,
        });
    }
    if let Some(f) = body {
        out.push(TrackConvention {
            side: TrackSide::Body,
            file: f.clone(),
            chosen: choice.body,
        });
    }
    out
}

/// Draws the section for the document's `files` and the conventions chosen; returns the choice
/// made (the viewer re-reads the animation with a new one through
/// [`super::app::App::set_conventions`]).
pub fn show(ui: &mut egui::Ui, files: &[FileDetection], chosen: Choice) -> Choice {
    let rows = tracks(files, chosen);
    if rows.is_empty() {
        return chosen;
    }
    let mut choice = chosen;
    egui::CollapsingHeader::new(RichText::new("Conventions").strong())
        .id_salt("conventions")
        .default_open(true)
        .show(ui, |ui| {
            for row in &rows {
                let (label, slot) = match row.side {
                    TrackSide::Face => ("Face", &mut choice.face),
                    TrackSide::Body => ("Body", &mut choice.body),
                };
                ui.horizontal(|ui| {
                    let name = ui.label(format!("{label} ({})", row.file.name));
                    let detected = row.file.detection.convention;
                    let selected = match *slot {
                        None => format!("{detected} (detected)"),
                        Some(c) => c.to_string(),
                    };
                    egui::ComboBox::from_id_salt(("convention", label))
                        .selected_text(selected)
                        .show_ui(ui, |ui| {
                            ui.selectable_value(slot, None, format!("{detected} (detected)"));
                            for c in ConventionId::ALL {
                                let fits = row.file.detection.fits.contains(&c);
                                let text = if fits {
                                    format!("{c}  (fits)")
                                } else {
                                    c.to_string()
                                };
                                ui.selectable_value(slot, Some(c), text)
                                    .on_hover_text(c.convention().player);
                            }
                        })
                        .response
                        .labelled_by(name.id);
                });
                ui.label(RichText::new(row.summary()).small());
                let d = &row.file.detection;
                if d.fits.len() > 1 {
                    let fits: Vec<&str> = d.fits.iter().map(|c| c.name()).collect();
                    ui.label(RichText::new(format!("fits {}", fits.join(", "))).small());
                }
                if let Some(note) = &d.note {
                    ui.label(
                        RichText::new(note)
                            .small()
                            .color(ui.visuals().warn_fg_color),
                    );
                }
            }
        });
    ui.separator();
    choice
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convention::Detection;

    fn file(name: &str, face: bool, body: bool, c: ConventionId) -> FileDetection {
        FileDetection {
            name: name.into(),
            face,
            body,
            version: None,
            mask_len: None,
            detection: Detection {
                convention: c,
                evidence: "because".into(),
                fits: vec![c],
                note: None,
            },
        }
    }

    #[test]
    fn each_track_comes_from_the_last_file_that_brings_it() {
        let files = [
            file("a.fap", true, false, ConventionId::Xface),
            file("b.bap", false, true, ConventionId::Vreng),
        ];
        let rows = tracks(&files, Choice::default());
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].side, TrackSide::Face);
        assert_eq!(rows[0].in_effect(), ConventionId::Xface);
        assert_eq!(rows[1].in_effect(), ConventionId::Vreng);
        assert_eq!(rows[1].summary(), "vreng (because)");
        let chosen = Choice {
            face: None,
            body: Some(ConventionId::Mpeg4),
        };
        let rows = tracks(&files, chosen);
        assert_eq!(rows[0].in_effect(), ConventionId::Xface);
        assert_eq!(rows[1].in_effect(), ConventionId::Mpeg4);
        assert_eq!(
            rows[1].summary(),
            "mpeg4 (chosen; the file points to vreng (because))"
        );
    }
}
