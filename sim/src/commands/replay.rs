//! `paddysim replay`: the controller alone over a recorded log (the replay log format,
//! `<t_s> NMEA …`, written as one CSV), or over a raw receiver capture (written as a run
//! directory: log, summary with the XTE against the user's line and the counts, figures,
//! page).

use super::figures::write_png;
use super::format::cm;
use super::provenance::Kind;
use super::replay_page::{
    capture_fix_rate_hz, compare_caption, page, trace, FigureTick, OFFSET_CAPTION, TRACK_CAPTION,
};
use anyhow::{bail, Context, Result};
use controller::config::{ControllerConfig, FieldConfig};
use controller::uturn::Mode;
use controller::Controller;
use reports::figures::offset::OffsetFigure;
use reports::figures::overlay::{Overlay, OverlayFigure, OverlaySeries};
use reports::figures::track::TrackFigure;
use reports::html::Block;
use sim::replay::capture::CaptureReader;
use sim::replay::capture_replay::{self, LineSpec, ReplaySummary};
use sim::replay::ReplayEvent;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// What `paddysim replay` was asked.
pub struct ReplayArgs<'a> {
    /// The log or capture.
    pub log: &'a Path,
    /// A controller configuration.
    pub config: Option<&'a Path>,
    /// A replay log: the CSV file (default stdout); a capture: the run directory.
    pub out: Option<&'a Path>,
    /// An attitude CSV (captures only).
    pub attitude: Option<&'a Path>,
    /// `LAT,LON,LAT,LON` (captures only).
    pub ab_line: Option<&'a str>,
    /// The line's heading from the first fix, degrees clockwise from north.
    pub heading_deg: Option<f64>,
    /// A field plan file (captures only).
    pub field: Option<&'a Path>,
    /// A `paddysim run` directory to overlay.
    pub compare: Option<&'a Path>,
    /// Draw the figures and the page.
    pub figures: bool,
}

/// How much of a file is looked at to tell a capture from a replay log, bytes.
const SNIFF_BYTES: u64 = 64 * 1024;

/// Run `paddysim replay`.
pub fn run(args: &ReplayArgs<'_>) -> Result<()> {
    let cannot_read = || format!("cannot read log {}", args.log.display());
    let mut file = std::fs::File::open(args.log).with_context(cannot_read)?;
    let mut bytes = Vec::new();
    (&mut file)
        .take(SNIFF_BYTES)
        .read_to_end(&mut bytes)
        .with_context(cannot_read)?;
    if sim::replay::capture::looks_like_capture(&bytes) {
        return run_capture(args);
    }
    let capture_only = [
        ("--attitude", args.attitude.is_some()),
        ("--ab-line", args.ab_line.is_some()),
        ("--heading", args.heading_deg.is_some()),
        ("--field", args.field.is_some()),
        ("--compare", args.compare.is_some()),
    ];
    if let Some((flag, _)) = capture_only.iter().find(|(_, given)| *given) {
        bail!(
            "{flag} is for raw receiver captures; {} is a replay log (`<t_s> NMEA …`), whose \
             attitude is in its ATT records and whose field plan is the configuration's",
            args.log.display()
        );
    }
    file.read_to_end(&mut bytes).with_context(cannot_read)?;
    let text = String::from_utf8(bytes)
        .with_context(|| format!("log {} is not UTF-8 text", args.log.display()))?;
    run_log(args.log, &text, args.config, args.out)
}

/// The replay log format: the statuses as CSV to `out`, or to stdout, each row written as
/// its tick is made (a long log never sits in memory as statuses).
fn run_log(log: &Path, text: &str, config: Option<&Path>, out: Option<&Path>) -> Result<()> {
    let cfg = super::scenario_input::read_config(config)?;
    let records = sim::replay::parse_log(text).with_context(|| format!("log {}", log.display()))?;
    let mut ctl = Controller::new(cfg)?;
    // A file takes its name once whole (an error drops it, and the old file stays).
    let mut file = out.map(open_csv).transpose()?;
    let (mut sink, name): (Box<dyn Write + '_>, String) = match (&mut file, out) {
        (Some(file), Some(path)) => (Box::new(file), path.display().to_string()),
        _ => (
            Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
            "stdout".into(),
        ),
    };
    writeln!(sink, "{}", sim::replay::STATUS_CSV_HEADER)
        .with_context(|| format!("cannot write {name}"))?;
    let counts = sim::replay::replay(&mut ctl, &records, 0.2, |event| match event {
        ReplayEvent::Tick(status) => sink.write_all(sim::replay::status_csv_row(status).as_bytes()),
        ReplayEvent::Refused { t_s, error } => {
            eprintln!("refused at {t_s:.3} s: {error}");
            Ok(())
        }
    })
    .and_then(|counts| sink.flush().map(|()| counts))
    .with_context(|| format!("cannot write {name}"))?;
    drop(sink);
    if let Some(file) = file {
        file.finish()?;
    }
    if let Some(path) = out {
        eprintln!(
            "{} ticks from {} records ({} refused) written to {}",
            counts.ticks,
            records.len(),
            counts.refused,
            path.display()
        );
    }
    Ok(())
}

/// The replay log's CSV file `path`, written whole or not at all, and not into another
/// command's directory (it would replace a run's `log.csv`, say).
fn open_csv(path: &Path) -> Result<super::atomic::AtomicFile> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    super::provenance::check(dir.unwrap_or(Path::new(".")), None)?;
    super::atomic::AtomicFile::create(path)
}

/// `LAT,LON,LAT,LON` as the two points of an AB line.
fn parse_ab_line(text: &str) -> Result<LineSpec> {
    let v: Vec<f64> = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .with_context(|| format!("--ab-line {text:?}: {p:?} is not a number"))
        })
        .collect::<Result<_>>()?;
    let [a_lat, a_lon, b_lat, b_lon] = v[..] else {
        bail!(
            "--ab-line {text:?}: expected LAT,LON,LAT,LON (A then B, degrees), found {} numbers",
            v.len()
        );
    };
    Ok(LineSpec::AbLine {
        a: [a_lat, a_lon],
        b: [b_lat, b_lon],
    })
}

/// The line of the command line: at most one of `--ab-line`, `--heading`, `--field`.
fn line_spec(args: &ReplayArgs<'_>) -> Result<Option<LineSpec>> {
    let given = [
        args.ab_line.is_some(),
        args.heading_deg.is_some(),
        args.field.is_some(),
    ];
    if given.iter().filter(|g| **g).count() > 1 {
        bail!("give one of --ab-line, --heading and --field, not several");
    }
    if let Some(text) = args.ab_line {
        let spec = parse_ab_line(text)?;
        spec.check()?;
        return Ok(Some(spec));
    }
    if let Some(heading_deg) = args.heading_deg {
        let spec = LineSpec::FirstFixHeading { heading_deg };
        spec.check()?;
        return Ok(Some(spec));
    }
    let Some(path) = args.field else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read field plan {}", path.display()))?;
    let field: FieldConfig = scenarios::json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("field plan {}: {e}", path.display()))?;
    Ok(Some(LineSpec::FieldPlan(field)))
}

/// Where a capture's replay goes without `--out`: `out/replay/STEM`.
fn default_dir(log: &Path) -> PathBuf {
    let stem = super::outdir::sanitized_name(
        &log.file_stem()
            .map_or_else(|| "capture".into(), |s| s.to_string_lossy()),
    );
    PathBuf::from("out").join("replay").join(stem)
}

/// The capture at `path`, opened for one reading.
fn open_capture(
    path: &Path,
    baud: u32,
) -> Result<CaptureReader<std::io::BufReader<std::fs::File>>> {
    let file = std::fs::File::open(path)
        .with_context(|| format!("cannot read capture {}", path.display()))?;
    Ok(CaptureReader::new(std::io::BufReader::new(file), baud))
}

/// A raw capture into a run directory. The capture is read twice as a stream: first to
/// survey it (counts, first fix, the line's fit; everything refused is refused before the
/// directory is touched), then through the controller, each tick written to `log.csv` as
/// it is made; only what the figures draw is kept.
fn run_capture(args: &ReplayArgs<'_>) -> Result<()> {
    let cfg = super::scenario_input::read_config(args.config)?;
    let line = line_spec(args)?;
    let compare = args.compare.map(read_compare).transpose()?;
    let in_capture = || format!("capture {}", args.log.display());
    let survey = capture_replay::survey(open_capture(args.log, cfg.gps.baud)?, line.as_ref())
        .with_context(in_capture)?;
    let attitude = match args.attitude {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read attitude {}", path.display()))?;
            sim::replay::attitude::parse_attitude_csv(&text, survey.first_day)
                .with_context(|| format!("attitude {}", path.display()))?
        }
        None => Vec::new(),
    };
    let plan = capture_replay::plan(&cfg, line.as_ref(), &survey).with_context(in_capture)?;
    let out = args
        .out
        .map_or_else(|| default_dir(args.log), Path::to_path_buf);
    super::run_dir::prepare_out_dir(&out, Kind::Replay)?;
    super::provenance::claim(&out, Kind::Replay)?;
    let log_path = out.join("log.csv");
    let cannot_write = || format!("cannot write {}", log_path.display());
    let mut log = super::atomic::AtomicFile::create(&log_path)?;
    writeln!(log, "{}", capture_replay::ticks_csv_header()).with_context(cannot_write)?;
    let mut ticks = Vec::new();
    let mut on_tick = |t: &capture_replay::ReplayTick| {
        if args.figures {
            ticks.push(FigureTick::of(t));
        }
        log.write_all(capture_replay::tick_csv_row(t).as_bytes())
            .map_err(|e| format!("{}: {e}", cannot_write()))
    };
    let mut summary = capture_replay::replay_capture(
        &plan,
        &survey,
        open_capture(args.log, cfg.gps.baud)?,
        &attitude,
        &mut on_tick,
    )
    .with_context(in_capture)?;
    log.finish()?;
    summary.capture = args
        .log
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let files = [
        (
            "summary.json",
            format!("{}\n", serde_json::to_string_pretty(&summary)?),
        ),
        (
            "config.json",
            format!("{}\n", serde_json::to_string_pretty(&plan.config)?),
        ),
    ];
    for (name, text) in files {
        super::atomic::write(&out.join(name), text)?;
    }
    if args.figures {
        write_figures(&out, &summary, &plan.config, &ticks, compare.as_ref())?;
    }
    print_summary(&summary, &out);
    Ok(())
}

/// A simulated run to overlay: its name and its true offsets along its first pass.
struct Compared {
    name: String,
    points_m: Vec<[f64; 2]>,
    xte_rms_m: Option<f64>,
}

/// `DIR` of `paddysim run`: its scenario, summary and log, read back.
fn read_compare(dir: &Path) -> Result<Compared> {
    let read = |name: &str| {
        std::fs::read_to_string(dir.join(name)).with_context(|| {
            format!(
                "--compare {}: cannot read {name} (give a `paddysim run` directory)",
                dir.display()
            )
        })
    };
    let scenario = scenarios::parse(&read("scenario.json")?)
        .with_context(|| format!("--compare {}: scenario.json", dir.display()))?;
    let summary: sim::world::run::Summary = serde_json::from_str(&read("summary.json")?)
        .with_context(|| format!("--compare {}: summary.json", dir.display()))?;
    let ticks = sim::world::log::parse_ticks_csv(&read("log.csv")?)
        .with_context(|| format!("--compare {}: log.csv", dir.display()))?;
    let plan = scenario.controller.field.pass_plan();
    let points_m = ticks
        .iter()
        .filter(|t| t.mode == Some(Mode::RowFollowing) && t.pass == 0)
        .map(|t| {
            let p = nalgebra::Vector2::new(t.true_x_m, t.true_y_m);
            [plan.line(0).along_m(&p), t.true_offset_m]
        })
        .collect();
    Ok(Compared {
        name: format!("{}, seed {}", summary.scenario, summary.seed),
        points_m,
        xte_rms_m: summary.metrics.xte_gps.rms_m,
    })
}

/// `track.png`, `offset.png`, `compare.png` (with `--compare`) and `report.html`.
fn write_figures(
    out: &Path,
    s: &ReplaySummary,
    config: &ControllerConfig,
    ticks: &[FigureTick],
    compare: Option<&Compared>,
) -> Result<()> {
    let title = format!("replay of {}", s.capture);
    let tr = trace(ticks, config, &title, capture_fix_rate_hz(s));
    let track = TrackFigure::new(&tr);
    let offset = OffsetFigure::new(&tr);
    write_png(out, "track", &track)?;
    write_png(out, "offset", &offset)?;
    let mut figures = vec![
        Block::Figure {
            caption: TRACK_CAPTION.into(),
            png: reports::render::png(&track)?,
        },
        Block::Figure {
            caption: OFFSET_CAPTION.into(),
            png: reports::render::png(&offset)?,
        },
    ];
    if let Some(c) = compare {
        let plan = config.field.pass_plan();
        let mine = ticks
            .iter()
            .filter_map(|t| {
                let p = t.gps_xy_m?;
                Some([
                    plan.line(0).along_m(&nalgebra::Vector2::new(p[0], p[1])),
                    t.xte_m?,
                ])
            })
            .collect();
        let overlay = Overlay {
            title: format!("{title} against {}", c.name),
            series: vec![
                OverlaySeries {
                    label: format!(
                        "capture: XTE of the fixes (RMS {} cm)",
                        cm(s.metrics.xte_gps.rms_m)
                    ),
                    points_m: mine,
                },
                OverlaySeries {
                    label: format!(
                        "simulated: true offset on its first pass (XTE RMS {} cm)",
                        cm(c.xte_rms_m)
                    ),
                    points_m: c.points_m.clone(),
                },
            ],
        };
        let fig = OverlayFigure::new(&overlay);
        write_png(out, "compare", &fig)?;
        figures.push(Block::Figure {
            caption: compare_caption(&c.name),
            png: reports::render::png(&fig)?,
        });
    }
    let page = page(s, figures, out)?;
    super::atomic::write(&out.join("report.html"), reports::html::render(&page))
}

fn print_summary(s: &ReplaySummary, out: &Path) {
    let c = &s.counts;
    println!(
        "{}: {} lines, {} sentences read, {} skipped, {} refused; {} fixes over {:.1} s",
        s.capture, c.lines, c.read, c.skipped, c.refused, c.fixes, s.duration_s
    );
    println!(
        "  XTE of the fixes against the line ({}): RMS {} cm, max-min {} cm over {} fixes",
        s.line.from,
        cm(s.metrics.xte_gps.rms_m),
        cm(s.metrics.xte_gps.max_min_m),
        s.metrics.xte_gps.n
    );
    for r in &c.capture.first_refusals {
        eprintln!("refused: {r}");
    }
    eprintln!(
        "log, summary, configuration, figures written to {}",
        out.display()
    );
}
