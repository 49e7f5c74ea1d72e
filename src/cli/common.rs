//! What the subcommands share: the common flags, value parsers, the tracker and sensor
//! choices, writing output whole to a file or to standard output, and the exit-code policy.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Args, ValueEnum};

use towed_tma::engagement::registry;
use towed_tma::limits::{self, Estimate};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;
use towed_tma::{Error, csvio};

/// `--scenario FILE`: the scenario every simulating subcommand reads.
#[derive(Args, Debug)]
pub struct ScenarioArg {
    /// Scenario file (TOML). Default: the embedded seed-paper scenario.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
}

impl ScenarioArg {
    /// Loads and validates the named scenario, or returns the embedded seed-paper one.
    pub fn load(&self) -> towed_tma::Result<Scenario> {
        match &self.scenario {
            Some(p) => Scenario::from_path(p),
            None => Ok(Scenario::paper()),
        }
    }
}

/// Says on standard error how far the scenario's recorded ship track is extended in straight
/// lines to cover `t0 ..= t1` (with `ship.beyond_track = "extend"`; with the default
/// `"refuse"` the library refuses instead, so nothing is extended silently).
pub fn warn_track_extension(sc: &Scenario, t0: f64, t1: f64) -> towed_tma::Result<()> {
    if sc.ship.beyond_track.is_refuse() {
        return Ok(());
    }
    if let Some(ext) = sc.ship_track_extension(t0, t1)? {
        eprintln!("towed-tma: {ext}");
    }
    Ok(())
}

/// [`warn_track_extension`] over the times the simulating commands need the ship at
/// ([`Scenario::ship_time_span`]).
pub fn warn_simulation_track_extension(sc: &Scenario) -> towed_tma::Result<()> {
    let (t0, t1) = sc.ship_time_span();
    warn_track_extension(sc, t0, t1)
}

/// `--out FILE|-`: where a subcommand writing one CSV writes it (default standard output).
#[derive(Args, Debug)]
pub struct CsvOutArg {
    /// Output CSV file, or - for standard output.
    #[arg(long, value_name = "FILE|-", default_value = "-")]
    pub out: String,
}

impl CsvOutArg {
    /// Whether the output goes to standard output.
    pub fn is_stdout(&self) -> bool {
        self.out == "-"
    }

    /// Writes `text` to the file (whole or not at all) or to standard output.
    pub fn write(&self, text: &str) -> anyhow::Result<()> {
        if self.is_stdout() {
            let mut so = std::io::stdout().lock();
            so.write_all(text.as_bytes())
                .and_then(|_| so.flush())
                .context("writing to standard output")?;
        } else {
            csvio::write_atomic(Path::new(&self.out), text.as_bytes())?;
        }
        Ok(())
    }
}

impl CsvOutArg {
    /// Opens the output for writing as it goes, still whole or not at all
    /// ([`CsvStream`]).
    pub fn stream(&self) -> anyhow::Result<CsvStream> {
        if self.is_stdout() {
            // Standard output cannot be taken back: spool to a temporary file, copied out
            // at the end.
            let spool =
                std::env::temp_dir().join(format!("towed-tma-stdout-{}.csv", std::process::id()));
            Ok(CsvStream {
                file: csvio::AtomicFile::create(&spool)?,
                spool: Some(spool),
                buf: String::new(),
            })
        } else {
            Ok(CsvStream {
                file: csvio::AtomicFile::create(Path::new(&self.out))?,
                spool: None,
                buf: String::new(),
            })
        }
    }
}

/// Output written as it goes (rows of a long `simulate`) and still whole or not at all: to
/// a temporary file renamed over the output by [`CsvStream::finish`], or for standard
/// output spooled to a temporary file that `finish` copies out; dropped unfinished (an
/// error on the way), nothing is written and the temporary file is removed. Memory does
/// not grow with the output.
pub struct CsvStream {
    file: csvio::AtomicFile,
    /// The spool file of standard output.
    spool: Option<PathBuf>,
    /// Text not yet handed to the file.
    buf: String,
}

impl CsvStream {
    /// The text buffer to append to; [`CsvStream::flush_some`] hands it on.
    pub fn buf(&mut self) -> &mut String {
        &mut self.buf
    }

    /// Hands the buffer to the file once it holds 64 KiB or more.
    pub fn flush_some(&mut self) -> towed_tma::Result<()> {
        if self.buf.len() >= 1 << 16 {
            self.file.write(self.buf.as_bytes())?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Writes the rest and commits the output.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.file.write(self.buf.as_bytes())?;
        self.file.commit()?;
        if let Some(spool) = &self.spool {
            let copied = (|| -> std::io::Result<()> {
                let mut f = std::fs::File::open(spool)?;
                let mut so = std::io::stdout().lock();
                std::io::copy(&mut f, &mut so)?;
                so.flush()
            })();
            let _ = std::fs::remove_file(spool);
            copied.context("writing to standard output")?;
        }
        Ok(())
    }
}

/// The default filter of `track`, `plan` and `plot engagement --sensor`: the best one of the
/// README's main table (the Gaussian-sum cubature filter).
pub const DEFAULT_FILTER: &str = "gsckf";

/// `--particles N`: the particle count of the particle filter `pf`, replacing the
/// scenario's `[tracker.pf] particles` for this command.
#[derive(Args, Debug)]
pub struct ParticlesArg {
    /// Particles of the particle filter pf (an integer >= 16; default: the scenario's
    /// [tracker.pf] particles, else 4096).
    #[arg(long, value_name = "N", value_parser = particle_count)]
    particles: Option<usize>,
}

impl ParticlesArg {
    /// Sets `[tracker.pf] particles` of `sc` to the flag's value, if given; says on standard
    /// error that the flag has no effect when `pf` is not among `trackers` (`command` names
    /// the subcommand).
    pub fn apply<'a>(
        &self,
        command: &str,
        sc: &mut Scenario,
        trackers: impl IntoIterator<Item = &'a str>,
    ) {
        let Some(n) = self.particles else {
            return;
        };
        sc.tracker.pf.particles = Some(n);
        if !trackers.into_iter().any(|t| t == "pf") {
            eprintln!("{command}: --particles {n} has no effect: pf is not among the trackers");
        }
    }
}

/// Value parser of `--particles`: an integer >= 16 (the particle filter's least).
pub fn particle_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 16 => Ok(n),
        Ok(n) => Err(format!(
            "{n} particles are too few: the particle filter needs at least 16"
        )),
        Err(_) => Err(format!("'{s}' is not a positive integer")),
    }
}

/// Value parser of a flag naming one built-in tracker (`--filter ukf`): the registry's
/// names, each with its description in the help.
pub fn tracker_name() -> PossibleValuesParser {
    PossibleValuesParser::new(
        registry::BUILTINS
            .iter()
            .map(|b| PossibleValue::new(b.name).help(b.about)),
    )
}

/// The help of a flag taking a list of built-in tracker names: `lead (ekf, ukf, ckf)tail`,
/// the names from the registry.
pub fn tracker_list_help(lead: &str, tail: &str) -> String {
    format!("{lead} ({}){tail}", registry::builtin_list())
}

/// Where a tracker is told the sensor is.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SensorArg {
    /// The sensor is at the ship.
    Ship,
    /// Wake-following: on the ship's past track one layback ago.
    Wake,
    /// The tracker's own cable model.
    Cable,
    /// The recorded sensor_x_m,sensor_y_m columns.
    Recorded,
}

impl SensorArg {
    /// The sensor-position model, or `None` for the recorded sensor positions.
    pub fn model(self) -> Option<SensorModel> {
        match self {
            SensorArg::Ship => Some(SensorModel::Ship),
            SensorArg::Wake => Some(SensorModel::Wake),
            SensorArg::Cable => Some(SensorModel::Cable),
            SensorArg::Recorded => None,
        }
    }
}

/// A sensor-position model of a simulated run (`plan`, which simulates its run, has no
/// recorded sensor positions to offer).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ModelArg {
    /// The sensor is at the ship.
    Ship,
    /// Wake-following: on the ship's past track one layback ago.
    Wake,
    /// The tracker's own cable model.
    Cable,
}

impl ModelArg {
    /// The sensor-position model.
    pub fn model(self) -> SensorModel {
        match self {
            ModelArg::Ship => SensorModel::Ship,
            ModelArg::Wake => SensorModel::Wake,
            ModelArg::Cable => SensorModel::Cable,
        }
    }
}

/// A bad command-line value that clap's parsers cannot see (it depends on other flags or
/// on the library's names): an input error, so exit code 2.
pub fn bad_flag(flag: &str, message: impl Into<String>) -> Error {
    Error::invalid("command line", flag, message)
}

/// Value parser: a finite number > 0.
pub fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a finite number > 0")),
    }
}

/// Value parser: a finite number >= 0.
pub fn nonneg_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a finite number >= 0")),
    }
}

/// Tells the user on standard error that `command` wrote `path`.
pub fn note_wrote(command: &str, path: &Path) {
    eprintln!("{command}: wrote {}", path.display());
}

/// The exit-code policy: 0 on success; on an error, the message chain on standard error
/// and 2 when the error is the user's input (a bad file, value or flag: any
/// [`Error::is_input`] in the chain), 1 otherwise (numerical or internal failure). Clap
/// itself exits with 2 on flags it rejects.
pub fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("towed-tma: error: {e:#}");
            let input = e
                .chain()
                .any(|c| c.downcast_ref::<Error>().is_some_and(Error::is_input));
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

/// `--allow-large`: run a job whose estimated work is beyond its limit
/// ([`towed_tma::limits`]).
#[derive(Args, Debug, Clone, Copy)]
pub struct LargeArg {
    /// Run even when the estimated work (cable link-steps, output values, filter updates,
    /// particles, bytes of an input file) is beyond its limit; without it such a job is
    /// refused at once, with the estimate, the limit and the likely unit slip.
    #[arg(long)]
    pub allow_large: bool,
}

impl LargeArg {
    /// Checks the estimates: refuses (exit 2) the first beyond its limit without
    /// --allow-large; with it, says on standard error which are beyond and returns true (the
    /// caller then shows progress whatever standard error is).
    pub fn check(&self, command: &str, estimates: &[Estimate]) -> towed_tma::Result<bool> {
        let over = limits::check(estimates, self.allow_large)?;
        for e in &over {
            eprintln!(
                "{command}: {} is beyond the limit; running it anyway ({})",
                e.describe(),
                limits::ALLOW_FLAG
            );
        }
        Ok(!over.is_empty())
    }
}

/// Progress of a long command on standard error: the bar when standard error is a terminal
/// (hidden with `quiet`), else, for a job allowed past its limit (`large`), a plain line
/// at the start and then at most every ten seconds, for logs.
pub struct Progress {
    bar: indicatif::ProgressBar,
    plain: Option<PlainProgress>,
}

/// The plain-line form of [`Progress`].
struct PlainProgress {
    command: String,
    unit: String,
    len: u64,
    last: std::sync::Mutex<Option<std::time::Instant>>,
    start: std::time::Instant,
}

impl Progress {
    /// Progress over `len` `unit`s (e.g. "runs") of `command`.
    pub fn new(command: &str, quiet: bool, large: bool, len: u64, unit: &str) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = if quiet || !terminal {
            indicatif::ProgressBar::hidden()
        } else {
            let b = indicatif::ProgressBar::new(len);
            // The cost of one unit (one run of a study): wall time per finished unit.
            let per = unit.trim_end_matches('s').to_string();
            let per_unit = move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let ms = s.elapsed().as_secs_f64() * 1e3 / s.pos().max(1) as f64;
                let _ = w.write_fmt(format_args!("{ms:.1} ms/{per}"));
            };
            b.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, {{per_unit}}, {{eta}} left"
                ))
                .expect("valid template")
                .with_key("per_unit", per_unit),
            );
            b
        };
        let plain = (large && (quiet || !terminal)).then(|| PlainProgress {
            command: command.to_string(),
            unit: unit.to_string(),
            len,
            last: std::sync::Mutex::new(None),
            start: std::time::Instant::now(),
        });
        let p = Progress { bar, plain };
        p.set(0);
        p
    }

    /// Sets the position.
    pub fn set(&self, pos: u64) {
        self.bar.set_position(pos);
        if let Some(pl) = &self.plain {
            let now = std::time::Instant::now();
            let mut last = pl.last.lock().unwrap_or_else(|e| e.into_inner());
            if last.is_none_or(|l| now.duration_since(l).as_secs() >= 10) {
                *last = Some(now);
                eprintln!(
                    "{}: progress {pos}/{} {}, {:.0} s elapsed",
                    pl.command,
                    pl.len,
                    pl.unit,
                    now.duration_since(pl.start).as_secs_f64()
                );
            }
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// `--quiet`: no progress display.
#[derive(Args, Debug, Clone, Copy)]
pub struct QuietArg {
    /// No progress bar (shown on a terminal when the estimated work is long).
    #[arg(long)]
    pub quiet: bool,
}

/// The progress of a command whose long work is a few library calls (the engagement's
/// cable integration, a run's tracker, a plan): [`Progress`] over its named stages, shown
/// only when one of its `estimates` is long ([`Estimate::is_long`]) or beyond its limit
/// (`large`), under [`Progress`]'s rules (a bar on a terminal unless `quiet`; plain lines,
/// one a stage, for a job allowed past its limit). Nothing of it goes to standard output.
pub struct Stages {
    progress: Option<Progress>,
    names: Vec<&'static str>,
}

impl Stages {
    /// The stages `names` of `command`.
    pub fn new(
        command: &str,
        quiet: bool,
        large: bool,
        estimates: &[Estimate],
        names: &[&'static str],
    ) -> Stages {
        let long = large || estimates.iter().any(Estimate::is_long);
        let progress = long.then(|| {
            let p = Progress::new(command, quiet, large, names.len() as u64, "stages");
            p.bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} stages, {elapsed} elapsed: {msg}",
                )
                .expect("valid template"),
            );
            p
        });
        let s = Stages {
            progress,
            names: names.to_vec(),
        };
        s.start(0);
        s
    }

    /// Stage `i` (0-based) starts: the bar shows its name, `i` stages done.
    pub fn start(&self, i: usize) {
        let Some(p) = &self.progress else {
            return;
        };
        let name = self.names.get(i).copied().unwrap_or("");
        p.bar.set_message(name);
        p.bar.set_position(i as u64);
        if let Some(pl) = &p.plain {
            eprintln!(
                "{}: stage {}/{} ({name}), {:.0} s elapsed",
                pl.command,
                i + 1,
                pl.len,
                pl.start.elapsed().as_secs_f64()
            );
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(p) = &self.progress {
            p.finish();
        }
    }
}
