//! `ppmlab experiment SPEC.toml [--out DIR] [--resume] [--quick] [--shard I/N]`,
//! `ppmlab experiment merge --out DIR DIR...` and `ppmlab plot DIR`.

use crate::experiment::{self, plan::parse_shard, Options};
use ppmlab_clustering::Registry;
use std::path::PathBuf;

/// Flags of `ppmlab experiment`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    /// `merge`: join shard directories.
    #[command(subcommand)]
    pub command: Option<ExperimentCommand>,
    /// The spec file (experiments/NAME.toml).
    pub spec: Option<PathBuf>,
    /// Output directory (default: out/experiments/NAME, with `-quick` for --quick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip runs already in DIR/results.csv (an interrupted sweep loses no finished run).
    #[arg(long)]
    pub resume: bool,
    /// Start afresh in a directory whose results.csv holds another sweep's runs or an
    /// unfinished run of this one (they are deleted); without it such a directory is refused.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// With --resume: run the failed rows again (e.g. once the OpenCL backend works).
    #[arg(long)]
    pub retry_failed: bool,
    /// Use the spec's `[quick]` overrides (a form that finishes in minutes).
    #[arg(long)]
    pub quick: bool,
    /// Run only every N-th run of the sweep, starting at I (0 ≤ I < N).
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Per-run wall-clock limit in seconds (over the spec's run_timeout_s): a run past it stops
    /// after its current iteration and is recorded as failed.
    #[arg(long, allow_negative_numbers = true)]
    pub run_timeout: Option<f64>,
    /// Run only these groups (comma-separated labels; `a` also selects `a:…`).
    #[arg(long, value_delimiter = ',')]
    pub groups: Option<Vec<String>>,
    /// No line per run on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Subcommands of `ppmlab experiment`.
#[derive(clap::Subcommand, Debug)]
pub enum ExperimentCommand {
    /// Join the results of several directories (shards) into one directory and report.
    Merge(MergeArgs),
}

/// Flags of `ppmlab experiment merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Directories to merge (each with a results.csv).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
}

/// Flags of `ppmlab plot`.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// An experiment directory (with results.csv).
    pub dir: PathBuf,
}

/// Runs `experiment`.
pub fn run(a: Args, r: &Registry) -> anyhow::Result<()> {
    if let Some(ExperimentCommand::Merge(m)) = a.command {
        let n = experiment::merge(&m.out, &m.dirs)?;
        println!(
            "merged {n} runs from {} directories into {}",
            m.dirs.len(),
            m.out.display()
        );
        println!("wrote {}", m.out.join("report.md").display());
        return Ok(());
    }
    let spec = a.spec.ok_or_else(|| anyhow::anyhow!("expected a spec file: ppmlab experiment experiments/NAME.toml (or `ppmlab experiment merge --out DIR DIR...`)"))?;
    let out = a.out.unwrap_or_else(|| {
        let stem = spec
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "experiment".into());
        PathBuf::from("out/experiments").join(if a.quick {
            format!("{stem}-quick")
        } else {
            stem
        })
    });
    if a.retry_failed && !a.resume {
        anyhow::bail!("--retry-failed needs --resume");
    }
    if let Some(t) = a.run_timeout {
        if !(t > 0.0 && t.is_finite()) {
            anyhow::bail!("--run-timeout {t}: expected a positive, finite number of seconds");
        }
    }
    let opts = Options {
        out: out.clone(),
        resume: a.resume,
        retry_failed: a.retry_failed,
        quick: a.quick,
        shard: a.shard,
        verbose: !a.quiet,
        run_timeout_s: a.run_timeout,
        groups: a.groups,
        force: a.force,
    };
    let s = experiment::run_spec(&spec, &opts, r)?;
    println!(
        "{} runs planned: {} skipped (already in results.csv), {} ok, {} failed{}",
        s.planned,
        s.skipped,
        s.ok,
        s.failed,
        if s.interrupted {
            "; interrupted (rerun with --resume)"
        } else {
            ""
        }
    );
    println!("wrote {}", out.join("results.csv").display());
    println!("wrote {}", out.join("report.md").display());
    if s.interrupted {
        // As `render`: Ctrl-C is reported in the exit status once everything is written.
        std::process::exit(super::render::EXIT_INTERRUPTED);
    }
    Ok(())
}

/// Runs `plot`.
pub fn plot(a: PlotArgs) -> anyhow::Result<()> {
    if !experiment::results_path(&a.dir).exists() {
        anyhow::bail!(
            "{}: no results.csv; expected an experiment directory",
            a.dir.display()
        );
    }
    experiment::write_outputs(&a.dir)?;
    println!("wrote {}", a.dir.join("report.md").display());
    Ok(())
}
