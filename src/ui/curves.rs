//! Curve plots of chosen FAPs and BAPs over the whole animation (after the lanes' enable, solo
//! and offset), with the playhead; clicking in the plot moves the playhead.

use egui::Color32;
use egui_plot::{Legend, Line, Plot, VLine};

use super::lanes::Lanes;
pub use super::session::Param;
use super::transport::Transport;
use crate::anim::Animation;

/// Samples per curve at most (long animations are decimated evenly).
const MAX_SAMPLES: u64 = 2000;

/// Sampled curves for one document, lane setting and parameter list.
#[derive(Debug, Clone, Default)]
pub struct CurveCache {
    key: Option<((usize, u64), Lanes, Vec<Param>)>,
    /// Frames between samples.
    step: u64,
    /// `(frame, value)` per plotted parameter.
    pub series: Vec<Vec<[f64; 2]>>,
}

impl CurveCache {
    /// Samples `params` over `anim` unless the cache already holds them.
    pub fn update(
        &mut self,
        doc_id: (usize, u64),
        anim: &Animation,
        lanes: &Lanes,
        params: &[Param],
    ) {
        let key = (doc_id, *lanes, params.to_vec());
        if self.key.as_ref() == Some(&key) {
            return;
        }
        let n = anim.frame_count();
        let step = n.div_ceil(MAX_SAMPLES).max(1);
        // A document that grew in place (a live take) keeps the samples it had when they fall
        // on the same grid: only the new frames are sampled.
        let grew = self.key.as_ref().is_some_and(|(id, l, p)| {
            id.0 == doc_id.0 && id.1 < doc_id.1 && l == lanes && p == params && step == self.step
        });
        self.key = Some(key);
        self.step = step;
        let mut i = 0;
        if grew {
            i = self
                .series
                .first()
                .and_then(|s| s.last())
                .map_or(0, |p| p[0] as u64 + step);
        } else {
            self.series = vec![Vec::new(); params.len()];
        }
        if params.is_empty() {
            return;
        }
        while i < n {
            let f = lanes.compose(anim, i);
            for (s, p) in self.series.iter_mut().zip(params) {
                s.push([i as f64, f64::from(p.value(&f))]);
            }
            i += step;
        }
    }
}

/// Colours of the curves, in order.
const COLOURS: [Color32; 6] = [
    Color32::from_rgb(240, 120, 60),
    Color32::from_rgb(80, 170, 250),
    Color32::from_rgb(120, 210, 100),
    Color32::from_rgb(230, 90, 200),
    Color32::from_rgb(240, 210, 70),
    Color32::from_rgb(150, 150, 250),
];

/// What the curve plot shows and changes.
#[derive(Debug)]
pub struct Curves<'a> {
    /// The parameters plotted (cleared by "Clear plot").
    pub plotted: &'a mut Vec<Param>,
    /// What the cache is keyed by ([`super::app::App::doc_key`]).
    pub doc_key: (usize, u64),
    /// The animation sampled.
    pub anim: &'a Animation,
    /// The lanes it is sampled through.
    pub lanes: &'a Lanes,
    /// The playhead (a click in the plot moves it).
    pub transport: &'a mut Transport,
}

/// Draws the plot of the chosen parameters, sampled into `cache`.
pub fn show(ui: &mut egui::Ui, cache: &mut CurveCache, cx: Curves<'_>) {
    if cx.plotted.is_empty() {
        ui.weak("Tick the box beside a parameter to plot its curve.");
        return;
    }
    cache.update(cx.doc_key, cx.anim, cx.lanes, cx.plotted);
    let playhead = cx.transport.position();
    let last = cx.transport.frame_count().saturating_sub(1) as f64;
    let response = Plot::new("curves")
        .height(180.0)
        .legend(Legend::default())
        .include_x(0.0)
        .include_x(last)
        .x_axis_label("frame")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .show(ui, |plot| {
            for (k, (p, s)) in cx.plotted.iter().zip(&cache.series).enumerate() {
                plot.line(
                    Line::new(p.label(), s.clone())
                        .color(COLOURS[k % COLOURS.len()])
                        .width(1.5),
                );
            }
            plot.vline(
                VLine::new("playhead", playhead)
                    .color(Color32::from_rgb(230, 70, 60))
                    .width(1.5),
            );
            plot.pointer_coordinate()
        });
    if response.response.clicked()
        && let Some(p) = response.inner
    {
        cx.transport.playing = false;
        cx.transport.seek(p.x);
    }
    if ui.small_button("Clear plot").clicked() {
        cx.plotted.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caches_and_samples_the_demo() {
        let doc = super::super::loading::Document::demo().unwrap();
        let mut c = CurveCache::default();
        // raise_l_i_eyebrow and r_elbow_flexion both move in the demo.
        let params = [Param::Fap(31), Param::Bap(39)];
        c.update((1, 0), &doc.animation, &Lanes::default(), &params);
        assert_eq!(c.series.len(), 2);
        assert_eq!(c.series[0].len() as u64, doc.animation.frame_count());
        assert!(c.series[0].iter().any(|p| p[1] != 0.0));
        assert!(c.series[1].iter().any(|p| p[1] != 0.0));
        assert_eq!(Param::Fap(3).label(), "FAP 3 open_jaw");
    }

    /// A document that grows in place is sampled for its new frames only, and the result is
    /// what sampling it whole gives.
    #[test]
    fn a_growing_document_samples_its_new_frames() {
        let whole = super::super::loading::Document::demo().unwrap();
        let face = whole.animation.face.as_ref().unwrap();
        let params = [Param::Fap(31), Param::Fap(3)];
        let mut grown = CurveCache::default();
        let mut anim = Animation {
            face: Some(crate::anim::Track::new(face.kind(), face.fps())),
            ..Animation::default()
        };
        let mut b = crate::anim::TrackBuilder::new(face.kind(), face.fps());
        for (rev, i) in (0..face.len()).enumerate() {
            let f = face.frame(i);
            b.push(f.number, *f.mask, f.values).unwrap();
            anim.face
                .as_mut()
                .unwrap()
                .append(&b.snapshot_since(i))
                .unwrap();
            grown.update((7, rev as u64), &anim, &Lanes::default(), &params);
        }
        let mut fresh = CurveCache::default();
        fresh.update((8, 0), &anim, &Lanes::default(), &params);
        assert_eq!(grown.series, fresh.series);
    }
}
