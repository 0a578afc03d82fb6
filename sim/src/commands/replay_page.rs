//! A replay's page and the figures' data of its ticks: drawn by `paddysim replay` from
//! the replay in memory, and by `paddysim report DIR` ([`super::pages`]) from the files
//! it wrote; shared so that neither command reaches into the other.

use super::format::cm;
use anyhow::{Context, Result};
use controller::config::ControllerConfig;
use controller::uturn::Mode;
use reports::figures::offset::OffsetFigure;
use reports::figures::track::TrackFigure;
use reports::html::{Block, Page, Section};
use reports::trace::{RunTrace, TraceSample};
use sim::replay::capture_replay::{self, ReplaySummary};
use std::path::Path;

/// The compare figure's caption, against the run `name`.
pub fn compare_caption(name: &str) -> String {
    format!(
        "The capture against {name}, along the line: the fixes' XTE and the simulated \
         machine's true offset."
    )
}

/// A replay directory's `report.html` again (`paddysim report DIR`): the track and offset
/// figures drawn again from its `log.csv` and `config.json`, so it works after
/// `--no-figures` too; the compare figure, which needs the run that `--compare` named (the
/// replay does not record it), is taken as drawn, when it is there.
pub fn report_page(dir: &Path) -> Result<Page> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))
    };
    let s: ReplaySummary = serde_json::from_str(&read("summary.json")?)
        .with_context(|| format!("{}: not a replay's summary.json", dir.display()))?;
    let config: ControllerConfig = serde_json::from_str(&read("config.json")?)
        .with_context(|| format!("{}: not a controller's config.json", dir.display()))?;
    let ticks = figure_ticks_of_log(&dir.join("log.csv"))?;
    let tr = trace(
        &ticks,
        &config,
        &format!("replay of {}", s.capture),
        capture_fix_rate_hz(&s),
    );
    let mut figures = vec![
        Block::Figure {
            caption: TRACK_CAPTION.into(),
            png: reports::render::png(&TrackFigure::new(&tr))?,
        },
        Block::Figure {
            caption: OFFSET_CAPTION.into(),
            png: reports::render::png(&OffsetFigure::new(&tr))?,
        },
    ];
    let compare = dir.join("compare.png");
    if compare.is_file() {
        figures.push(Block::Figure {
            caption: compare_caption("the run given to --compare"),
            png: std::fs::read(&compare)
                .with_context(|| format!("cannot read {}", compare.display()))?,
        });
    }
    // `paddysim report` adds the provenance footer itself.
    let mut page = page(&s, figures, dir)?;
    page.footer.clear();
    Ok(page)
}

/// The page of a replay: its metrics, `figures` and summary.
pub fn page(s: &ReplaySummary, figures: Vec<Block>, out: &Path) -> Result<Page> {
    let title = format!("replay of {}", s.capture);
    let c = &s.counts;
    let m = &s.metrics;
    let row = |a: &str, b: String, u: &str| vec![a.to_string(), b, u.to_string()];
    let page = Page {
        footer: super::provenance::read(out)?
            .map(|p| vec![p.footer()])
            .unwrap_or_default(),
        title: title.clone(),
        subtitle: format!(
            "the line from {}: A {:.7}, {:.7} → B {:.7}, {:.7} ({:.1} m)",
            s.line.from, s.line.a[0], s.line.a[1], s.line.b[0], s.line.b[1], s.line.length_m
        ),
        sections: vec![
            Section {
                heading: "Metrics".into(),
                blocks: vec![Block::Table {
                    header: vec!["metric".into(), "value".into(), "unit".into()],
                    rows: vec![
                        row("XTE of the fixes: RMS", cm(m.xte_gps.rms_m), "cm"),
                        row("XTE: max − min", cm(m.xte_gps.max_min_m), "cm"),
                        row("XTE: fixes on the line", m.xte_gps.n.to_string(), ""),
                        row(
                            "controller's offset in row mode: RMS",
                            cm(m.est_offset.rms_m),
                            "cm",
                        ),
                        row("duration", format!("{:.1}", s.duration_s), "s"),
                        row(
                            "distance between fixes",
                            format!("{:.1}", s.distance_m),
                            "m",
                        ),
                        row(
                            "lines / sentences read / skipped / refused",
                            format!("{} / {} / {} / {}", c.lines, c.read, c.skipped, c.refused),
                            "",
                        ),
                        row(
                            "attitude samples (refused)",
                            format!("{} ({})", c.attitude_samples, c.attitude_refused),
                            "",
                        ),
                    ],
                }],
            },
            Section {
                heading: "Figures".into(),
                blocks: figures,
            },
            Section {
                heading: "Summary".into(),
                blocks: vec![Block::Code {
                    caption: "summary.json (click to open)".into(),
                    text: serde_json::to_string_pretty(s)?,
                }],
            },
        ],
    };
    Ok(page)
}
/// The replay as the track and offset figures take it. A capture has no ground truth: the
/// "true" track and offset are the receiver's fix, the steering reached is the
/// potentiometer's reading where the capture has one, else the command.
/// What the figures take of one controller tick, from the replay or from its `log.csv`.
pub struct FigureTick {
    pub t_s: f64,
    pub est_xy_m: Option<[f64; 2]>,
    pub following_row: bool,
    pub offset_m: Option<f64>,
    pub steer_target_rad: f64,
    pub steer_measured_rad: Option<f64>,
    pub gps_xy_m: Option<[f64; 2]>,
    pub xte_m: Option<f64>,
}

impl FigureTick {
    pub fn of(t: &capture_replay::ReplayTick) -> Self {
        let s = &t.status;
        FigureTick {
            t_s: s.t_s,
            est_xy_m: s.estimate.map(|e| [e[0], e[1]]),
            following_row: s.mode == Mode::RowFollowing,
            offset_m: s.offset_m,
            steer_target_rad: s.steer_target_rad,
            steer_measured_rad: s.steer_measured_rad,
            gps_xy_m: t.gps_xy_m,
            xte_m: t.xte_m,
        }
    }
}

/// The ticks of a replay's `log.csv` (its header names the columns).
fn figure_ticks_of_log(path: &Path) -> Result<Vec<FigureTick>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))
    };
    let [t, x, y, mode, offset, steer, gx, gy, xte, measured] = [
        "t_s",
        "x_m",
        "y_m",
        "mode",
        "offset_m",
        "steer_target_rad",
        "gps_x_m",
        "gps_y_m",
        "xte_m",
        "steer_measured_rad",
    ]
    .map(col);
    let [t, x, y, mode, offset, steer, gx, gy, xte, measured] = [
        t?, x?, y?, mode?, offset?, steer?, gx?, gy?, xte?, measured?,
    ];
    lines
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(i, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            let cell = |c: usize| -> Result<Option<f64>> {
                match cells.get(c).copied().unwrap_or_default() {
                    "" => Ok(None),
                    v => v.parse().map(Some).with_context(|| {
                        format!("{} line {}: {} = {v:?}", path.display(), i + 2, header[c])
                    }),
                }
            };
            let pair = |a: usize, b: usize| -> Result<Option<[f64; 2]>> {
                Ok(cell(a)?.zip(cell(b)?).map(|(a, b)| [a, b]))
            };
            Ok(FigureTick {
                t_s: cell(t)?.unwrap_or(0.0),
                est_xy_m: pair(x, y)?,
                following_row: cells.get(mode) == Some(&Mode::RowFollowing.as_str()),
                offset_m: cell(offset)?,
                steer_target_rad: cell(steer)?.unwrap_or(0.0),
                steer_measured_rad: cell(measured)?,
                gps_xy_m: pair(gx, gy)?,
                xte_m: cell(xte)?,
            })
        })
        .collect()
}

/// The capture's fix rate: its fixes over its duration, Hz (the ticks, at the control rate,
/// see at most one fix each, which would draw a 10 Hz receiver as a 5 Hz one).
pub fn capture_fix_rate_hz(s: &capture_replay::ReplaySummary) -> Option<f64> {
    (s.counts.fixes >= 2 && s.duration_s > 0.0).then(|| (s.counts.fixes - 1) as f64 / s.duration_s)
}

pub fn trace(
    ticks: &[FigureTick],
    config: &ControllerConfig,
    title: &str,
    fix_rate_hz: Option<f64>,
) -> RunTrace {
    let plan = config.field.pass_plan();
    let mut distance_m = 0.0;
    let mut last: Option<[f64; 2]> = None;
    let samples = ticks
        .iter()
        .filter_map(|t| {
            let p = t.gps_xy_m?;
            if let Some(q) = last {
                distance_m += (p[0] - q[0]).hypot(p[1] - q[1]);
            }
            last = Some(p);
            Some(TraceSample {
                t_s: t.t_s,
                distance_m,
                true_xy_m: p,
                gps_xy_m: Some(p),
                est_xy_m: t.est_xy_m,
                following_row: t.following_row && t.xte_m.is_some(),
                true_offset_m: t.xte_m.unwrap_or(0.0),
                est_offset_m: t.offset_m,
                steer_cmd_rad: t.steer_target_rad,
                steer_true_rad: t.steer_measured_rad.unwrap_or(t.steer_target_rad),
            })
        })
        .collect();
    RunTrace {
        title: title.to_string(),
        samples,
        passes: (0..plan.passes)
            .map(|i| {
                let (a, b) = (plan.line(i).origin_m, plan.row_end_m(i));
                [[a.x, a.y], [b.x, b.y]]
            })
            .collect(),
        stationary_band_m: config.guidance.offset_limit_m,
        truth: reports::trace::Truth::Fixes,
        fix_rate_hz,
    }
}

/// The track figure's caption.
pub const TRACK_CAPTION: &str =
    "Track: the line, the receiver's fixes (drawn where a simulated run \
                             draws the truth: a capture has none) and the controller's estimate.";
/// The offset figure's caption.
pub const OFFSET_CAPTION: &str =
    "Cross-track error of the fixes and the controller's offset against \
                              distance; steering commanded, and reached where the capture has \
                              potentiometer readings.";
