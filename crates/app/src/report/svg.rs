//! The report's two charts as standalone SVG: the Pareto front and the plan's per-agent timeline.
//!
//! Written by hand rather than through a plotting crate so that every element carries a stable id or
//! class (tests and readers can find the front, the p_succ line, the deployed plan) and the output uses
//! presentation attributes and a generic font only: it looks the same as a file or inlined in a page, and
//! needs nothing fetched.

use crate::error::{Error, Result};
use crate::plan::schedule::Schedule;
use crate::plan::{Plan, Step};
use crate::record::ParetoReport;

const FEASIBLE: &str = "#2a9d8f";
const INFEASIBLE: &str = "#e76f51";
const DEPLOYED: &str = "#1d3557";
const LAST: &str = "#c2255c";
const MOVE: &str = "#8d99ae";
const TASK: &str = "#457b9d";
const GRID: &str = "#e3e6ea";
const INK: &str = "#222";

/// Escapes text for XML content and attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A linear map from a data interval onto a pixel interval (which may run backwards, as y does).
struct Scale {
    lo: f64,
    hi: f64,
    from: f64,
    to: f64,
}

impl Scale {
    fn at(&self, v: f64) -> f64 {
        self.from + (v - self.lo) / (self.hi - self.lo) * (self.to - self.from)
    }
}

/// The most decimals a tick label shows: past a float's precision they would only show noise.
const MOST_DECIMALS: usize = 15;

/// About `count`, and at most `count + 1`, round tick values (steps of 1, 2 or 5 times a power of ten)
/// within [lo, hi], and the decimals their labels need; none where the span is empty, too small for a
/// float to step through, or too wide for one to hold.
fn ticks(lo: f64, hi: f64, count: usize) -> (Vec<f64>, usize) {
    let raw = (hi - lo) / count as f64;
    if !(raw.is_normal() && raw > 0.0) {
        return (Vec::new(), 0);
    }
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * power).find(|s| *s >= raw).unwrap_or(10.0 * power);
    if !step.is_finite() {
        return (Vec::new(), 0);
    }
    let decimals = ((-step.log10().floor()).max(0.0) as usize).min(MOST_DECIMALS);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    // Far from 0 the divisions round, and the casts saturate: the count, not the span, bounds the ticks.
    ((first..=last).take(count + 1).map(|k| k as f64 * step).collect(), decimals)
}

/// The data interval [lo, hi] widened by `pad` of its span on each side (by a little around a single
/// value), then clamped to `limits`.
fn padded(lo: f64, hi: f64, pad: f64, limits: (f64, f64)) -> (f64, f64) {
    let margin = if hi > lo { pad * (hi - lo) } else { (lo.abs() * 0.05).max(0.005) };
    ((lo - margin).max(limits.0), (hi + margin).min(limits.1))
}

/// The Pareto front: expected cost against P[success], feasible and infeasible points, the p_succ line
/// over the shaded feasible region, and the deployed plan ringed.
/// The front's plot; point i is labelled `numbers[i]`, its place in pareto.json. `last`, after
/// adaptation, is the point deployed last (squared, beside the ring of the one deployed first).
pub fn pareto_svg(report: &ParetoReport, numbers: &[usize], last: Option<usize>) -> Result<String> {
    let p_succ = report.mission_probability_of_success;
    let points = &report.solutions;
    if let Some(i) = points.iter().position(|s| !s.probability_of_success.is_finite() || !s.expected_cost.is_finite()) {
        return Err(Error::invalid(format!("pareto.json solutions[{i}]"), "non-finite objective value"));
    }
    if !p_succ.is_finite() {
        return Err(Error::invalid("pareto.json mission_probability_of_success", "not a finite number"));
    }
    for (what, d) in [("pareto.json deployed", report.deployed), ("the plan deployed last", last)] {
        if let Some(d) = d.filter(|d| *d >= points.len()) {
            return Err(Error::invalid(what, format!("index {d} of {} solutions", points.len())));
        }
    }
    let (w, h) = (720.0, 440.0);
    let (left, right, top, bottom) = (84.0, 24.0, 64.0, 56.0);
    let min_max = |values: &mut dyn Iterator<Item = f64>| {
        values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    // With no solutions there is no cost range: a unit one keeps the axes drawable.
    let (x_lo, x_hi) = match min_max(&mut points.iter().map(|s| s.expected_cost)) {
        (lo, hi) if lo <= hi => padded(lo, hi, 0.06, (f64::NEG_INFINITY, f64::INFINITY)),
        _ => (0.0, 1.0),
    };
    let (p_lo, p_hi) = min_max(&mut points.iter().map(|s| s.probability_of_success).chain([p_succ]));
    let (y_lo, y_hi) = padded(p_lo, p_hi, 0.08, (0.0, 1.0));
    let x = Scale { lo: x_lo, hi: x_hi, from: left, to: w - right };
    let y = Scale { lo: y_lo, hi: y_hi, from: h - bottom, to: top };

    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"pareto-plot\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"12\" fill=\"{INK}\" role=\"img\" aria-labelledby=\"pareto-title\">\n"
    );
    out += &format!("<rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>\n");
    out += &format!(
        "<text id=\"pareto-title\" x=\"{left}\" y=\"24\" font-size=\"16\" font-weight=\"bold\">Pareto front: {}</text>\n",
        escape(&report.spec)
    );
    let mut entries = vec![
        ("legend-feasible", format!("<circle r=\"5\" fill=\"{FEASIBLE}\"/>"), "feasible"),
        ("legend-infeasible", format!("<circle r=\"5\" fill=\"{INFEASIBLE}\"/>"), "infeasible"),
        (
            "legend-region",
            format!("<rect x=\"-6\" y=\"-6\" width=\"12\" height=\"12\" fill=\"{FEASIBLE}\" fill-opacity=\"0.15\"/>"),
            "P ≥ p_succ",
        ),
    ];
    // A front shown for the plan deployed last rings no first one.
    if report.deployed.is_some() {
        entries.insert(
            2,
            (
                "legend-deployed",
                format!("<circle r=\"9\" fill=\"none\" stroke=\"{DEPLOYED}\" stroke-width=\"2\"/>"),
                if last.is_some() { "deployed first" } else { "deployed" },
            ),
        );
    }
    if last.is_some() {
        entries.push((
            "legend-deployed-last",
            format!("<rect x=\"-8\" y=\"-8\" width=\"16\" height=\"16\" fill=\"none\" stroke=\"{LAST}\" stroke-width=\"2\"/>"),
            "deployed last",
        ));
    }
    legend(&mut out, left, 46.0, &entries);

    let py = y.at(p_succ);
    out += &format!(
        "<rect id=\"feasible-region\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{FEASIBLE}\" fill-opacity=\"0.12\"/>\n",
        f(left),
        f(top),
        f(w - right - left),
        f(py - top)
    );
    let (x, y) = (
        Axis { scale: x, title: "expected cost E[cost]", log: false },
        Axis { scale: y, title: "P[success]", log: false },
    );
    axes(&mut out, "", &x, &y, (left, w - right, top, h - bottom));

    out += &format!(
        "<line id=\"psucc-line\" data-p=\"{p_succ}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{FEASIBLE}\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>\n",
        f(left),
        f(py),
        f(w - right),
        f(py)
    );
    out += &format!(
        "<text id=\"psucc-label\" x=\"{}\" y=\"{}\" text-anchor=\"end\" fill=\"{FEASIBLE}\" font-weight=\"bold\">p_succ = {}</text>\n",
        f(w - right - 4.0),
        f(py - 6.0),
        escape(&crate::template::number(p_succ))
    );

    // The front as a line in cost order, behind its points, to show its shape.
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].expected_cost.total_cmp(&points[b].expected_cost));
    let line: Vec<String> = order
        .iter()
        .map(|&i| format!("{},{}", f(x.at(points[i].expected_cost)), f(y.at(points[i].probability_of_success))))
        .collect();
    out += "<g id=\"pareto-front\">\n";
    out += &format!(
        "<polyline class=\"front-line\" points=\"{}\" fill=\"none\" stroke=\"#adb5bd\" stroke-width=\"1\"/>\n",
        line.join(" ")
    );
    for (s, n) in points.iter().zip(numbers) {
        let (class, colour) = if s.feasible { ("feasible", FEASIBLE) } else { ("infeasible", INFEASIBLE) };
        out += &format!(
            "<circle class=\"point {class}\" data-index=\"{n}\" cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"1\">\
             <title>#{n}: P = {:.9}, E[cost] = {:.6} ({class})</title></circle>\n",
            f(x.at(s.expected_cost)),
            f(y.at(s.probability_of_success)),
            s.probability_of_success,
            s.expected_cost
        );
    }
    out += "</g>\n";
    // The label goes to the point's left when the right edge is near; the last one's above the point.
    let at = |d: usize| (x.at(points[d].expected_cost), y.at(points[d].probability_of_success));
    let side = |cx: f64| if cx > w - right - 110.0 { (cx - 14.0, "end") } else { (cx + 14.0, "start") };
    if let Some(d) = report.deployed {
        let ((cx, cy), (lx, anchor)) = (at(d), side(at(d).0));
        let d = numbers[d];
        let name = if last.is_some() { "deployed first" } else { "deployed" };
        out += &format!(
            "<g id=\"deployed\" data-index=\"{d}\"><circle cx=\"{}\" cy=\"{}\" r=\"10\" fill=\"none\" stroke=\"{DEPLOYED}\" stroke-width=\"2\"/>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"{anchor}\" fill=\"{DEPLOYED}\" font-weight=\"bold\">{name} #{d}</text></g>\n",
            f(cx),
            f(cy),
            f(lx),
            f(cy + 18.0)
        );
    }
    if let Some(d) = last {
        let ((cx, cy), (lx, anchor)) = (at(d), side(at(d).0));
        let d = numbers[d];
        out += &format!(
            "<g id=\"deployed-last\" data-index=\"{d}\"><rect x=\"{}\" y=\"{}\" width=\"24\" height=\"24\" fill=\"none\" stroke=\"{LAST}\" stroke-width=\"2\"/>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"{anchor}\" fill=\"{LAST}\" font-weight=\"bold\">deployed last #{d}</text></g>\n",
            f(cx - 12.0),
            f(cy - 12.0),
            f(lx),
            f(cy - 16.0)
        );
    }
    out += "</svg>\n";
    Ok(out)
}

/// A pixel coordinate with two decimals: enough for the eye, short in the file.
fn f(v: f64) -> String {
    format!("{v:.2}")
}

/// A row of legend entries (id, symbol drawn around the origin, label) from (x, y).
fn legend(out: &mut String, x: f64, y: f64, entries: &[(&str, String, &str)]) {
    let mut at = x;
    for (id, symbol, label) in entries {
        *out += &format!(
            "<g id=\"{id}\" transform=\"translate({} {})\">{symbol}<text x=\"14\" y=\"4\">{}</text></g>\n",
            f(at + 6.0),
            f(y),
            escape(label)
        );
        at += 34.0 + 7.0 * label.chars().count() as f64;
    }
}

/// The most decades a log axis labels one by one (f64 spans some 630).
const LOG_TICKS: usize = 20;

/// One axis of a chart: a linear scale over the values, or over their base-10 logarithms.
struct Axis<'a> {
    scale: Scale,
    title: &'a str,
    log: bool,
}

impl Axis<'_> {
    fn at(&self, v: f64) -> f64 {
        self.scale.at(if self.log { v.log10() } else { v })
    }

    /// Tick values and their labels: round values, or the powers of ten on a log axis (every so many
    /// where there are more than LOG_TICKS decades).
    fn ticks(&self) -> Vec<(f64, String)> {
        if self.log {
            let (lo, hi) = (self.scale.lo.ceil() as i32, self.scale.hi.floor() as i32);
            let label =
                |k: i32| if (0..=4).contains(&k) { format!("{}", 10u32.pow(k as u32)) } else { format!("1e{k}") };
            let every = (hi.saturating_sub(lo).max(0) as usize).div_ceil(LOG_TICKS).max(1);
            return (lo..=hi).step_by(every).map(|k| (10f64.powi(k), label(k))).collect();
        }
        let (values, decimals) = ticks(self.scale.lo, self.scale.hi, 6);
        values.into_iter().map(|v| (v, format!("{v:.decimals$}"))).collect()
    }
}

/// The plot frame, grid, tick labels and axis titles; `id` prefixes the titles' ids.
fn axes(out: &mut String, id: &str, x: &Axis, y: &Axis, (left, right, top, bottom): (f64, f64, f64, f64)) {
    *out += "<g class=\"axes\">\n";
    for (v, label) in x.ticks() {
        let px = f(x.at(v));
        *out += &format!(
            "<line x1=\"{px}\" y1=\"{}\" x2=\"{px}\" y2=\"{}\" stroke=\"{GRID}\"/><text class=\"tick x\" x=\"{px}\" y=\"{}\" text-anchor=\"middle\">{label}</text>\n",
            f(top),
            f(bottom),
            f(bottom + 16.0)
        );
    }
    for (v, label) in y.ticks() {
        let py = f(y.at(v));
        *out += &format!(
            "<line x1=\"{}\" y1=\"{py}\" x2=\"{}\" y2=\"{py}\" stroke=\"{GRID}\"/><text class=\"tick y\" x=\"{}\" y=\"{py}\" dy=\"4\" text-anchor=\"end\">{label}</text>\n",
            f(left),
            f(right),
            f(left - 6.0)
        );
    }
    *out += &format!(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#666\"/>\n",
        f(left),
        f(top),
        f(right - left),
        f(bottom - top)
    );
    *out += &format!(
        "<text id=\"{id}x-label\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
        f((left + right) / 2.0),
        f(bottom + 38.0),
        escape(x.title)
    );
    *out += &format!(
        "<text id=\"{id}y-label\" transform=\"translate({} {}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
        f(left - 62.0),
        f((top + bottom) / 2.0),
        escape(y.title)
    );
    *out += "</g>\n";
}

/// Colours of a chart's series, in order.
const PALETTE: [&str; 6] = ["#1d3557", "#e76f51", "#2a9d8f", "#e9c46a", "#8d99ae", "#6a4c93"];

/// One series of a [`Panel`]: points in data coordinates, joined in x order when `line`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub line: bool,
}

/// One plot of a [`chart_svg`]: its series over its own axes (either may be logarithmic).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x_title: String,
    pub y_title: String,
    pub x_log: bool,
    pub y_log: bool,
    pub series: Vec<Series>,
}

/// Panels in a grid of `columns`, each with its own axes and, below them, its legend: series take the
/// palette's colours in their order within the panel. Points that a log axis cannot show (not above 0)
/// and non-finite points are left out.
pub fn chart_svg(id: &str, title: &str, panels: &[Panel], columns: usize) -> String {
    let columns = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(columns);
    let most = panels.iter().map(|p| p.series.len()).max().unwrap_or(0) as f64;
    let (pw, ph) = (480.0, 330.0 + 18.0 * most);
    let (w, h) = (pw * columns as f64, 44.0 + ph * rows as f64);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"{id}\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"12\" fill=\"{INK}\" role=\"img\" aria-labelledby=\"{id}-title\">\n"
    );
    out += &format!("<rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>\n");
    out += &format!(
        "<text id=\"{id}-title\" x=\"20\" y=\"24\" font-size=\"16\" font-weight=\"bold\">{}</text>\n",
        escape(title)
    );
    for (k, panel) in panels.iter().enumerate() {
        let (ox, oy) = (pw * (k % columns) as f64, 44.0 + ph * (k / columns) as f64);
        let (left, right, top, bottom) = (ox + 86.0, ox + pw - 20.0, oy + 28.0, oy + 330.0 - 56.0);
        let shown = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        let points: Vec<(f64, f64)> = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|&(x, y)| shown(x, panel.x_log) && shown(y, panel.y_log))
            .collect();
        let range = |values: &mut dyn Iterator<Item = f64>, log: bool| {
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            match (lo <= hi, log) {
                (false, _) => (0.0, 1.0),
                // Whole decades, at least one, so that the axis has two labelled ticks.
                (true, true) => {
                    let (lo, hi) = (lo.log10().floor(), hi.log10().ceil());
                    (lo, hi.max(lo + 1.0))
                }
                (true, false) => padded(lo, hi, 0.06, (f64::NEG_INFINITY, f64::INFINITY)),
            }
        };
        let (x_lo, x_hi) = range(&mut points.iter().map(|p| p.0), panel.x_log);
        let (y_lo, y_hi) = range(&mut points.iter().map(|p| p.1), panel.y_log);
        let x = Axis {
            scale: Scale { lo: x_lo, hi: x_hi, from: left, to: right },
            title: &panel.x_title,
            log: panel.x_log,
        };
        let y = Axis {
            scale: Scale { lo: y_lo, hi: y_hi, from: bottom, to: top },
            title: &panel.y_title,
            log: panel.y_log,
        };
        out += &format!("<g id=\"{id}-panel-{k}\">\n");
        out += &format!(
            "<text x=\"{}\" y=\"{}\" font-weight=\"bold\">{}</text>\n",
            f(left),
            f(top - 8.0),
            escape(&panel.title)
        );
        axes(&mut out, &format!("{id}-panel-{k}-"), &x, &y, (left, right, top, bottom));
        for (i, s) in panel.series.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            legend(
                &mut out,
                left - 60.0,
                bottom + 62.0 + 18.0 * i as f64,
                &[(&format!("{id}-panel-{k}-legend-{i}"), format!("<circle r=\"5\" fill=\"{c}\"/>"), &s.name)],
            );
            let mut kept: Vec<(f64, f64)> =
                s.points.iter().copied().filter(|&(a, b)| shown(a, panel.x_log) && shown(b, panel.y_log)).collect();
            kept.sort_by(|a, b| a.0.total_cmp(&b.0));
            out += &format!("<g class=\"series\" data-name=\"{}\">", escape(&s.name));
            if s.line && kept.len() > 1 {
                let line: Vec<String> = kept.iter().map(|&(a, b)| format!("{},{}", f(x.at(a)), f(y.at(b)))).collect();
                out += &format!(
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"1.5\"/>",
                    line.join(" ")
                );
            }
            for (a, b) in kept {
                out += &format!(
                    "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{c}\"><title>{}: ({a}, {b})</title></circle>",
                    f(x.at(a)),
                    f(y.at(b)),
                    escape(&s.name)
                );
            }
            out += "</g>\n";
        }
        out += "</g>\n";
    }
    out += "</svg>\n";
    out
}

/// The label of an action's box: the task id, or "from→to" for a move.
fn action_label(step: &Step) -> String {
    match step {
        Step::Move { from, to } => format!("{from}→{to}"),
        Step::Do { task, .. } => task.clone(),
    }
}

/// Retry slots drawn per action at most.
const SLOTS_DRAWN: u32 = 50;

/// The plan as a per-agent timeline, one box per attempt (as long as it takes), moves and tasks in two
/// colours. With `attempts_by_action` (the deployed bounds, one per plan action, 1 for a move) each action
/// also shows its remaining retry slots, lighter, after the attempts `schedule` gives it, and the
/// timeline is laid out anew so the slots fit: the worst case the bounds allow.
/// The plan's timeline, one row per agent, and one for each of the mission's `idle` agents (that
/// the plan gives nothing to do), saying so.
pub fn gantt_svg(
    mission: &crate::mission::Mission,
    plan: &Plan,
    idle: &[&str],
    schedule: &Schedule,
    attempts_by_action: Option<&[u32]>,
) -> Result<String> {
    if schedule.actions.len() != plan.actions.len() {
        return Err(Error::invalid(
            "schedule.json",
            format!("{} actions for a plan of {}", schedule.actions.len(), plan.actions.len()),
        ));
    }
    if let Some(i) = schedule.actions.iter().position(|a| a.attempts.is_empty()) {
        return Err(Error::invalid(format!("schedule.json actions[{i}]"), "no attempts"));
    }
    let made: Vec<usize> = schedule.actions.iter().map(|a| a.attempts.len()).collect();
    let laid_out;
    let shown = match attempts_by_action {
        None => schedule,
        Some(bounds) if bounds.len() != plan.actions.len() => {
            return Err(Error::invalid(
                "attempt bounds",
                format!("{} bounds for a plan of {} actions", bounds.len(), plan.actions.len()),
            ));
        }
        Some(bounds) => {
            // A huge bound would lay out (and draw) one box per slot: draw at most SLOTS_DRAWN.
            let slots: Vec<u32> = bounds.iter().zip(&made).map(|(&b, &m)| b.min(SLOTS_DRAWN).max(m as u32)).collect();
            laid_out = Schedule::new(mission, plan, &slots);
            &laid_out
        }
    };
    let title = timeline_title(plan.actions.len(), shown.makespan, attempts_by_action);
    let ran = vec![Ran::Planned; plan.actions.len()];
    let drawn = Drawn { plan, shown, made: &made, ran: &ran, replans: &[] };
    Ok(draw_timeline(&drawn, idle, &title, attempts_by_action.is_some()))
}

/// The timeline after adaptation: the actions each A3 found started (`executed`, faded, those
/// abandoned outlined), a line at each re-plan, then `plan`, deployed last, from `start` on the
/// mission's clock, with the failures reported on it and the retry slots its `bounds` allow.
pub fn adapted_gantt_svg(
    mission: &crate::mission::Mission,
    executed: &[crate::record::Executed],
    replans: &[f64],
    (plan, start): (&Plan, f64),
    failures: &[u32],
    bounds: &[u32],
    idle: &[&str],
) -> Result<String> {
    if bounds.len() != plan.actions.len() || failures.len() != plan.actions.len() {
        return Err(Error::invalid(
            "attempt bounds",
            format!(
                "{} bounds and {} failures for a plan of {} actions",
                bounds.len(),
                failures.len(),
                plan.actions.len()
            ),
        ));
    }
    let made: Vec<usize> = failures.iter().map(|&f| f as usize + 1).collect();
    let slots: Vec<u32> = bounds.iter().zip(&made).map(|(&b, &m)| b.min(SLOTS_DRAWN).max(m as u32)).collect();
    let own = Schedule::new(mission, plan, &slots);
    let before = executed.iter().map(|e| (e.agent.clone(), e.step.clone(), e.attempts.clone(), e.duration));
    let after = plan.actions.iter().zip(&own.actions).map(|(a, s)| {
        (a.agent.clone(), a.step.clone(), s.attempts.iter().map(|t| start + t).collect::<Vec<_>>(), s.duration)
    });
    let (mut actions, mut scheduled) = (Vec::new(), Vec::new());
    for (index, (agent, step, attempts, duration)) in before.chain(after).enumerate() {
        actions.push(crate::plan::Action { index, agent: agent.clone(), step });
        scheduled.push(crate::plan::schedule::ScheduledAction { index, agent, attempts, duration });
    }
    let makespan = scheduled.iter().map(|a| a.end()).fold(0.0, f64::max);
    let shown = Schedule { schema_version: Default::default(), actions: scheduled, makespan };
    let whole = Plan { planner: plan.planner.clone(), actions };
    let ran: Vec<Ran> = executed
        .iter()
        .map(|e| if e.abandoned { Ran::Abandoned } else { Ran::Executed })
        .chain(std::iter::repeat_n(Ran::Planned, plan.actions.len()))
        .collect();
    let made: Vec<usize> = executed.iter().map(|e| e.attempts.len()).chain(made).collect();
    let title =
        format!("Timeline after adaptation: makespan {} with every retry slot used", crate::template::number(makespan));
    let drawn = Drawn { plan: &whole, shown: &shown, made: &made, ran: &ran, replans };
    Ok(draw_timeline(&drawn, idle, &title, true))
}

/// Whether an action drawn ran before a re-plan.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ran {
    Planned,
    Executed,
    /// Its attempt was under way at the re-plan and given up.
    Abandoned,
}

fn draw_timeline(drawn: &Drawn, idle: &[&str], title: &str, slots: bool) -> String {
    let agents: Vec<&str> = drawn.plan.agents().into_iter().chain(idle.iter().copied()).collect();
    let cut = Cut::new(drawn, &agents);
    let rows = cut.agents.len();
    let layout = Timeline::new(drawn.plan, drawn.shown, rows, cut.left_out.len());
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"timeline\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" \
         font-family=\"sans-serif\" font-size=\"11\" fill=\"{INK}\" role=\"img\" aria-labelledby=\"timeline-title\">\n",
        f(layout.w),
        f(layout.h),
        f(layout.w),
        f(layout.h)
    );
    out += &format!("<rect width=\"{}\" height=\"{}\" fill=\"#fff\"/>\n", f(layout.w), f(layout.h));
    timeline_heading(&mut out, title, slots);
    layout.axis(&mut out, rows);
    for (r, agent) in cut.agents.iter().enumerate() {
        layout.row(&mut out, r, agent, idle.contains(agent), drawn, &cut.boxes);
    }
    for &t in drawn.replans.iter().take(REPLANS_DRAWN) {
        let x = f(layout.t(t));
        out += &format!(
            "<g class=\"replan\" data-time=\"{t}\"><line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"{LAST}\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"/>\
             <text x=\"{x}\" y=\"{}\" text-anchor=\"middle\" fill=\"{LAST}\">re-plan at {}</text></g>\n",
            f(layout.top - 4.0),
            f(layout.top + rows as f64 * layout.row),
            f(layout.top - 8.0),
            crate::template::number(t)
        );
    }
    layout.left_out(&mut out, rows, &cut.left_out);
    out += "</svg>\n";
    out
}

/// The most agents' rows a timeline draws: a record can name any number of agents.
const AGENTS_DRAWN: usize = 100;
/// The most boxes (attempts and retry slots) drawn of one action: a record can claim any number of attempts.
const ATTEMPTS_DRAWN: usize = 200;
/// The most boxes a timeline draws, handed out to the actions in plan order, so that its size does
/// not grow with the records (a box is some 200 bytes).
const BOXES_DRAWN: usize = 10_000;
/// The most re-plan lines a timeline draws.
const REPLANS_DRAWN: usize = 100;

/// What of a timeline is drawn: the agents given a row, the boxes each action gets (none: left out),
/// and a sentence for each thing left out.
struct Cut<'a> {
    agents: Vec<&'a str>,
    boxes: Vec<usize>,
    left_out: Vec<String>,
}

impl<'a> Cut<'a> {
    /// The cut of `drawn` with a row for each of `agents` that fits. An action cut short costs
    /// ATTEMPTS_DRAWN of the boxes, so at most BOXES_DRAWN / ATTEMPTS_DRAWN + 1 sentences name one.
    fn new(drawn: &Drawn, agents: &[&'a str]) -> Cut<'a> {
        let rows = &agents[..agents.len().min(AGENTS_DRAWN)];
        let mut left_out = Vec::new();
        if rows.len() < agents.len() {
            left_out.push(format!(
                "agents {}–{} of {} and their actions not drawn (at most {AGENTS_DRAWN} rows)",
                rows.len() + 1,
                agents.len(),
                agents.len()
            ));
        }
        let (mut budget, mut unboxed) = (BOXES_DRAWN, 0);
        let mut boxes = vec![0; drawn.plan.actions.len()];
        for (i, (action, shown)) in drawn.plan.actions.iter().zip(&drawn.shown.actions).enumerate() {
            if !rows.contains(&action.agent.as_str()) {
                continue;
            }
            let all = shown.attempts.len();
            boxes[i] = all.min(ATTEMPTS_DRAWN).min(budget);
            budget -= boxes[i];
            match boxes[i] {
                0 => unboxed += 1,
                n if n < all => left_out.push(format!(
                    "{} {} (action {i}): attempts {}–{all} of this action not drawn",
                    action.agent,
                    action_label(&action.step),
                    n + 1
                )),
                _ => {}
            }
        }
        if unboxed > 0 {
            left_out.push(format!("{unboxed} actions not drawn: a timeline draws at most {BOXES_DRAWN} boxes"));
        }
        if drawn.replans.len() > REPLANS_DRAWN {
            left_out.push(format!(
                "re-plans {}–{} of {} not drawn",
                REPLANS_DRAWN + 1,
                drawn.replans.len(),
                drawn.replans.len()
            ));
        }
        Cut { agents: rows.to_vec(), boxes, left_out }
    }
}

/// What the timeline draws: the plan, its schedule as shown, the attempts each action made, which
/// of them ran before a re-plan, and the re-plans' times.
struct Drawn<'a> {
    plan: &'a Plan,
    shown: &'a Schedule,
    made: &'a [usize],
    ran: &'a [Ran],
    replans: &'a [f64],
}

/// The timeline's geometry: the width of a time unit, the margins, a row's and a bar's height, the
/// time shown and the axis' ticks.
struct Timeline {
    unit: f64,
    left: f64,
    top: f64,
    row: f64,
    bar: f64,
    ticks: (Vec<f64>, usize),
    w: f64,
    h: f64,
}

/// The height of a line of the words below the axis.
const NOTE_LINE: f64 = 16.0;
/// Up to this span the time axis has a tick per unit, as the paper's figures do.
const UNIT_TICKS: f64 = 40.0;

/// The widest timeline drawn, in pixels: a long mission is drawn to scale within it.
const WIDEST: f64 = 20_000.0;

impl Timeline {
    /// The geometry for `agents` rows and `notes` lines of words below the axis.
    fn new(plan: &Plan, shown: &Schedule, agents: usize, notes: usize) -> Timeline {
        let longest = plan.actions.iter().map(|a| action_label(&a.step).chars().count()).max().unwrap_or(1);
        // One unit fits the longest label where it can; very long ids are squeezed into the box instead.
        let label_width = (longest as f64 * 6.5 + 12.0).clamp(40.0, 80.0);
        let (left, top, row, bar) = (110.0, 64.0, 36.0, 24.0);
        let span = shown.makespan.max(1.0);
        // The shortest action gets a label's width where the page allows it (the paper's one unit each).
        let shortest = shown.actions.iter().map(|a| a.duration).filter(|&d| d > 0.0).fold(f64::INFINITY, f64::min);
        let unit = (label_width / shortest.min(1.0)).min(WIDEST / span);
        let ticks = if span <= UNIT_TICKS {
            ((0..=span.ceil() as u32).map(f64::from).collect(), 0)
        } else {
            ticks(0.0, span, 20)
        };
        let w = left + span * unit + 24.0;
        let h = top + agents as f64 * row + 44.0 + notes as f64 * NOTE_LINE;
        Timeline { unit, left, top, row, bar, ticks, w, h }
    }

    fn t(&self, time: f64) -> f64 {
        self.left + time * self.unit
    }

    /// The time axis: a grid line and label per tick.
    fn axis(&self, out: &mut String, agents: usize) {
        *out += "<g id=\"timeline-axis\">\n";
        let axis_y = self.top + agents as f64 * self.row;
        let (ticks, decimals) = &self.ticks;
        for &time in ticks {
            *out += &format!(
                "<line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"{GRID}\"/><text class=\"tick\" x=\"{x}\" y=\"{}\" text-anchor=\"middle\">{time:.decimals$}</text>\n",
                f(self.top),
                f(axis_y + 4.0),
                f(axis_y + 18.0),
                x = f(self.t(time))
            );
        }
        *out += &format!("<text x=\"{}\" y=\"{}\">time (units)</text>\n</g>\n", f(self.left), f(axis_y + 36.0));
    }

    /// The sentences saying what was left out, a line each below the axis; nothing when all is drawn.
    fn left_out(&self, out: &mut String, agents: usize, lines: &[String]) {
        if lines.is_empty() {
            return;
        }
        let axis_y = self.top + agents as f64 * self.row;
        *out += "<g id=\"timeline-left-out\">\n";
        for (k, line) in lines.iter().enumerate() {
            *out += &format!(
                "<text class=\"left-out\" x=\"{}\" y=\"{}\" fill=\"{LAST}\">{}</text>\n",
                f(self.left),
                f(axis_y + 36.0 + NOTE_LINE * (k + 1) as f64),
                escape(line)
            );
        }
        *out += "</g>\n";
    }

    /// One agent's row: its name, and each of its actions as a box per attempt (made) or retry slot,
    /// as many as `boxes` gives it (none: the action is left out).
    fn row(&self, out: &mut String, r: usize, agent: &str, idle: bool, drawn: &Drawn, boxes: &[usize]) {
        let Drawn { plan, shown, made, ran, .. } = drawn;
        let (row, w) = (self.row, self.w);
        let y0 = self.top + r as f64 * row;
        let stripe = if r.is_multiple_of(2) { "#f6f7f9" } else { "#fff" };
        *out += &format!("<g class=\"agent-row\" data-agent=\"{}\">\n", escape(agent));
        *out += &format!("<rect x=\"0\" y=\"{}\" width=\"{}\" height=\"{row}\" fill=\"{stripe}\"/>\n", f(y0), f(w));
        *out += &format!(
            "<text class=\"agent\" x=\"10\" y=\"{}\" font-weight=\"bold\">{}</text>\n",
            f(y0 + row / 2.0 + 4.0),
            escape(agent)
        );
        if idle {
            *out += &format!(
                "<text class=\"idle\" x=\"{}\" y=\"{}\" fill=\"{MOVE}\">idle: the plan gives this agent nothing to do</text>\n",
                f(self.left + 6.0),
                f(y0 + row / 2.0 + 4.0)
            );
        }
        for (i, action) in plan.actions.iter().enumerate().filter(|(i, a)| boxes[*i] > 0 && a.agent == agent) {
            let (kind, colour) = match action.step {
                Step::Move { .. } => ("move", MOVE),
                Step::Do { .. } => ("task", TASK),
            };
            let label = action_label(&action.step);
            let slots = &shown.actions[i].attempts;
            let width = (shown.actions[i].duration * self.unit).max(3.0);
            let (class, note) = match ran[i] {
                Ran::Planned => ("", format!("attempts {} of {}", made[i], slots.len())),
                Ran::Executed => (" executed\" opacity=\"0.5", "ran before a re-plan".to_string()),
                Ran::Abandoned => (" abandoned\" opacity=\"0.35", "abandoned at a re-plan".to_string()),
            };
            *out += &format!(
                "<g class=\"action {kind}{class}\" data-index=\"{i}\"><title>{}: {} ({note})</title>",
                escape(agent),
                escape(&label),
            );
            for (k, &start) in slots.iter().enumerate().take(boxes[i]) {
                self.attempt(
                    out,
                    (kind, colour),
                    &label,
                    k,
                    made[i],
                    (self.t(start) + 1.0, y0 + (row - self.bar) / 2.0, width),
                );
            }
            *out += "</g>\n";
        }
        *out += "</g>\n";
    }

    /// The box of attempt `k` of an action that made `made`, at `(x0, y)` and `width` wide: solid if
    /// made, dashed if a slot its bound allows; the first carries the action's label, the others their
    /// number.
    fn attempt(
        &self,
        out: &mut String,
        (kind, colour): (&str, &str),
        label: &str,
        k: usize,
        made: usize,
        (x0, y, unit): (f64, f64, f64),
    ) {
        let bar = self.bar;
        let style = if k < made {
            format!("class=\"attempt {kind}\" fill=\"{colour}\"")
        } else {
            format!(
                "class=\"slot {kind}\" fill=\"{colour}\" fill-opacity=\"0.25\" stroke=\"{colour}\" stroke-dasharray=\"3 2\""
            )
        };
        *out += &format!(
            "<rect {style} data-attempt=\"{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{bar}\" rx=\"3\"/>",
            k + 1,
            f(x0),
            f(y),
            f(unit - 2.0)
        );
        let (text, fill) = match k {
            0 => (label.to_string(), "#fff"),
            _ if k < made => (format!("#{}", k + 1), "#fff"),
            _ => (format!("#{}", k + 1), colour),
        };
        let room = unit - 8.0;
        // A box too narrow for any text is its title's alone.
        if room < 6.5 {
            return;
        }
        // Squeeze a label wider than its box (about 6.5 px a character at this size) to fit.
        let fit = if text.chars().count() as f64 * 6.5 > room {
            format!(" textLength=\"{}\" lengthAdjust=\"spacingAndGlyphs\"", f(room))
        } else {
            String::new()
        };
        *out += &format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"{fill}\"{fit}>{}</text>",
            f(x0 + (unit - 2.0) / 2.0),
            f(y + bar / 2.0 + 4.0),
            escape(&text)
        );
    }
}

/// The title of a plan's timeline: the makespan shown, with every retry slot where bounds are drawn.
fn timeline_title(actions: usize, makespan: f64, attempts_by_action: Option<&[u32]>) -> String {
    let makespan = crate::template::number(makespan);
    match attempts_by_action {
        Some(bounds) if bounds.iter().any(|&b| b > SLOTS_DRAWN) => format!(
            "Timeline: {actions} actions, makespan {makespan} with every retry slot used (at most {SLOTS_DRAWN} drawn per action)"
        ),
        Some(_) => format!("Timeline: {actions} actions, makespan {makespan} with every retry slot used"),
        None => format!("Timeline: {actions} actions, makespan {makespan}"),
    }
}

/// The timeline's title and legend (with the retry slots where bounds are drawn).
fn timeline_heading(out: &mut String, title: &str, slots: bool) {
    *out += &format!(
        "<text id=\"timeline-title\" x=\"10\" y=\"22\" font-size=\"14\" font-weight=\"bold\">{}</text>\n",
        escape(title)
    );
    let mut entries = vec![
        ("legend-move", format!("<rect x=\"-6\" y=\"-6\" width=\"12\" height=\"12\" fill=\"{MOVE}\"/>"), "move"),
        (
            "legend-task",
            format!("<rect x=\"-6\" y=\"-6\" width=\"12\" height=\"12\" fill=\"{TASK}\"/>"),
            "task attempt",
        ),
    ];
    if slots {
        entries.push((
            "legend-slot",
            format!("<rect x=\"-6\" y=\"-6\" width=\"12\" height=\"12\" fill=\"{TASK}\" fill-opacity=\"0.25\" stroke=\"{TASK}\" stroke-dasharray=\"3 2\"/>"),
            "retry slot (bound)",
        ));
    }
    legend(out, 10.0, 44.0, &entries);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::ReportedSolution;

    fn report(points: &[(f64, f64)], deployed: Option<usize>) -> ParetoReport {
        ParetoReport {
            schema_version: Default::default(),
            spec: "m".into(),
            mission_probability_of_success: 1.0,
            checker: crate::checker::CheckerKind::Native,
            composition: crate::checker::Composition::PerAgent,
            search: crate::search::SearchKind::Exact,
            deployed,
            solutions: points
                .iter()
                .map(|&(p, e)| ReportedSolution {
                    probability_of_success: p,
                    expected_cost: e,
                    feasible: p >= 1.0,
                    merged: None,
                    makespan: None,
                    max_attempts: Default::default(),
                })
                .collect(),
        }
    }

    #[test]
    fn points_carry_the_numbers_of_pareto_json_and_idle_agents_get_a_row() {
        let svg = pareto_svg(&report(&[(1.0, 2.0), (0.9, 1.0)], Some(1)), &[7, 1203], None).unwrap();
        assert!(
            svg.contains("deployed #1203") && svg.contains("<title>#7: ") && svg.contains("<title>#1203: "),
            "{svg}"
        );
        let plan = orchestrate_core::testing::example3();
        let vineyard = orchestrate_core::testing::spec("vineyard");
        let schedule = Schedule::nominal(&vineyard, &plan);
        let svg = gantt_svg(&vineyard, &plan, &["r2"], &schedule, None).unwrap();
        assert_eq!(svg.matches("class=\"agent-row\"").count(), plan.agents().len() + 1);
        assert!(svg.contains("data-agent=\"r2\"") && svg.contains("idle: the plan gives this agent nothing to do"));
    }

    #[test]
    fn degenerate_fronts_still_draw_on_finite_coordinates() {
        let unbounded = regex::Regex::new(r"\bNaN\b|\binf\b").unwrap();
        for (points, deployed) in [(vec![], None), (vec![(1.0, 5.0)], Some(0)), (vec![(1.0, 0.0), (1.0, 0.0)], Some(1))]
        {
            let svg = pareto_svg(&report(&points, deployed), &(0..points.len()).collect::<Vec<_>>(), None).unwrap();
            assert!(!unbounded.is_match(&svg), "{svg}");
            assert_eq!(svg.matches("class=\"point ").count(), points.len());
        }
    }

    #[test]
    fn a_log_axis_has_a_tick_per_decade_and_leaves_out_what_it_cannot_show() {
        let series =
            |name: &str, points: &[(f64, f64)]| Series { name: name.into(), points: points.to_vec(), line: true };
        let panel = Panel {
            title: "states".into(),
            x_title: "tasks".into(),
            y_title: "states".into(),
            x_log: false,
            y_log: true,
            series: vec![
                series("paper", &[(10.0, 1.89e7), (13.0, 6.844e9)]),
                series("ours", &[(10.0, 0.0), (11.0, 3.2e6), (12.0, f64::NAN), (13.0, 2.0e9)]),
            ],
        };
        let svg = chart_svg("rq3", "growth", &[panel.clone(), panel], 2);
        let ticks: Vec<&str> = svg
            .split("class=\"tick y\"")
            .skip(1)
            .map(|t| t.split('>').nth(1).unwrap().trim_end_matches("</text"))
            .collect();
        assert_eq!(ticks[..5], ["1e6", "1e7", "1e8", "1e9", "1e10"]);
        assert_eq!(svg.matches("<circle cx=").count(), 2 * (2 + 2), "0 and NaN are left out");
        assert_eq!(svg.matches("<polyline").count(), 4);
        assert!(svg.contains("id=\"rq3-panel-1-legend-1\"") && !svg.contains("legend-2"));
        assert!(!regex::Regex::new(r"\bNaN\b|\binf\b").unwrap().is_match(&svg));
    }

    #[test]
    fn an_axis_has_a_bounded_number_of_round_ticks_whatever_its_span() {
        for (lo, hi) in [(0.0, 1e9), (0.0, 1e-12), (3.0, 3.0 + 1e-9)] {
            let (values, decimals) = ticks(lo, hi, 20);
            assert!((5..=21).contains(&values.len()), "{lo}..{hi}: {values:?}");
            assert!(values.iter().all(|v| (lo..=hi).contains(v)), "{lo}..{hi}: {values:?}");
            assert!(decimals <= MOST_DECIMALS);
        }
        // Far from 0, too small for a float to step through, or too wide to hold: few ticks or none.
        for (lo, hi) in [(1e300, 1e300 * (1.0 + 1e-15)), (0.0, 5e-324), (-f64::MAX, f64::MAX), (1.0, 1.0)] {
            let (values, decimals) = ticks(lo, hi, 20);
            assert!(values.len() <= 21 && values.iter().all(|v| v.is_finite()), "{lo}..{hi}: {values:?}");
            assert!(decimals <= MOST_DECIMALS);
        }
        // A log axis over every decade a float has labels some of them.
        let panel = Panel {
            title: "wide".into(),
            x_title: "x".into(),
            y_title: "y".into(),
            x_log: false,
            y_log: true,
            series: vec![Series { name: "s".into(), points: vec![(0.0, 1e-300), (1.0, 1e300)], line: false }],
        };
        let svg = chart_svg("wide", "wide", &[panel], 1);
        assert!((2..=LOG_TICKS + 1).contains(&svg.matches("class=\"tick y\"").count()), "{svg}");
    }

    #[test]
    fn a_timeline_draws_a_bounded_part_of_huge_records_and_names_the_rest() {
        use crate::plan::Action;
        use crate::plan::schedule::ScheduledAction;
        // 60 actions of 300 attempts for one agent, then one action for each of 150 more.
        let agents = (0..60).map(|_| ("a".to_string(), 300)).chain((0..150).map(|k| (format!("b{k}"), 1)));
        let (mut actions, mut scheduled) = (Vec::new(), Vec::new());
        for (index, (agent, n)) in agents.enumerate() {
            let step = Step::Do { task: format!("t{index}"), location: "l".into() };
            actions.push(Action { index, agent: agent.clone(), step });
            let attempts = (0..n).map(f64::from).collect();
            scheduled.push(ScheduledAction { index, agent, attempts, duration: 1.0 });
        }
        let shown = Schedule { schema_version: Default::default(), actions: scheduled, makespan: 300.0 };
        let plan = Plan { planner: "p".into(), actions };
        let (made, ran) = (vec![300; 210], vec![Ran::Planned; 210]);
        let replans: Vec<f64> = (0..150).map(f64::from).collect();
        let drawn = Drawn { plan: &plan, shown: &shown, made: &made, ran: &ran, replans: &replans };
        let svg = draw_timeline(&drawn, &[], "t", false);
        assert_eq!(svg.matches("class=\"agent-row\"").count(), AGENTS_DRAWN);
        assert_eq!(svg.matches("data-attempt=").count(), BOXES_DRAWN);
        assert_eq!(svg.matches("class=\"replan\"").count(), REPLANS_DRAWN);
        for words in [
            "agents 101–151 of 151 and their actions not drawn",
            "a t0 (action 0): attempts 201–300 of this action not drawn",
            "a t49 (action 49): attempts 201–300 of this action not drawn",
            "109 actions not drawn: a timeline draws at most 10000 boxes",
            "re-plans 101–150 of 150 not drawn",
        ] {
            assert!(svg.contains(words), "{words}");
        }
    }

    #[test]
    fn bad_input_is_named() {
        let e = pareto_svg(&report(&[(0.5, f64::NAN)], None), &[0], None).unwrap_err().to_string();
        assert_eq!(e, "pareto.json solutions[0]: non-finite objective value");
        let e = pareto_svg(&report(&[(0.5, 1.0)], Some(3)), &[0], None).unwrap_err().to_string();
        assert_eq!(e, "pareto.json deployed: index 3 of 1 solutions");
        let plan = orchestrate_core::testing::example3();
        let vineyard = orchestrate_core::testing::spec("vineyard");
        let schedule = Schedule::nominal(&vineyard, &plan);
        let e = gantt_svg(&vineyard, &plan, &[], &schedule, Some(&[1, 2])).unwrap_err().to_string();
        assert_eq!(e, "attempt bounds: 2 bounds for a plan of 18 actions");
    }
}
