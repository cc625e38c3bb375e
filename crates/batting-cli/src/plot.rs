//! `batting plot KIND`: the paper's Figs. 5-7 for a scenario, as SVG or PNG (batting-viz).

use batting::BattingError;
use batting_sim::montecarlo::run_trials;
use batting_sim::options::{check_trials, TrialOptions};
use batting_viz::calibration::CalibrationFigure;
use batting_viz::{FigureKind, ImageFormat, PlotSettings, RenderSettings, VizError};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `batting plot`.
#[derive(Args)]
pub struct PlotArgs {
    /// The figure: fig5 (feasible poses over the flight), fig6 (feasible states at the hit
    /// time), fig7 (the whole batting in the plane), trials (where simulated throws went),
    /// calibration (the reliability diagram of the loop's success probabilities).
    kind: String,
    /// A built-in scenario name (see `batting scenarios`) or a .toml/.json file. Default
    /// paper-ellipse (pingpong for trials).
    #[arg(long)]
    scenario: Option<String>,
    /// Output file. Default: KIND.svg (KIND.png with --format png).
    #[arg(long)]
    out: Option<PathBuf>,
    /// svg or png. Default: from the extension of --out, else svg.
    #[arg(long)]
    format: Option<String>,
    /// fig5 only: the two hit times (s) drawn in panels (b) and (c), e.g. `0.36,0.46`.
    #[arg(long)]
    times: Option<String>,
    /// calibration only: a `batting trials --json` file to draw (its `calibration` bins);
    /// without it the trials are run (--object, --n, --seed, the first of --policy, --noise,
    /// --drag; every other setting as `batting trials`).
    #[arg(long = "trials-json", value_name = "FILE")]
    trials_json: Option<PathBuf>,
    #[command(flatten)]
    trials: crate::view::TrialsPlotArgs,
}

/// Report a figure error on one line and return its exit code (3: no plan, 2: anything else).
fn fail(e: VizError) -> Result<u8, BattingError> {
    eprintln!("error: {e}");
    Ok(e.exit_code())
}

/// Parse `T1,T2` (s).
fn parse_times(text: &str) -> Result<[f64; 2], VizError> {
    let bad = || {
        VizError::Settings(format!(
            "--times wants two hit times `T1,T2` in seconds, got `{text}`"
        ))
    };
    let v: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [a, b] if a.is_finite() && b.is_finite() => Ok([*a, *b]),
        _ => Err(bad()),
    }
}

/// The format and the output path: `--format` if given, else the extension of `--out`; the
/// default path is `KIND.svg` (or `KIND.png`). A format that contradicts the extension, or an
/// output whose format cannot be told, is an error.
fn resolve_output(
    kind: FigureKind,
    format: Option<&str>,
    out: Option<PathBuf>,
) -> Result<(ImageFormat, PathBuf), VizError> {
    let explicit = format.map(str::parse::<ImageFormat>).transpose()?;
    match (explicit, out) {
        (f, None) => {
            let f = f.unwrap_or(ImageFormat::Svg);
            Ok((f, PathBuf::from(format!("{kind}.{}", f.extension()))))
        }
        (f, Some(path)) => match (f, ImageFormat::from_path(&path)) {
            (Some(f), Some(g)) if f != g => Err(VizError::Settings(format!(
                "--format {} contradicts the extension of {}",
                f.extension(),
                path.display()
            ))),
            (Some(f), _) | (None, Some(f)) => Ok((f, path)),
            (None, None) => Err(VizError::Settings(format!(
                "cannot tell the format of {}: give --format svg|png or end the name in .svg or .png",
                path.display()
            ))),
        },
    }
}

/// Run `batting plot`.
pub fn run(args: PlotArgs) -> Result<u8, BattingError> {
    let kind: FigureKind = match args.kind.parse() {
        Ok(k) => k,
        Err(e) => return fail(e),
    };
    let (format, out) = match resolve_output(kind, args.format.as_deref(), args.out.clone()) {
        Ok(x) => x,
        Err(e) => return fail(e),
    };
    let mut settings = PlotSettings::default();
    if let Some(t) = args.times.as_deref() {
        if kind != FigureKind::Fig5 {
            return fail(VizError::Settings("--times applies to fig5 only".into()));
        }
        match parse_times(t) {
            Ok(times) => settings.fig5.highlight_times = Some(times),
            Err(e) => return fail(e),
        }
    }
    if kind != FigureKind::Calibration && args.trials_json.is_some() {
        return fail(VizError::Settings(
            "--trials-json applies to calibration only".into(),
        ));
    }
    if kind == FigureKind::Calibration {
        return run_calibration(&args, format, &out);
    }
    if kind == FigureKind::Trials {
        return crate::view::run_trials_plot(&args.trials, args.scenario.as_deref(), format, &out);
    }
    let scenario =
        crate::input::load_scenario(args.scenario.as_deref().unwrap_or("paper-ellipse"))?;
    match batting_viz::write_plot(kind, &scenario, format, &settings, &out) {
        Ok(()) => {
            println!(
                "wrote {} ({kind}, {}, scenario {})",
                out.display(),
                format.extension(),
                scenario.name
            );
            Ok(0)
        }
        Err(e) => fail(e),
    }
}

/// Draw measured against predicted post-impact velocities (`batting fit-impact --plot`), the
/// format from the extension of `path`. Prints where it wrote.
pub fn write_impact_figure(
    body: &batting::impact_data::ImpactBody,
    records: &[batting::impact_data::MeasuredImpact],
    models: [&batting::impact_data::SurfaceModel; 2],
    path: &std::path::Path,
) -> Result<(), BattingError> {
    let fail = |e: VizError| BattingError::Parse(e.to_string());
    let format = ImageFormat::from_path(path).ok_or_else(|| {
        BattingError::Parse(format!(
            "--plot {}: end the name in .svg or .png",
            path.display()
        ))
    })?;
    let labelled = [
        (
            format!("frictionless, e = {:.3}", models[0].restitution),
            *models[0],
        ),
        (
            format!(
                "frictional, e = {:.3}, μ = {:.3}",
                models[1].restitution, models[1].friction
            ),
            *models[1],
        ),
    ];
    let figure =
        batting_viz::impacts::ImpactFigure::compute(body, records, &labelled).map_err(fail)?;
    batting_viz::write_figure(&figure, format, &Default::default(), path).map_err(fail)?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// `batting plot calibration`: from `--trials-json`, else from a run of the trials.
fn run_calibration(args: &PlotArgs, format: ImageFormat, out: &Path) -> Result<u8, BattingError> {
    let t = &args.trials;
    let figure = match &args.trials_json {
        Some(path) => {
            if t.n.is_some() || t.seed.is_some() || t.policy.is_some() || !t.trace.is_empty() {
                return fail(VizError::Settings(
                    "--n, --seed, --policy and --trace run or read trials; --trials-json reads a finished run".into(),
                ));
            }
            let text = std::fs::read_to_string(path)
                .map_err(|e| BattingError::Parse(format!("cannot read {}: {e}", path.display())))?;
            let j: serde_json::Value = serde_json::from_str(&text)
                .map_err(|e| BattingError::Parse(format!("{}: not JSON: {e}", path.display())))?;
            CalibrationFigure::from_json(&j)
        }
        None => {
            if !t.trace.is_empty() {
                return fail(VizError::Settings(
                    "calibration reads a `batting trials --json` file (--trials-json), not a trace"
                        .into(),
                ));
            }
            let policy = t
                .policy
                .as_deref()
                .unwrap_or(batting_sim::Policy::DEFAULT_NAME);
            let options = TrialOptions {
                object: t.object.clone(),
                scenario: args.scenario.clone(),
                policy: policy
                    .split(',')
                    .next()
                    .unwrap_or(batting_sim::Policy::DEFAULT_NAME)
                    .trim()
                    .to_string(),
                noise: t.noise.clone().unwrap_or_else(|| "paper".into()),
                drag: t.drag.clone().unwrap_or_else(|| "on".into()),
                ..TrialOptions::default()
            };
            let exp = options.experiment(|p| std::fs::read_to_string(p))?;
            let n = check_trials(t.n.unwrap_or(300))?;
            let seed = t.seed.unwrap_or(1);
            eprintln!("running {n} trials of {} ...", exp.scenario);
            let records = run_trials(&exp, seed, n, &|| {});
            let name = exp.settings.policy.name();
            let title = format!(
                "{}: policy {name}, objective {}, {n} throws",
                exp.scenario,
                exp.problem.settings.objective.kind().name()
            );
            Ok(CalibrationFigure::from_records(&records, name, seed, title))
        }
    };
    let figure = match figure {
        Ok(f) => f,
        Err(e) => return fail(e),
    };
    if let Err(e) = batting_viz::write_figure(&figure, format, &RenderSettings::default(), out) {
        return fail(e);
    }
    let worst = figure
        .worst_judged_gap()
        .map(|g| format!("largest |observed − predicted| over bins of ≥ 50 throws {g:.3}"))
        .unwrap_or_else(|| "no bin of ≥ 50 throws".into());
    println!(
        "wrote {} (calibration, {}; {worst})",
        out.display(),
        format.extension()
    );
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_format_follows_flag_then_extension() {
        let r = |f: Option<&str>, o: Option<&str>| {
            resolve_output(FigureKind::Fig6, f, o.map(PathBuf::from))
        };
        assert_eq!(
            r(None, None).unwrap(),
            (ImageFormat::Svg, PathBuf::from("fig6.svg"))
        );
        assert_eq!(
            r(Some("png"), None).unwrap(),
            (ImageFormat::Png, PathBuf::from("fig6.png"))
        );
        assert_eq!(
            r(None, Some("a/b.PNG")).unwrap(),
            (ImageFormat::Png, PathBuf::from("a/b.PNG"))
        );
        assert_eq!(
            r(Some("svg"), Some("plain")).unwrap(),
            (ImageFormat::Svg, PathBuf::from("plain"))
        );
        assert!(r(Some("png"), Some("x.svg")).is_err());
        assert!(r(None, Some("x.pdf")).is_err());
        assert!(matches!(
            r(Some("gif"), None),
            Err(VizError::UnknownFormat(_))
        ));
    }

    #[test]
    fn times_parse_as_two_seconds() {
        assert_eq!(parse_times("0.29, 0.45").ok(), Some([0.29, 0.45]));
        assert!(parse_times("0.29").is_err());
        assert!(parse_times("a,b").is_err());
        assert!(parse_times("0.1,0.2,0.3").is_err());
        assert!(parse_times("nan,0.2").is_err());
    }
}
