//! Monte Carlo execution of the deployed plan, failures drawn from PSuccess, to check the verified P
//! and E against what executions give.
//!
//! In each run every agent walks its actions: a move costs its distance; a task is attempted, at
//! CostT(a, t) per attempt, until it succeeds or its bound is spent, when a give-up step (also CostT)
//! stops the agent. The mission succeeds iff every agent finishes. The success rate gets a Wilson score
//! interval, the mean cost a normal (CLT) interval with the sample standard deviation. A successful
//! run's duration is its schedule's makespan with the attempts it made (plan::schedule); the
//! durations are counted by value, so memory stays bounded by the plan's worst case, not the runs.
//!
//! Adaptive runs take the attempts in schedule order and report each failure, as C1, to a copy of the
//! adaptation loop with A3 disabled (so no planner runs): a failure that would spend a bound may make
//! A1 switch to a plan of the set with a larger one; the agent gives up only when the bound deployed
//! after the decision is spent. Once an agent has stopped the mission has failed, and the loop is no
//! longer consulted.

use crate::adapt::{Adaptation, Change, DecisionKind, Event, timeline};
use crate::engines::Engines;
use crate::error::{Error, Result, Setting};
use crate::plan::Step;
use crate::record::{AdaptiveReport, DurationReport, SchemaVersion, SimulationReport};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationConfig {
    pub runs: usize,
    pub seed: u64,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// Also run with the adaptation loop.
    pub adaptive: bool,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig { runs: 10_000, seed: 1, confidence: 0.999, adaptive: false }
    }
}

impl SimulationReport {
    /// The text `orchestrate simulate` prints: each rate and mean with its interval at `confidence`,
    /// beside the verified values.
    pub fn summary(&self, confidence: f64) -> String {
        let mut out = format!(
            "{} simulated executions of the deployed plan (intervals at {}%):\n",
            self.runs,
            confidence * 100.0
        );
        out.push_str(&format!(
            "  success rate {:.6} in [{:.6}, {:.6}]; verified P = {:.9}\n",
            self.success_rate, self.success_interval[0], self.success_interval[1], self.verified_probability
        ));
        out.push_str(&format!(
            "  mean cost    {:.6} in [{:.6}, {:.6}]; verified E = {:.9}\n",
            self.mean_cost, self.cost_interval[0], self.cost_interval[1], self.verified_cost
        ));
        if let Some(a) = &self.adaptive {
            out.push_str(&format!(
                "  with adaptation: success rate {:.6} in [{:.6}, {:.6}], mean cost {:.6} in [{:.6}, {:.6}], {} adaptations\n",
                a.success_rate,
                a.success_interval[0],
                a.success_interval[1],
                a.mean_cost,
                a.cost_interval[0],
                a.cost_interval[1],
                a.adaptations
            ));
        }
        if let Some(d) = &self.duration {
            out.push_str(&format!(
                "  duration     mean {:.3}, median {}, 90% {}, 99% {}, longest {} of the successful runs; \
                 nominal {}, worst case {} (one unit per move and attempt)\n",
                d.mean, d.median, d.p90, d.p99, d.max, d.nominal, d.worst_case
            ));
        }
        out
    }
}

/// The fewest runs a simulation takes: its intervals need a sample variance.
pub const MIN_RUNS: usize = 2;

/// Simulates the deployed plan of an adaptation that has received no event yet.
pub fn simulate(
    knowledge: &Adaptation,
    config: &SimulationConfig,
    engines: &mut dyn Engines,
) -> Result<SimulationReport> {
    if config.runs < MIN_RUNS {
        let runs = config.runs.to_string();
        return Err(Error::setting(Setting::Runs, Some(&runs), format!("is less than {MIN_RUNS}")));
    }
    if !(config.confidence > 0.0 && config.confidence < 1.0) {
        let confidence = config.confidence.to_string();
        return Err(Error::setting(Setting::Confidence, Some(&confidence), "is not in (0, 1)"));
    }
    if knowledge.time().is_some() {
        return Err(Error::invalid("simulate", "the adaptation has already received events"));
    }
    let z = normal_quantile(0.5 + config.confidence / 2.0);
    let verified = knowledge.verified()?;
    let mut batch = |adaptive: bool| -> Result<(Summary, Sums)> {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        // Running sums, not the runs: memory stays the same for any number of runs.
        let mut sums = Sums::default();
        for _ in 0..config.runs {
            sums.add(&run_once(knowledge, adaptive, &mut rng, engines, &mut |_, _| ())?);
        }
        Ok((sums.summary(z), sums))
    };
    let (plain, sums) = batch(false)?;
    let adaptive = if config.adaptive {
        let (s, sums) = batch(true)?;
        let adaptations = sums.adaptations;
        Some(AdaptiveReport {
            success_rate: s.success_rate,
            success_interval: s.success_interval,
            mean_cost: s.mean_cost,
            cost_interval: s.cost_interval,
            adaptations,
        })
    } else {
        None
    };
    Ok(SimulationReport {
        schema_version: SchemaVersion::default(),
        runs: config.runs,
        success_rate: plain.success_rate,
        success_interval: plain.success_interval,
        mean_cost: plain.mean_cost,
        cost_interval: plain.cost_interval,
        verified_probability: verified.probability_of_success,
        verified_cost: verified.expected_cost,
        adaptive,
        duration: sums.duration(knowledge),
    })
}

struct RunOutcome {
    success: bool,
    cost: f64,
    adaptations: u64,
    /// The makespan of a successful run.
    duration: Option<f64>,
}

/// One adaptive execution of the deployed plan, its attempts drawn from `seed`: each failure goes
/// to the adaptation loop, and `observe` sees each decision with the knowledge after it (a test
/// checks every decision of a stream this way). Whether the mission succeeded.
pub fn observed(
    knowledge: &Adaptation,
    seed: u64,
    engines: &mut dyn Engines,
    observe: &mut dyn FnMut(&Adaptation, &crate::adapt::Decision),
) -> Result<bool> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(run_once(knowledge, true, &mut rng, engines, observe)?.success)
}

fn run_once(
    knowledge: &Adaptation,
    adaptive: bool,
    rng: &mut ChaCha8Rng,
    engines: &mut dyn Engines,
    observe: &mut dyn FnMut(&Adaptation, &crate::adapt::Decision),
) -> Result<RunOutcome> {
    let (mission, plan) = (knowledge.mission(), knowledge.plan());
    let agents = plan.agents();
    let sequences: Vec<Vec<usize>> =
        agents.iter().map(|a| (0..plan.actions.len()).filter(|&i| plan.actions[i].agent == *a).collect()).collect();
    let mut cursor = vec![0; agents.len()];
    let mut stopped = vec![false; agents.len()];
    let mut failures = vec![0; plan.actions.len()];
    let mut bounds = knowledge.deployed().max_attempts.clone();
    // Made at the first failure: until then the loop's knowledge is the initial one.
    let mut adaptation: Option<Adaptation> = None;
    let (mut cost, mut adaptations) = (0.0, 0);
    loop {
        for (k, sequence) in sequences.iter().enumerate() {
            while let Some(Step::Move { from, to }) = sequence.get(cursor[k]).map(|&i| &plan.actions[i].step) {
                cost += mission.distance(from, to).expect("the plan replays");
                cursor[k] += 1;
            }
        }
        let mut live = (0..agents.len()).filter(|&k| !stopped[k] && cursor[k] < sequences[k].len());
        // The loop must hear of failures in time order, so the earliest next attempt goes first.
        let schedule = adaptive.then(|| timeline(mission, plan, &failures));
        let next = match &schedule {
            Some(s) => live.min_by(|&j, &k| {
                let next = |k: usize| *s.actions[sequences[k][cursor[k]]].attempts.last().expect("an attempt");
                next(j).total_cmp(&next(k))
            }),
            None => live.next(),
        };
        let Some(k) = next else { break };
        let i = sequences[k][cursor[k]];
        let Step::Do { task, .. } = &plan.actions[i].step else { unreachable!("moves were walked") };
        let agent = agents[k];
        let c = mission.capability(agent, task).expect("the plan replays");
        cost += c.cost;
        if rng.random::<f64>() < c.probability_of_success {
            cursor[k] += 1;
            continue;
        }
        failures[i] += 1;
        if let Some(s) = schedule.filter(|_| !stopped.contains(&true)) {
            let a = adaptation.get_or_insert_with(|| {
                let mut fork = knowledge.clone();
                fork.config.replan = false;
                fork
            });
            let time = a.start + s.actions[i].attempts.last().expect("an attempt");
            let event = Event { time, change: Change::TaskFailure { agent: agent.to_string(), task: task.clone() } };
            // A decision that failed (its checker erred) is an error here, not a run without adaptation.
            let decision = match a.apply_set(std::slice::from_ref(&event), engines)? {
                crate::adapt::Applied { failure: Some(failure), .. } => return Err(failure),
                applied => applied.decision,
            };
            observe(a, &decision);
            if matches!(decision.decision, DecisionKind::A1 | DecisionKind::A2 | DecisionKind::A3) {
                adaptations += 1;
            }
            bounds.clone_from(&a.deployed().max_attempts);
        }
        if failures[i] >= bounds[agent][task] {
            cost += c.cost;
            stopped[k] = true;
        }
    }
    let success = !stopped.contains(&true);
    let duration = success.then(|| {
        let attempts: Vec<u32> = failures.iter().map(|f| f + 1).collect();
        crate::plan::schedule::Schedule::new(mission, plan, &attempts).makespan
    });
    Ok(RunOutcome { success, cost, adaptations, duration })
}

struct Summary {
    success_rate: f64,
    success_interval: [f64; 2],
    mean_cost: f64,
    cost_interval: [f64; 2],
}

/// The runs so far: their count, successes, adaptations, the sum of their costs, and the running mean
/// and sum of squared deviations of the costs (Welford's update, stable for any count).
#[derive(Default)]
struct Sums {
    runs: u64,
    successes: u64,
    adaptations: u64,
    cost: f64,
    mean: f64,
    squares: f64,
    /// The successful runs' durations.
    durations: Vec<f64>,
}

impl Sums {
    fn add(&mut self, run: &RunOutcome) {
        self.runs += 1;
        self.successes += u64::from(run.success);
        self.adaptations += run.adaptations;
        self.cost += run.cost;
        let delta = run.cost - self.mean;
        self.mean += delta / self.runs as f64;
        self.squares += delta * (run.cost - self.mean);
        if let Some(d) = run.duration {
            self.durations.push(d);
        }
    }

    /// The durations' mean and quantiles (the least duration that `q` of the successful runs do not
    /// exceed), beside the deployed plan's makespans.
    fn duration(&self, knowledge: &Adaptation) -> Option<DurationReport> {
        let mut sorted = self.durations.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let &max = sorted.last()?;
        let quantile = |q: f64| sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1];
        let (mission, plan) = (knowledge.mission(), knowledge.plan());
        use crate::plan::schedule::Schedule;
        Some(DurationReport {
            mean: sorted.iter().sum::<f64>() / n as f64,
            median: quantile(0.5),
            p90: quantile(0.9),
            p99: quantile(0.99),
            max,
            nominal: Schedule::nominal(mission, plan).makespan,
            worst_case: Schedule::worst_case(mission, plan, &knowledge.deployed().max_attempts).makespan,
        })
    }

    fn summary(&self, z: f64) -> Summary {
        let n = self.runs as f64;
        let mean = self.cost / n;
        Summary {
            success_rate: self.successes as f64 / n,
            success_interval: rate_interval(self.successes as f64, n, z),
            mean_cost: mean,
            cost_interval: mean_interval(mean, self.squares / (n - 1.0), n, z),
        }
    }
}

/// Wilson's score interval of a success rate, `successes` of `n`, at the normal quantile `z`.
pub fn rate_interval(successes: f64, n: f64, z: f64) -> [f64; 2] {
    let p = successes / n;
    let z2 = z * z;
    let scale = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / scale;
    let half = z / scale * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [centre - half, centre + half]
}

/// The normal interval of a mean of `n` values with sample variance `variance`.
pub fn mean_interval(mean: f64, variance: f64, n: f64, z: f64) -> [f64; 2] {
    let spread = z * (variance / n).sqrt();
    [mean - spread, mean + spread]
}

/// The standard normal quantile: Acklam's rational approximation (relative error 1.2e-9), then one
/// Halley step on the exact CDF, which brings it to double precision. Hand-written rather than
/// statrs 0.18, whose CDF is off by 1.1e-12 at z = 1.96 (tests/runtime/simulate.rs asks for 1e-14).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] =
        [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    const LOW: f64 = 0.02425;
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        let r = (-2.0 * q.ln()).sqrt();
        (((((C[0] * r + C[1]) * r + C[2]) * r + C[3]) * r + C[4]) * r + C[5])
            / ((((D[0] * r + D[1]) * r + D[2]) * r + D[3]) * r + 1.0)
    };
    let x = if p < LOW {
        tail(p)
    } else if p > 1.0 - LOW {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

/// The standard normal CDF, through erfc.
pub fn normal_cdf(x: f64) -> f64 {
    let y = x / std::f64::consts::SQRT_2;
    if y >= 0.0 { 1.0 - erfc(y) / 2.0 } else { erfc(-y) / 2.0 }
}

/// erfc(y) for y >= 0, to about 1e-15 relative: below 1 as 1 - erf from its series of positive terms
/// erf(y) = 2/sqrt(pi) e^{-y^2} sum_n 2^n y^{2n+1} / (1*3*...*(2n+1)); above, by the continued fraction
/// erfc(y) = e^{-y^2}/sqrt(pi) / (y + (1/2)/(y + 1/(y + (3/2)/(y + ...)))).
fn erfc(y: f64) -> f64 {
    let front = (-y * y).exp() / std::f64::consts::PI.sqrt();
    if y < 1.0 {
        let (mut term, mut sum, mut n) = (y, y, 0.0);
        while term > sum * 1e-17 {
            term *= 2.0 * y * y / (2.0 * n + 3.0);
            sum += term;
            n += 1.0;
        }
        1.0 - 2.0 * front * sum
    } else {
        let mut f = y;
        for k in (1..=200).rev() {
            f = y + (k as f64 / 2.0) / f;
        }
        front / f
    }
}
