//! Where the results come from: the commit and tree the binary was built from (stamped by build.rs),
//! the tree at run time where a git checkout surrounds the working folder, the machine, the date, each
//! tool's version and, in a container, the image. Every results file and figure carries its line.

use orchestrate::checker::Checker;
use orchestrate::error::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

/// The packages whose versions the results depend on, as pinned by scripts/requirements.txt.
const PYTHON_PACKAGES: [&str; 4] = ["unified-planning", "up-enhsp", "up-symk", "ortools"];

#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    pub command: String,
    pub quick: bool,
    /// The commit the binary was built from, and its tree then ("clean", "N uncommitted files").
    pub commit: String,
    pub build_tree: String,
    /// The working folder's checkout when the results were made, if it is one: its commit and state.
    pub run_tree: Option<String>,
    pub machine: String,
    pub date: String,
    pub versions: BTreeMap<String, String>,
    /// The container image as the user named it (ORCHESTRATE_IMAGE_DIGEST); in a container without
    /// it, a line saying so.
    pub image: Option<String>,
}

fn output(program: &str, args: &[&str]) -> Option<String> {
    let out = std::process::Command::new(program).args(args).output().ok().filter(|o| o.status.success())?;
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    Some(if text.is_empty() { String::from_utf8_lossy(&out.stderr).trim().to_string() } else { text })
}

/// The working folder's checkout: its commit, and the files that differ from it (untracked ones
/// count), the results folder aside.
fn run_tree(out: &Path) -> Option<String> {
    let top = output("git", &["rev-parse", "--show-toplevel"])?;
    let head = output("git", &["-C", &top, "rev-parse", "HEAD"])?;
    let mut args = vec!["-C", &top, "status", "--porcelain", "--untracked-files=all", "--", "."];
    let results = std::fs::canonicalize(out).ok();
    let relative = results.as_ref().and_then(|r| r.strip_prefix(&top).ok()).map(|r| format!(":!{}", r.display()));
    if let Some(r) = &relative {
        args.push(r);
    }
    // Porcelain lines are "XY path": read untrimmed, as a leading space is part of XY.
    let status = std::process::Command::new("git").args(&args).output().ok().filter(|o| o.status.success())?;
    let changed: Vec<String> =
        String::from_utf8_lossy(&status.stdout).lines().map(|l| l.get(3..).unwrap_or(l).to_string()).collect();
    Some(match changed.len() {
        0 => format!("{head}, clean"),
        n => format!("{head}, {n} files differ: {}", changed.iter().take(5).cloned().collect::<Vec<_>>().join(", ")),
    })
}

fn machine() -> String {
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let cpu = read("/proc/cpuinfo")
        .lines()
        .find_map(|l| l.strip_prefix("model name").map(|v| v.trim_start_matches([' ', '\t', ':']).to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let mem_kib: f64 = read("/proc/meminfo")
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0.0);
    format!(
        "{cpu} ({} cores, {:.0} GiB, Linux {})",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        mem_kib / 1024.0 / 1024.0,
        read("/proc/sys/kernel/osrelease").trim()
    )
}

/// The pinned Python packages' versions, asked of the project's interpreter (bounded by a timeout).
fn python_versions() -> Result<BTreeMap<String, String>> {
    let script = format!(
        "import importlib.metadata as m, json; print(json.dumps({{p: m.version(p) for p in {:?}}}))",
        PYTHON_PACKAGES
    );
    let out = orchestrate::workers::python::run_code(&script, Duration::from_secs(60), "the Python package versions")?;
    serde_json::from_str(&out).map_err(|e| Error::Internal(format!("package versions: {e}")))
}

impl Provenance {
    pub fn now(command: &str, quick: bool, out: &Path) -> Result<Provenance> {
        let mut versions = BTreeMap::from([
            ("orchestrate".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("rustc".to_string(), env!("ORCHESTRATE_BUILD_RUSTC").trim_start_matches("rustc ").to_string()),
        ]);
        versions.extend(orchestrate::workers::storm::StormChecker::new(1, Duration::from_secs(120))?.versions()?);
        versions.extend(python_versions()?);
        if let Some(java) = output("java", &["-version"]).and_then(|v| v.lines().next().map(str::to_string)) {
            versions.insert("java".into(), java.replace('"', ""));
        }
        let container = Path::new("/.dockerenv").exists() || Path::new("/run/.containerenv").exists();
        let named = std::env::var("ORCHESTRATE_IMAGE_DIGEST").ok().filter(|d| !d.is_empty());
        let image = named.or_else(|| container.then(|| "not named: set ORCHESTRATE_IMAGE_DIGEST".to_string()));
        Ok(Provenance {
            command: command.to_string(),
            quick,
            commit: env!("ORCHESTRATE_BUILD_COMMIT").to_string(),
            build_tree: env!("ORCHESTRATE_BUILD_TREE").to_string(),
            run_tree: run_tree(out),
            machine: machine(),
            date: output("date", &["-u", "+%Y-%m-%d %H:%M UTC"]).unwrap_or_default(),
            versions,
            image,
        })
    }

    /// Whether the results come from exactly the commit they name.
    pub fn exact(&self) -> bool {
        self.build_tree == "clean" && self.run_tree.as_ref().is_none_or(|t| *t == format!("{}, clean", self.commit))
    }

    /// The stamp in one line.
    pub fn line(&self) -> String {
        let short = self.commit.get(..12).unwrap_or(&self.commit);
        let tree = match (&self.run_tree, self.exact()) {
            (_, true) => "a clean tree".to_string(),
            (Some(run), false) => {
                format!("a binary built from a {} tree; the checkout at run time: {run}", self.build_tree)
            }
            (None, false) => format!("a {} tree", self.build_tree),
        };
        let versions: Vec<String> = self.versions.iter().map(|(k, v)| format!("{k} {v}")).collect();
        format!(
            "`{}` at commit `{short}` from {tree}, on {}{}, {}; {}",
            self.command,
            self.machine,
            self.image.as_ref().map_or(String::new(), |i| format!(" in a container (image {i})")),
            self.date,
            versions.join(", ")
        )
    }

    /// The header of a results file: the stamp and how long its part took.
    pub fn header(&self, took: f64) -> String {
        let took = if took > 0.0 { format!(" This part took {took:.0} s.") } else { String::new() };
        format!("Produced by {}.{took}\n\n", self.line())
    }

    /// The figure with the stamp below it: the chart nested in an SVG one line taller.
    pub fn into_svg(&self, svg: &str) -> String {
        let number = |name: &str| -> f64 {
            let tag = &svg[..svg.find('>').unwrap_or(0)];
            let value = tag.split(&format!(" {name}=\"")).nth(1).and_then(|v| v.split('"').next());
            value.and_then(|v| v.parse().ok()).unwrap_or(0.0)
        };
        let (w, h) = (number("width"), number("height"));
        let escaped = self.line().replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('`', "");
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{}\" viewBox=\"0 0 {w} {}\">\n\
             <desc>{escaped}</desc>\n{svg}\n<rect y=\"{h}\" width=\"{w}\" height=\"30\" fill=\"#fff\"/>\n\
             <text x=\"8\" y=\"{}\" font-family=\"sans-serif\" font-size=\"8\" fill=\"#555\">{escaped}</text>\n</svg>\n",
            h + 30.0,
            h + 30.0,
            h + 18.0
        )
    }

    pub fn json(&self, parts: &[(&str, f64)], total: f64) -> Result<String> {
        let mut value = serde_json::to_value(self)?;
        value["exact"] = self.exact().into();
        value["seconds"] = serde_json::json!({ "parts": parts.iter().map(|(p, s)| (p.to_string(), *s)).collect::<BTreeMap<_, _>>(), "total": total });
        Ok(serde_json::to_string_pretty(&value)? + "\n")
    }
}
