//! The inspector: the parameters in effect at the playhead (the FAPs and BAPs the frame's masks
//! set, or every one set so far) with their values in file units and in millimetres or degrees,
//! FAP 1 and 2 by name with their blend, the picked joint or feature point and its parameters,
//! and the curve plot.

use egui::RichText;

use super::curves::{self, CurveCache, Curves, Param};
use super::lanes::Lanes;
use super::loading::Document;
use super::transport::Transport;
use crate::anim::Frame;
use crate::body::{BapMeaning, PoseOptions};
use crate::character::Character;
use crate::convention::{Choice, Reading};
use crate::standard::{self, bap::BapKind, fap::Fapu};

/// Degrees per angle unit (1e-5 rad) of FAPs 23-26 and 48-50 (`docs/BODY-AND-FACE.md` §4.3).
const DEG_PER_AU: f64 = 1e-5 * 180.0 / std::f64::consts::PI;

/// The inspector's own state.
#[derive(Debug, Clone, Default)]
pub struct InspectorPanel {
    /// The side panel is shown.
    pub open: bool,
    /// List every parameter set so far, not only those the frame in effect sets.
    pub show_all_set: bool,
    /// Parameters drawn in the curve plot.
    pub plotted: Vec<Param>,
    /// The panel's width (margins included) as last laid out, or remembered (issue #17) and
    /// given to the panel as its width when it is first laid out.
    pub width: Option<f32>,
    /// Sampled curves of the plotted parameters.
    pub curves: CurveCache,
}

/// What the inspector shows.
#[derive(Debug)]
pub struct Inspector<'a> {
    /// The animation shown (its conventions, its tracks for the curves).
    pub doc: &'a Document,
    /// What the curve cache is keyed by ([`super::app::App::doc_key`]).
    pub doc_key: (usize, u64),
    /// The frame in effect at the playhead.
    pub frame: &'a Frame,
    /// The conventions chosen per track.
    pub conventions: Choice,
    /// The character (its scale and face for physical units).
    pub character: Option<&'a Character>,
    /// The FAPs and BAPs of what is selected, and its title
    /// ([`super::app::App::selection_params`]).
    pub selection: Option<(Vec<u8>, Vec<u16>, String)>,
    /// The lanes the curves are sampled through.
    pub lanes: &'a Lanes,
    /// The playhead (a click in the curve plot moves it).
    pub transport: &'a mut Transport,
}

/// What the inspector asks of the viewer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InspectorOutcome {
    /// The conventions chosen in the conventions section.
    pub conventions: Choice,
    /// The selection was cleared.
    pub clear_selection: bool,
}

/// What physical values need from the `character` and the conventions of `reading`.
pub fn units(reading: &Reading, character: Option<&Character>) -> Units {
    let body = reading.pose_options();
    let mut units = Units {
        fap_scale: reading.fap_reading().scale,
        bap_degrees: body.angle_unit.radians_per_unit().to_degrees(),
        bap_mm: f64::from(body.translation.metres_per_unit) * 1000.0,
        body,
        ..Units::mpeg4()
    };
    if let Some(c) = character {
        units.mm_per_unit = 1000.0 / c.avatar.units_per_metre;
        units.fapu = c.face.as_ref().ok().map(|f| f.fapu());
    }
    units
}

/// One parameter row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The parameter.
    pub param: Param,
    /// Its name in the standard.
    pub name: &'static str,
    /// Value in file units.
    pub value: f32,
    /// The value in physical units (`"4.2 mm"`, `"-12.0°"`), when known.
    pub physical: Option<String>,
    /// What the parameter does under the convention in effect where that is not what its
    /// standard name says (`"root vertical translation"`, `"turns vc1"`, `"moves nothing"`).
    pub read_as: Option<String>,
    /// Set by the record in effect (not only earlier).
    pub active: bool,
}

/// What physical values need: the model's scale, the face's FAPU and the conventions' units.
#[derive(Debug, Clone, Copy)]
pub struct Units {
    /// Millimetres per model unit.
    pub mm_per_unit: f32,
    /// The face's neutral distances, when the model has a face.
    pub fapu: Option<crate::face::Fapu0>,
    /// The face convention's factor on FAP values (VREng's FAP 2.0: 1/20).
    pub fap_scale: f32,
    /// Degrees per rotational BAP unit under the body convention.
    pub bap_degrees: f64,
    /// Millimetres per translational BAP unit under the body convention.
    pub bap_mm: f64,
    /// The body convention's reading: what each BAP number does ([`PoseOptions::meaning`]).
    pub body: PoseOptions,
}

impl Units {
    /// The overview's units (1e-5 rad, mm, FAPs as written) on a model in metres.
    pub fn mpeg4() -> Units {
        Units {
            mm_per_unit: 1000.0,
            fapu: None,
            fap_scale: 1.0,
            bap_degrees: DEG_PER_AU,
            bap_mm: 1.0,
            body: PoseOptions::default(),
        }
    }
}

/// The FAP rows of `frame`: active ones, or every one set so far with `all`; `only` limits them
/// to those numbers.
pub fn fap_rows(frame: &Frame, units: Units, all: bool, only: Option<&[u8]>) -> Vec<Row> {
    let mask = if all {
        &frame.fap_set
    } else {
        &frame.fap_active
    };
    mask.iter()
        .filter(|&i| i >= 2)
        .filter_map(|i| standard::fap::fap(i as u8 + 1))
        .filter(|d| only.is_none_or(|o| o.contains(&d.number)))
        .map(|d| {
            let value = frame.fap(usize::from(d.number));
            let physical = match d.units {
                Fapu::Au => Some(format!(
                    "{:.2}°",
                    f64::from(value * units.fap_scale) * DEG_PER_AU
                )),
                Fapu::None => None,
                u => units.fapu.map(|f| {
                    let mm = value * units.fap_scale * f.unit(u) * units.mm_per_unit;
                    format!("{mm:.2} mm")
                }),
            };
            Row {
                param: Param::Fap(d.number),
                name: d.name,
                value,
                physical,
                read_as: None,
                active: frame.fap_active.get(usize::from(d.number) - 1),
            }
        })
        .collect()
}

/// The BAP rows of `frame` (as [`fap_rows`]), in degrees and millimetres under the body's
/// convention.
pub fn bap_rows(frame: &Frame, units: Units, all: bool, only: Option<&[u16]>) -> Vec<Row> {
    let mask = if all {
        &frame.bap_set
    } else {
        &frame.bap_active
    };
    mask.iter()
        .filter_map(|i| standard::bap::bap(i as u16 + 1))
        .filter(|d| only.is_none_or(|o| o.contains(&d.number)))
        .map(|d| {
            let value = frame.bap(usize::from(d.number));
            let meaning = units.body.meaning(d.number);
            let physical = match meaning {
                BapMeaning::Rotation { .. } => {
                    Some(format!("{:.2}°", f64::from(value) * units.bap_degrees))
                }
                BapMeaning::Translation { .. } => {
                    Some(format!("{:.1} mm", f64::from(value) * units.bap_mm))
                }
                BapMeaning::Nothing => None,
            };
            Row {
                param: Param::Bap(d.number),
                name: d.name,
                value,
                physical,
                read_as: read_as(d, meaning),
                active: frame.bap_active.get(usize::from(d.number) - 1),
            }
        })
        .collect()
}

/// What BAP `d` does under a reading, said where its standard name says something else.
fn read_as(d: &standard::bap::BapDef, meaning: BapMeaning) -> Option<String> {
    const ALONG: [&str; 3] = ["vertical", "lateral", "frontal"];
    let standard_meaning = match d.kind {
        BapKind::Rotation => d
            .joint
            .map_or(BapMeaning::Nothing, |joint| BapMeaning::Rotation { joint }),
        BapKind::Translation => BapMeaning::Translation {
            along: usize::from(d.number.saturating_sub(181)),
        },
        BapKind::Extension => BapMeaning::Nothing,
    };
    if meaning == standard_meaning {
        return None;
    }
    Some(match meaning {
        BapMeaning::Rotation { joint } => format!("turns {joint}"),
        BapMeaning::Translation { along } => format!("root {} translation", ALONG[along.min(2)]),
        BapMeaning::Nothing => "moves nothing".into(),
    })
}

/// `"aa" 70 % + "oh" 30 %` for FAP 1, `None` when no face record set it.
pub fn viseme_text(frame: &Frame) -> Option<String> {
    if !frame.fap_set.get(0) {
        return None;
    }
    let v = frame.viseme;
    let name = |n: u8| standard::viseme::viseme(n).map_or("?", |d| d.name);
    let w1 = f32::from(v.blend) / 63.0 * 100.0;
    Some(format!(
        "{} {:.0} % + {} {:.0} %  (blend {}/63)",
        name(v.select1),
        w1,
        name(v.select2),
        100.0 - w1,
        v.blend
    ))
}

/// `joy 63/63, surprise 10/63` for FAP 2.
pub fn expression_text(frame: &Frame) -> Option<String> {
    if !frame.fap_set.get(1) {
        return None;
    }
    let e = frame.expression;
    let name = |n: u8| standard::expression::expression(n).map_or("?", |d| d.name);
    Some(format!(
        "{} {}/63, {} {}/63",
        name(e.select1),
        e.intensity1,
        name(e.select2),
        e.intensity2
    ))
}

impl InspectorPanel {
    /// Draws the inspector of `cx`; returns what it asks of the viewer.
    pub fn show(&mut self, ui: &mut egui::Ui, cx: Inspector<'_>) -> InspectorOutcome {
        ui.heading("Inspector");
        let conventions = super::conventions::show(ui, &cx.doc.conventions, cx.conventions);
        let mut clear_selection = false;
        let frame = cx.frame;
        ui.label(format!(
            "frame {}   face record {}   body record {}",
            cx.transport.frame(),
            frame.face_frame.map_or("—".into(), |n| n.to_string()),
            frame.body_frame.map_or("—".into(), |n| n.to_string()),
        ));
        ui.checkbox(&mut self.show_all_set, "Every parameter set so far")
            .on_hover_text("Off: only those the frame in effect sets (its mask)");
        egui::Grid::new("highlevel").num_columns(2).show(ui, |ui| {
            ui.label("Viseme");
            ui.label(viseme_text(frame).unwrap_or_else(|| "—".into()));
            ui.end_row();
            ui.label("Expression");
            ui.label(expression_text(frame).unwrap_or_else(|| "—".into()));
            ui.end_row();
        });
        let units = units(&Reading::of(&cx.doc.conventions, conventions), cx.character);
        let all = self.show_all_set;
        let (faps, baps, title) = match cx.selection {
            None => (
                fap_rows(frame, units, all, None),
                bap_rows(frame, units, all, None),
                None,
            ),
            Some((f, b, t)) => (
                fap_rows(frame, units, true, Some(&f)),
                bap_rows(frame, units, true, Some(&b)),
                Some(t),
            ),
        };
        if let Some(t) = title {
            ui.horizontal(|ui| {
                ui.label(RichText::new(format!("Selected: {t}")).strong());
                if ui
                    .small_button("x")
                    .on_hover_text("Clear the selection")
                    .clicked()
                {
                    clear_selection = true;
                }
            });
        }
        ui.separator();
        let list_height = if self.plotted.is_empty() {
            (ui.available_height() - 40.0).max(120.0)
        } else {
            (ui.available_height() - 230.0).max(120.0)
        };
        let plotted = &mut self.plotted;
        egui::ScrollArea::vertical()
            .max_height(list_height)
            .auto_shrink([false, false])
            .show(ui, |ui| {
                rows_ui(ui, "FAPs", &faps, plotted);
                rows_ui(ui, "BAPs", &baps, plotted);
            });
        ui.separator();
        curves::show(
            ui,
            &mut self.curves,
            Curves {
                plotted: &mut self.plotted,
                doc_key: cx.doc_key,
                anim: &cx.doc.animation,
                lanes: cx.lanes,
                transport: cx.transport,
            },
        );
        InspectorOutcome {
            conventions,
            clear_selection,
        }
    }
}

/// Names longer than this many characters are shortened in the rows.
const NAME_CHARS: usize = 20;

/// `name` cut to [`NAME_CHARS`] with an ellipsis, or `None` when it fits.
fn short_name(name: &str) -> Option<String> {
    (name.chars().count() > NAME_CHARS).then(|| {
        let mut s: String = name.chars().take(NAME_CHARS - 1).collect();
        s.push('…');
        s
    })
}

fn rows_ui(ui: &mut egui::Ui, title: &str, rows: &[Row], plotted: &mut Vec<Param>) {
    ui.label(RichText::new(format!("{title} ({})", rows.len())).strong());
    if rows.is_empty() {
        ui.weak("none at this frame");
        return;
    }
    egui::Grid::new(title)
        .num_columns(5)
        .striped(true)
        .spacing([8.0, 2.0])
        .show(ui, |ui| {
            for r in rows {
                let mut on = plotted.contains(&r.param);
                if ui.checkbox(&mut on, "").on_hover_text("Plot").changed() {
                    if on {
                        plotted.push(r.param);
                    } else {
                        plotted.retain(|p| *p != r.param);
                    }
                }
                let number = match r.param {
                    Param::Fap(n) => u32::from(n),
                    Param::Bap(n) => u32::from(n),
                };
                let text = |s: String| {
                    let t = RichText::new(s).monospace();
                    if r.active { t } else { t.weak() }
                };
                ui.label(text(format!("{number:>3}")));
                // Long BAP names (`r_sternoclavicular_abduct`) are shortened so that the values
                // stay in a panel of the default width; the whole name is on hover.
                // A BAP the convention reads otherwise (VREng's old numbering) shows what it does
                // there, in italics; the standard name is on hover.
                match (&r.read_as, short_name(r.name)) {
                    (Some(read), _) => {
                        ui.label(text(read.clone()).italics())
                            .on_hover_text(format!(
                                "{} in the standard; under this convention: {read}",
                                r.name
                            ))
                    }
                    (None, Some(short)) => ui.label(text(short)).on_hover_text(r.name.to_string()),
                    (None, None) => ui.label(text(r.name.to_string())),
                };
                ui.label(text(format!("{:>8}", r.value)));
                ui.label(text(r.physical.clone().unwrap_or_default()));
                ui.end_row();
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{ParamMask, TrackBuilder, TrackKind};

    #[test]
    fn long_names_are_shortened_to_twenty_characters() {
        assert_eq!(short_name("r_elbow_flexion"), None);
        assert_eq!(short_name("raise_r_cornerlip_o_"), None);
        let s = short_name("r_sternoclavicular_abduct").expect("shortened");
        assert_eq!(s, "r_sternoclavicular_…");
        assert_eq!(s.chars().count(), NAME_CHARS);
    }

    #[test]
    fn rows_carry_units_and_names() {
        let mut face = TrackBuilder::new(TrackKind::Face, 25.0);
        face.push(
            0,
            ParamMask::from_indices(&[0, 2, 47]),
            &[10.0, 3.0, 63.0, 0.0, 512.0, 100_000.0],
        )
        .unwrap();
        let mut body = TrackBuilder::new(TrackKind::Body, 25.0);
        body.push(0, ParamMask::from_indices(&[38, 181]), &[157_080.0, 25.0])
            .unwrap();
        let anim = crate::anim::Animation {
            name: String::new(),
            face: Some(face.finish()),
            body: Some(body.finish()),
        };
        let f = anim.frame(0);
        let units = Units::mpeg4();
        let faps = fap_rows(&f, units, false, None);
        assert_eq!(faps.len(), 2);
        assert_eq!(faps[0].name, "open_jaw");
        assert_eq!(faps[0].physical, None);
        // FAP 48 head_pitch in AU.
        assert_eq!(faps[1].physical.as_deref(), Some("57.30°"));
        let baps = bap_rows(&f, units, false, None);
        assert_eq!(baps[0].name, "r_elbow_flexion");
        assert_eq!(baps[0].physical.as_deref(), Some("90.00°"));
        assert_eq!(baps[1].physical.as_deref(), Some("25.0 mm"));
        assert!(viseme_text(&f).unwrap().starts_with("aa 100 % + TH 0 %"));
        assert_eq!(expression_text(&f), None);
        assert!(baps.iter().all(|r| r.read_as.is_none()));
    }

    /// Under VREng's old numbering (a `3.2` file with 296-entry masks) BAP 170 moves the root:
    /// its row says so and gives millimetres at VREng's 1/300 m, not a finger's degrees.
    #[test]
    fn rows_name_what_a_bap_does_under_the_players_numbering() {
        let mut body = TrackBuilder::new(TrackKind::Body, 10.0);
        // BAP 4 (old and new: l_hip_flexion), 170 (old TR_VERTICAL), 54 (C2 in the new
        // numbering: VREng's player turns no C2).
        body.push(
            0,
            ParamMask::from_indices(&[3, 53, 169]),
            &[-50_000.0, 1000.0, -90.0],
        )
        .unwrap();
        let anim = crate::anim::Animation {
            name: String::new(),
            face: None,
            body: Some(body.finish()),
        };
        let f = anim.frame(0);
        let reading = Reading {
            face: (crate::convention::ConventionId::Mpeg4, None),
            body: (
                crate::convention::ConventionId::Vreng,
                Some("3.2".into()),
                Some(296),
            ),
        };
        let units = units(&reading, None);
        let baps = bap_rows(&f, units, false, None);
        let row = |n: u16| baps.iter().find(|r| r.param == Param::Bap(n)).unwrap();
        assert_eq!(row(4).read_as, None);
        // VREng divides 3.2 angles by 555 to get degrees: −50000 is a sitting hip, −90.09°.
        assert_eq!(row(4).physical.as_deref(), Some("-90.09°"));
        assert_eq!(row(170).name, "r_index3_flexion");
        assert_eq!(
            row(170).read_as.as_deref(),
            Some("root vertical translation")
        );
        assert_eq!(row(170).physical.as_deref(), Some("-300.0 mm"));
        assert_eq!(row(54).read_as.as_deref(), Some("moves nothing"));
        assert_eq!(row(54).physical, None);
    }
}
