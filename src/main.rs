//! The `orchestrate` command line: parses flags, calls the library, maps errors to exit codes.

use clap::{Args, Parser, Subcommand};
use orchestrate::Result;
use orchestrate::adapt::{AdaptConfig, read_events};
use orchestrate::baseline::{BaselineConfig, write_baseline};
use orchestrate::checker::{CheckerKind, Composition};
use orchestrate::files::SpecFile;
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Objective;
use orchestrate::monitor::Monitor;
use orchestrate::output::Target;
use orchestrate::pipeline;
use orchestrate::planner::{Engine, PlannerConfig, PlannerMode};
use orchestrate::progress::{Event, Progress};
use orchestrate::record::{file_name, to_json};
use orchestrate::report::{compare, summary_table};
use orchestrate::search::nsga2::Nsga2Config;
use orchestrate::search::{Preference, SearchConfig, SearchKind};
use orchestrate::session::Session;
use orchestrate::simulate::{SimulationConfig, simulate};
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

/// Writes to stdout; a closed pipe ends orchestrate quietly (see `main`), another failure is an I/O
/// error naming stdout.
fn out(text: &str) -> Result<()> {
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()).map_err(|e| orchestrate::Error::io("stdout", e))
}

macro_rules! say {
    ($($arg:tt)*) => { out(&format!($($arg)*))? };
}

macro_rules! sayln {
    ($($arg:tt)*) => { out(&format!("{}\n", format_args!($($arg)*)))? };
}

#[derive(Parser)]
#[command(
    name = "orchestrate",
    version,
    about = "Hybrid task planning for human-robot missions with verified probabilistic guarantees"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// S0-S4: plan a mission and synthesise its Pareto set of verified retry policies.
    Run(RunArgs),
    /// S3-S4 only, from the spec and plan of an earlier run (no planner call).
    Synthesize(SynthesizeArgs),
    /// The full-MDP baseline: Storm's multi-objective Pareto curve over every allocation and bound.
    Baseline(BaselineArgs),
    /// Run-time adaptation (Algorithm 1): apply monitored changes to a run's deployed plan.
    Adapt(AdaptArgs),
    /// Monte Carlo execution of the deployed plan, beside its verified P and E.
    Simulate(SimulateArgs),
    /// Rebuild pareto.svg and report.html of an output folder.
    Report(ReportArgs),
    /// Compare two Pareto fronts (pareto.json files): hypervolume, IGD, dominance.
    Compare(CompareArgs),
    /// Write an RQ3-style random mission spec (vineyard grid, task types t1-t3, agents at l1).
    Generate(GenerateArgs),
    /// Export the deployed plan of a run folder for execution: a BehaviorTree.CPP v4 XML file.
    Export(ExportArgs),
    /// The paper's evaluation (RQ1-RQ3) beside ours, with CLAIMS.md and the results' provenance.
    Reproduce(ReproduceArgs),
    /// Edit a mission in the browser: serves one page on 127.0.0.1 and prints its URL.
    Edit(EditArgs),
    /// Print the mission spec's format as a JSON Schema (docs/spec.schema.json).
    Schema,
}

#[derive(Args)]
struct ReproduceArgs {
    /// A few missions and runs (minutes), not the full evaluation (one to two hours on 2 cores).
    #[arg(long)]
    quick: bool,
    /// Only these parts (rq1, rq2, rq3) [default: all, and CLAIMS.md].
    #[arg(long, value_enum, value_delimiter = ',')]
    only: Vec<PartArg>,
    /// Results folder [default: results, or results-quick with --quick]; its files are written anew.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PartArg {
    Rq1,
    Rq2,
    Rq3,
}

/// The mission spec a command reads.
#[derive(Args)]
struct SpecArgs {
    /// The mission spec (JSON; `orchestrate schema` prints its format).
    #[arg(long)]
    spec: PathBuf,
    /// Refuse a key the spec format does not know (exit 2), instead of warning and ignoring it.
    #[arg(long)]
    strict: bool,
}

impl SpecArgs {
    fn file(&self) -> SpecFile {
        SpecFile { path: self.spec.clone(), strict: self.strict }
    }
}

#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    spec: SpecArgs,
    #[command(flatten)]
    out: OutArgs,
    #[command(flatten)]
    planner: PlannerArgs,
    #[command(flatten)]
    search: SearchArgs,
}

#[derive(Args)]
struct SynthesizeArgs {
    /// The earlier run's output folder.
    #[arg(long)]
    run: PathBuf,
    /// Output folder [default: <run>-<checker>-<search>]
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the output folder even if orchestrate did not write it.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    search: SearchArgs,
}

#[derive(Args)]
struct BaselineArgs {
    #[command(flatten)]
    spec: SpecArgs,
    /// Output folder [default: out/<spec file stem>-baseline]
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the output folder even if orchestrate did not write it.
    #[arg(long)]
    force: bool,
    /// Stop with "too large" past this many states.
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    max_states: u64,
    /// Stop with "timeout" after this many seconds.
    #[arg(long, default_value = "600", value_parser = parse_seconds)]
    timeout: Duration,
    /// Use the paper's bounded cumulative cost C<=K instead of the reachability reward.
    #[arg(long)]
    bounded_cost: Option<u32>,
    /// Stop with "out of memory" when Storm's address space passes this many GiB [default: the machine's].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    memory_limit: Option<u64>,
    /// Print pareto-baseline.json on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct AdaptArgs {
    /// The run's output folder.
    #[arg(long)]
    run: PathBuf,
    /// Events: a JSON array or JSON lines file, or `-` for JSON lines on stdin (one decision
    /// printed per event as it arrives). A file stops at its first bad event; stdin reads past bad
    /// lines and exits 2 at the end.
    #[arg(long)]
    events: String,
    /// Deploy this solution of pareto.json at the start [default: pareto.json's deployed].
    #[arg(long)]
    deploy: Option<usize>,
    #[arg(long, value_enum, default_value_t = Preference::Cost)]
    prefer: Preference,
    /// Checker for A2 and A3.
    #[arg(long, value_enum, default_value_t = CheckerKind::Native)]
    checker: CheckerKind,
    /// A3's planner.
    #[command(flatten)]
    planner: PlannerArgs,
    /// Where no plan keeps p_succ, deploy a degraded one instead of none, flagged: without the
    /// fewest tasks marked `optional` that let p_succ be kept, else the highest P at hand.
    #[arg(long)]
    degrade: bool,
    /// Each agent holds a share of p_succ and decides alone on changes to its own tasks (failures,
    /// PSuccess), from its own front; the mission decides where it cannot keep its share.
    #[arg(long)]
    decentralised: bool,
    /// Print adaptation.json on stdout (file mode).
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct SimulateArgs {
    #[arg(long)]
    run: PathBuf,
    #[arg(long, default_value = "10000", value_parser = parse_count::<{ orchestrate::simulate::MIN_RUNS }, 1_000_000_000>)]
    runs: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, default_value_t = 0.999, value_parser = parse_confidence)]
    confidence: f64,
    /// Feed each failure to the adaptation loop (C1) and report both executions.
    #[arg(long)]
    adaptive: bool,
    /// With --adaptive: the agents decide within their shares of p_succ (`adapt --decentralised`).
    #[arg(long, requires = "adaptive")]
    decentralised: bool,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ExportArgs {
    /// The run's output folder.
    #[arg(long)]
    run: PathBuf,
    #[arg(long, value_enum, default_value_t = ExportFormat::Behaviortree)]
    format: ExportFormat,
    /// Export this solution of pareto.json [default: the plan deployed last: adaptation.json's, else
    /// pareto.json's deployed one].
    #[arg(long)]
    solution: Option<usize>,
    /// The file to write, `-` for stdout [default: <run>/behaviortree.xml]; a file there is replaced
    /// only if `export` wrote it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the --out file even if orchestrate did not write it (never a file the export reads).
    #[arg(long)]
    force: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ExportFormat {
    /// BehaviorTree.CPP v4 XML (Nav2, Groot2).
    Behaviortree,
}

#[derive(Args)]
struct EditArgs {
    /// The spec file (NAME.json; a new one where none is there).
    spec: PathBuf,
}

#[derive(Args)]
struct ReportArgs {
    /// The output folder.
    dir: PathBuf,
}

#[derive(Args)]
struct CompareArgs {
    a: PathBuf,
    b: PathBuf,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct GenerateArgs {
    #[arg(long)]
    tasks: usize,
    #[arg(long)]
    agents: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Grid size as WxH.
    #[arg(long, default_value = "3x3", value_parser = parse_grid)]
    grid: (usize, usize),
    /// Agents on distinct random locations instead of all at l1.
    #[arg(long)]
    apart: bool,
    /// Each path's distance a random whole number from 1 to this.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    max_distance: u32,
    /// Each agent its own PSuccess per task type (0.85 to 1) and 1 to 3 attempts.
    #[arg(long)]
    varied: bool,
    /// The mission's p_succ.
    #[arg(long, default_value_t = 0.95, value_parser = parse_probability)]
    p_succ: f64,
    /// Spec file to write [default: stdout]; an existing file is replaced only if `generate` wrote it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the --out file even if orchestrate did not write it.
    #[arg(long)]
    force: bool,
}

/// S1-S2: the engine and how long it may take.
#[derive(Args)]
struct PlannerArgs {
    /// PlannerWorker engine, pinned by name; auto is cpsat, or enhsp-opt where distances are not whole
    /// after scaling by a power of ten.
    #[arg(long, value_enum, default_value_t = Engine::Auto)]
    planner: Engine,
    /// Seconds all of the planner's solves may take.
    #[arg(long, default_value = "300", value_parser = parse_seconds)]
    planner_timeout: Duration,
    /// psucc: least travel among the plans whose best P reaches p_succ; paper: the paper's
    /// cost-only planning.
    #[arg(long, value_enum, default_value_t = PlannerMode::Psucc)]
    planner_mode: PlannerMode,
    /// Anytime: the best plan found in this many seconds (a quick plan first), proven optimal or with
    /// its gap to a lower bound; replaces --planner-timeout.
    #[arg(long, value_parser = parse_seconds)]
    planner_budget: Option<Duration>,
    /// What S2 minimises: travel (the paper's), cost (travel plus each task's expected cost by the
    /// agent that does it, at its largest bound) or makespan (when the last agent is done if every
    /// first attempt succeeds); `cost,makespan` (run only): the trade-off, several allocations each
    /// verified [default: the spec's `objective` (adapt: the run's), else travel].
    #[arg(long, value_enum, value_delimiter = ',')]
    objective: Vec<Objective>,
    /// With `--objective cost,makespan`: the most allocations the trade-off looks for (at least 2).
    #[arg(long, default_value_t = orchestrate::tradeoff::POINTS as u16, value_parser = clap::value_parser!(u16).range(2..=100))]
    points: u16,
}

impl PlannerArgs {
    /// The planner's settings for one objective (a trade-off is `tradeoff`'s).
    fn config(&self) -> Result<PlannerConfig> {
        let objective = match self.objective[..] {
            [] => None,
            [one] => Some(one),
            _ => {
                let given = self.objective.iter().map(|o| o.to_string()).collect::<Vec<_>>().join(",");
                let why = "one objective, or the trade-off cost,makespan for `run`";
                return Err(orchestrate::Error::setting(orchestrate::error::Setting::Objective, Some(&given), why));
            }
        };
        Ok(PlannerConfig {
            engine: self.planner,
            timeout: self.planner_timeout,
            mode: self.planner_mode,
            anytime: self.planner_budget,
            objective,
        })
    }

    /// Whether the objectives ask for the trade-off of cost and makespan.
    fn tradeoff(&self) -> bool {
        let mut given = self.objective.clone();
        given.sort_by_key(|o| o.to_string());
        given.dedup();
        given == [Objective::Cost, Objective::Makespan]
    }
}

/// Where `run` writes.
#[derive(Args)]
struct OutArgs {
    /// Output folder [default: out/<spec file stem>]
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the output folder even if orchestrate did not write it (never `.`, `/`, the home folder
    /// or one above the working folder).
    #[arg(long)]
    force: bool,
}

/// A timeout in seconds: a finite number above 0, at most a year (a timer past that overflows).
fn parse_seconds(text: &str) -> std::result::Result<Duration, String> {
    const YEAR: f64 = 365.0 * 24.0 * 3600.0;
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s <= YEAR => Ok(Duration::from_secs_f64(s)),
        Ok(s) => Err(format!("{s} is not a number of seconds in (0, {YEAR}] (a year)")),
        Err(e) => Err(format!("not a number of seconds: {e}")),
    }
}

/// A whole number in [MIN, MAX].
fn parse_count<const MIN: usize, const MAX: usize>(text: &str) -> std::result::Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (MIN..=MAX).contains(&n) => Ok(n),
        Ok(n) => Err(format!("{n} is not in [{MIN}, {MAX}]")),
        Err(e) => Err(format!("not a whole number: {e}")),
    }
}

fn parse_confidence(text: &str) -> std::result::Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(c) if c > 0.0 && c < 1.0 => Ok(c),
        Ok(c) => Err(format!("{c} is not in (0, 1)")),
        Err(e) => Err(format!("not a number: {e}")),
    }
}

/// A probability in (0, 1], as p_succ takes.
fn parse_probability(text: &str) -> std::result::Result<f64, String> {
    match text.parse::<f64>() {
        Ok(p) if p > 0.0 && p <= 1.0 => Ok(p),
        _ => Err(format!("{text} is not a probability in (0, 1]")),
    }
}

fn parse_grid(text: &str) -> std::result::Result<(usize, usize), String> {
    let (w, h) = text.split_once('x').ok_or("expected WxH, e.g. 3x3")?;
    let (w, h): (usize, usize) =
        (w.parse().map_err(|e| format!("width: {e}"))?, h.parse().map_err(|e| format!("height: {e}"))?);
    // A larger grid writes a spec past what `run` reads (64 MiB).
    const MAX_LOCATIONS: usize = 100_000;
    if w.checked_mul(h).is_none_or(|n| n > MAX_LOCATIONS) {
        return Err(format!("{w}x{h} is more than {MAX_LOCATIONS} locations"));
    }
    Ok((w, h))
}

#[derive(Args)]
struct SearchArgs {
    /// NSGA-II population size.
    #[arg(long, default_value = "30", value_parser = parse_count::<1, 10_000>)]
    population: usize,
    /// NSGA-II evaluation budget.
    #[arg(long, default_value = "150", value_parser = parse_count::<1, 1_000_000_000>)]
    evaluations: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// auto: Storm where every model fits its state limit, else the native checker (said on stderr and
    /// in run.json).
    #[arg(long, value_enum, default_value_t = CheckerKind::Auto)]
    checker: CheckerKind,
    #[arg(long, value_enum, default_value_t = Composition::PerAgent)]
    composition: Composition,
    #[arg(long, value_enum, default_value_t = SearchKind::Nsga2)]
    search: SearchKind,
    /// Which feasible plan to deploy.
    #[arg(long, value_enum, default_value_t = Preference::Cost)]
    prefer: Preference,
    /// Seconds one model-checker call may take.
    #[arg(long, default_value = "120", value_parser = parse_seconds)]
    checker_timeout: Duration,
    /// Print pareto.json on stdout instead of the summary table.
    #[arg(long)]
    json: bool,
}

impl SearchArgs {
    fn config(&self) -> SearchConfig {
        SearchConfig {
            checker: self.checker,
            composition: self.composition,
            search: self.search,
            nsga2: Nsga2Config { population: self.population, evaluations: self.evaluations, seed: self.seed },
            preference: self.prefer,
            checker_timeout: self.checker_timeout,
            workers: orchestrate::workers::storm::default_workers(),
        }
    }
}

/// The trade-off's allocations, one line each.
fn tradeoff_table(t: &orchestrate::tradeoff::Tradeoff) -> String {
    use orchestrate::template::number;
    let mut out = format!("{} allocations of the trade-off of cost and makespan:\n", t.allocations.len());
    for a in &t.allocations {
        let verified = match (a.probability_of_success, a.expected_cost) {
            (Some(p), Some(e)) => format!("P {p:.6}, E {}", number(e)),
            _ => "no feasible bounds".into(),
        };
        out += &format!(
            "  {}: makespan {} (worst case {}), S2 cost {}, travel {}; {verified}\n",
            a.folder,
            number(a.makespan.nominal),
            number(a.makespan.worst_case),
            number(a.cost),
            number(a.travel)
        );
    }
    for s in &t.skipped {
        out += &format!(
            "  skipped ({}{}): {}\n",
            s.objective,
            s.deadline.map_or(String::new(), |d| format!(" by {}", number(d))),
            s.reason
        );
    }
    out
}

fn print_outcome(outcome: &pipeline::Outcome, json: bool) -> Result<()> {
    if json {
        say!("{}", to_json(&outcome.report)?);
    } else {
        say!("{}", summary_table(&outcome.report));
        sayln!("files: {}", outcome.out.display());
    }
    Ok(())
}

/// The library's progress on stderr: a line as each stage starts, S4's bar, warnings. A stderr that
/// cannot be written loses the progress, not the work.
fn stderr_progress() -> Progress {
    let bar: std::sync::Mutex<Option<indicatif::ProgressBar>> = std::sync::Mutex::new(None);
    Progress::to(move |event| {
        let mut bar = bar.lock().unwrap_or_else(|e| e.into_inner());
        let line = |text: String| {
            let _ = writeln!(std::io::stderr(), "{text}");
        };
        match event {
            Event::Stage { stage, doing } => {
                if let Some(b) = bar.take() {
                    b.finish_and_clear();
                }
                line(format!("[{stage}] {doing}"));
            }
            Event::Evaluations { done, total } => {
                let b = bar.get_or_insert_with(|| {
                    let b =
                        indicatif::ProgressBar::with_draw_target(Some(*total), indicatif::ProgressDrawTarget::stderr());
                    if let Ok(style) =
                        indicatif::ProgressStyle::with_template("[S4] {bar:40} {pos}/{len} evaluations ({elapsed})")
                    {
                        b.set_style(style);
                    }
                    b
                });
                b.set_length(*total);
                b.set_position(*done);
                if done >= total {
                    b.finish_and_clear();
                    *bar = None;
                }
            }
            Event::Working { what, seconds } => line(format!("  ... {what} still running ({seconds} s)")),
            Event::Detail(text) => line(format!("  {text}")),
            Event::Step(text) => match bar.as_ref() {
                Some(b) => b.suspend(|| line(text.clone())),
                None => line(text.clone()),
            },
            Event::Warning(message) => match bar.as_ref() {
                Some(b) => b.suspend(|| line(format!("warning: {message}"))),
                None => line(format!("warning: {message}")),
            },
        }
    })
}

fn execute(cli: Cli) -> Result<()> {
    let mut session = Session::new(stderr_progress());
    let session = &mut session;
    match cli.command {
        Command::Run(args) => run_command(args, session),
        Command::Synthesize(args) => synthesize_command(args, session),
        Command::Baseline(args) => baseline_command(args),
        Command::Adapt(args) => adapt_command(args, session),
        Command::Simulate(args) => simulate_command(args, session),
        Command::Report(args) => report_command(args),
        Command::Compare(args) => compare_command(args),
        Command::Generate(args) => generate_command(args),
        Command::Export(args) => export_command(args),
        Command::Reproduce(args) => reproduce_command(args),
        Command::Edit(args) => edit_command(args),
        Command::Schema => {
            say!("{}", to_json(&orchestrate::mission::unknown::schema())?);
            Ok(())
        }
    }
}

/// `orchestrate reproduce`: the paper's evaluation into a results folder.
fn reproduce_command(ReproduceArgs { quick, only, out }: ReproduceArgs) -> Result<()> {
    use orchestrate_reproduce::{Part, ReproduceConfig, reproduce};
    let parts = if only.is_empty() {
        Part::ALL.to_vec()
    } else {
        Part::ALL
            .into_iter()
            .filter(|p| {
                only.iter().any(|o| {
                    matches!((o, p), (PartArg::Rq1, Part::Rq1) | (PartArg::Rq2, Part::Rq2) | (PartArg::Rq3, Part::Rq3))
                })
            })
            .collect()
    };
    let out = out.unwrap_or_else(|| PathBuf::from(if quick { "results-quick" } else { "results" }));
    let command =
        std::iter::once("orchestrate".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ");
    let written = reproduce(&ReproduceConfig { quick, parts, out, command }, &stderr_progress())?;
    for path in written {
        sayln!("{}", path.display());
    }
    Ok(())
}

/// `orchestrate run`: S0-S4.
fn run_command(RunArgs { spec, out, planner, search }: RunArgs, session: &mut Session) -> Result<()> {
    let target = Target { out: out.out.unwrap_or_else(|| pipeline::default_out(&spec.spec)), force: out.force };
    if planner.tradeoff() {
        let config = PlannerArgs { objective: Vec::new(), ..planner }.config()?;
        let outcome = orchestrate::tradeoff::run(
            spec.file(),
            target,
            &config,
            &search.config(),
            usize::from(planner.points),
            session,
        )?;
        if search.json {
            say!("{}", to_json(&outcome.tradeoff)?);
        } else {
            say!("{}", tradeoff_table(&outcome.tradeoff));
            sayln!("files: {}", outcome.out.display());
        }
        return Ok(());
    }
    let outcome = pipeline::run(spec.file(), target, &planner.config()?, &search.config(), session)?;
    print_outcome(&outcome, search.json)
}

/// `orchestrate synthesize`: S3-S4 from an earlier run.
fn synthesize_command(SynthesizeArgs { run, out, force, search }: SynthesizeArgs, session: &mut Session) -> Result<()> {
    let out = out.unwrap_or_else(|| {
        let folder = run.canonicalize().unwrap_or_else(|_| run.clone());
        let name = folder.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let name = format!("{name}-{}-{}", search.checker, search.search);
        folder.with_file_name(file_name(&name))
    });
    let outcome = pipeline::synthesize(&run, Target { out, force }, &search.config(), session)?;
    print_outcome(&outcome, search.json)
}

/// `orchestrate baseline`: the full-MDP baseline.
fn baseline_command(
    BaselineArgs { spec, out, force, max_states, timeout, bounded_cost, memory_limit, json }: BaselineArgs,
) -> Result<()> {
    let progress = stderr_progress();
    let (_, mission, unknown) = spec.file().read()?;
    for field in unknown {
        progress.warn(field.to_string());
    }
    let spec = spec.spec;
    let out = out.unwrap_or_else(|| {
        let mut p = pipeline::default_out(&spec).into_os_string();
        p.push("-baseline");
        PathBuf::from(p)
    });
    let config = BaselineConfig { max_states, timeout, bounded_cost, memory_limit: memory_limit.map(|g| g << 30) };
    let (result, out) = write_baseline(&mission, &config, &Target { out, force }, &spec, &progress)?;
    if json {
        say!("{}", to_json(&result)?);
    } else {
        say!("{}", result.summary(&mission.name));
        sayln!("files: {}", out.display());
    }
    Ok(())
}

/// `orchestrate adapt`: run-time adaptation.
fn adapt_command(
    AdaptArgs { run, events, deploy, prefer, checker, planner, degrade, decentralised, json }: AdaptArgs,
    session: &mut Session,
) -> Result<()> {
    let planner = planner.config()?;
    let mut config = AdaptConfig { deploy, planner, degrade, decentralised, ..AdaptConfig::default() };
    config.search.checker = checker;
    config.search.preference = prefer;
    let live = events == "-";
    // A file is read and split before the session starts, so a missing or unparsable one leaves
    // the run's adaptation.json alone.
    let file = if live {
        None
    } else {
        let sets = read_events(&orchestrate::files::read_record(std::path::Path::new(&events))?)?;
        if sets.is_empty() {
            return Err(orchestrate::Error::invalid(events, "holds no events"));
        }
        Some(sets)
    };
    let mut monitor = Monitor::open(&run, config)?;
    // The planner worker loads with the session, before any event is decided, so that an A3 costs
    // its solve, not the worker's start.
    if let Some(engine) = monitor.replan_engine() {
        session.start_planner(engine)?;
    }
    let status = match file {
        None => monitor.follow(std::io::stdin().lock(), std::io::stdout(), std::io::stderr(), session),
        Some(events) => monitor.replay(events, session),
    };
    // The report and the table show the decisions kept, also when the session ends in an error.
    orchestrate::report::html::write_report(&run)?;
    if json {
        say!("{}", to_json(monitor.log())?);
    } else if !live {
        say!("{}", monitor.log().table());
    }
    status
}

/// `orchestrate simulate`: Monte Carlo executions.
fn simulate_command(
    SimulateArgs { run, runs, seed, confidence, adaptive, decentralised, json }: SimulateArgs,
    session: &mut Session,
) -> Result<()> {
    let adaptation =
        orchestrate::monitor::knowledge(&run, AdaptConfig { replan: false, decentralised, ..AdaptConfig::default() })?;
    let report = simulate(&adaptation, &SimulationConfig { runs, seed, confidence, adaptive }, session)?;
    if json {
        say!("{}", to_json(&report)?);
    } else {
        say!("{}", report.summary(confidence));
    }
    Ok(())
}

/// `orchestrate edit`: the editor's URL on stdout, then it serves until the process is stopped.
fn edit_command(EditArgs { spec }: EditArgs) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| orchestrate::Error::io(std::path::Path::new("orchestrate edit"), e))?;
    runtime.block_on(async {
        let bound = orchestrate_editor::bind(&spec).await?;
        sayln!("{}", bound.url);
        let _ = writeln!(std::io::stderr(), "editing {}; Ctrl-C ends the editor", spec.display());
        bound.serve().await
    })
}

/// `orchestrate report`: report.html again.
fn report_command(ReportArgs { dir }: ReportArgs) -> Result<()> {
    orchestrate::output::check_ours(&dir, "report writes report.html and pareto.svg")?;
    orchestrate::report::html::write_report(&dir)?;
    sayln!("{}", dir.join("report.html").display());
    Ok(())
}

/// `orchestrate compare`: two fronts side by side.
fn compare_command(CompareArgs { a, b, json }: CompareArgs) -> Result<()> {
    let (ra, rb) = (orchestrate::files::read_report(&a)?, orchestrate::files::read_report(&b)?);
    let c = compare::compare(&a.display().to_string(), &ra, &b.display().to_string(), &rb);
    if json {
        say!("{}", to_json(&c)?)
    } else {
        say!("{}", c.table())
    }
    Ok(())
}

/// `orchestrate export`: the deployed plan as a behaviour tree.
fn export_command(ExportArgs { run, format, solution, out, force }: ExportArgs) -> Result<()> {
    use orchestrate::files::{FileTarget, Owner};
    if out.is_none() {
        orchestrate::output::check_ours(&run, "export writes behaviortree.xml")?;
    }
    let deployment = orchestrate::export::deployment(&run, solution)?;
    let (out, owner) = match out {
        Some(out) => {
            (out, Owner::User { force, written_by: orchestrate::export::written_by, what: "orchestrate export" })
        }
        None => (run.join("behaviortree.xml"), Owner::Folder),
    };
    let text = match format {
        ExportFormat::Behaviortree => orchestrate::export::behaviour_tree(&deployment)?,
    };
    if out.as_os_str() == "-" {
        say!("{text}");
        return Ok(());
    }
    FileTarget { path: &out, owner, inputs: &deployment.inputs }.write(text)?;
    sayln!("{}", out.display());
    Ok(())
}

/// `orchestrate generate`: a random mission spec.
fn generate_command(args: GenerateArgs) -> Result<()> {
    let GenerateArgs { tasks, agents, seed, grid, apart, max_distance, varied, p_succ, out, force } = args;
    let (width, height) = grid;
    let spec = generate(&Generation { tasks, agents, seed, width, height, apart, max_distance, varied, p_succ })?;
    let text = orchestrate::generate::spec_text(&spec)?;
    match out {
        Some(path) => orchestrate::files::write_generated_spec(&path, &text, force),
        None => {
            say!("{text}");
            Ok(())
        }
    }
}

fn main() {
    let cli = Cli::parse();
    orchestrate::workers::process::handle_signals();
    if let Err(e) = orchestrate::workers::process::ensure_open_files().and_then(|()| execute(cli)) {
        // A closed pipe (`orchestrate run ... | head`) is the reader's choice, not a failure.
        if matches!(&e, orchestrate::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe) {
            std::process::exit(orchestrate::error::exit::SUCCESS);
        }
        if orchestrate::workers::process::stopping_for(&e) {
            // The signal's clean-up is under way and exits with the signal's code.
            loop {
                std::thread::park();
            }
        }
        let _ = writeln!(std::io::stderr(), "error: {}", e.for_command_line());
        std::process::exit(e.exit_code());
    }
}
