//! The editor in Debian's headless Chromium, driven through WebDriver (chromium-driver): a user's
//! session from opening the vineyard to saving it, and the saved spec run from the CLI. Without
//! chromium and chromedriver the test fails, unless ORCHESTRATE_SKIP_BROWSER=1 lets it skip (saying so).
//! With ORCHESTRATE_SCREENSHOTS=1 it writes the README's screenshots to docs/.

use super::editor::{json, send, served};
use crate::common::*;
use base64::Engine as _;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// WebDriver's key for an element reference.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

/// A chromedriver and one headless browser session of it, ended on drop.
struct Browser {
    driver: Child,
    port: u16,
    session: String,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.send("DELETE", &format!("/session/{}", self.session), "");
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind(("127.0.0.1", 0)).unwrap().local_addr().unwrap().port()
}

impl Browser {
    fn start(chromium: &Path, driver: &Path, downloads: &Path) -> Browser {
        let port = free_port();
        let child = Command::new(driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let mut browser = Browser { driver: child, port, session: String::new() };
        let started = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(started.elapsed() < Duration::from_secs(20), "chromedriver did not listen");
            std::thread::sleep(Duration::from_millis(100));
        }
        let capabilities = json!({"capabilities": {"alwaysMatch": {"goog:chromeOptions": {
            "binary": chromium,
            "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                     "--disable-background-networking", "--no-first-run"],
            "prefs": {"download.default_directory": downloads, "download.prompt_for_download": false}
        }}}});
        let reply = browser.call("POST", "/session", Some(capabilities));
        browser.session = reply["sessionId"].as_str().unwrap_or_else(|| panic!("no session: {reply}")).to_string();
        browser
    }

    fn send(&self, method: &str, path: &str, body: &str) -> (u16, String) {
        let host = format!("127.0.0.1:{}", self.port);
        send(self.port, method, path, &[("Host", &host), ("Content-Type", "application/json")], body)
    }

    /// A WebDriver command; its `value`.
    fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let body = body.map(|b| b.to_string()).unwrap_or_default();
        let (status, reply) = self.send(method, path, &body);
        let reply = json(&reply);
        assert_eq!(status, 200, "{method} {path}: {reply}");
        reply["value"].clone()
    }

    fn command(&self, method: &str, what: &str, body: Option<Value>) -> Value {
        self.call(method, &format!("/session/{}{what}", self.session), body)
    }

    /// The element the CSS selector finds, waited for (the page renders after its fetches).
    fn find(&self, css: &str) -> String {
        self.until(&format!("an element {css}"), || {
            let body = json!({"using": "css selector", "value": css}).to_string();
            let (status, reply) = self.send("POST", &format!("/session/{}/element", self.session), &body);
            (status == 200).then(|| json(&reply)["value"][ELEMENT].as_str().unwrap().to_string())
        })
    }

    fn click(&self, css: &str) {
        let e = self.find(css);
        self.command("POST", &format!("/element/{e}/click"), Some(json!({})));
    }

    fn type_into(&self, css: &str, text: &str) {
        let e = self.find(css);
        self.command("POST", &format!("/element/{e}/clear"), Some(json!({})));
        self.command("POST", &format!("/element/{e}/value"), Some(json!({"text": text})));
    }

    fn script(&self, script: &str) -> Value {
        self.command("POST", "/execute/sync", Some(json!({"script": script, "args": []})))
    }

    fn text(&self, css: &str) -> String {
        self.script(&format!("return document.querySelector({css:?})?.textContent ?? null"))
            .as_str()
            .unwrap_or("")
            .into()
    }

    /// Waits up to two minutes for `ready` to give a value.
    fn until<T>(&self, what: &str, mut ready: impl FnMut() -> Option<T>) -> T {
        eprintln!("editor in chromium: waiting for {what}");
        let started = Instant::now();
        loop {
            if let Some(v) = ready() {
                return v;
            }
            assert!(started.elapsed() < Duration::from_secs(120), "waited two minutes for {what}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn screenshot(&self, to: &Path) {
        let png = self.command("GET", "/screenshot", None);
        let bytes = base64::engine::general_purpose::STANDARD.decode(png.as_str().unwrap()).unwrap();
        std::fs::write(to, bytes).unwrap();
    }
}

/// Every number of a JSON value as a float.
fn as_floats(value: Value) -> Value {
    match value {
        Value::Number(n) => json!(n.as_f64()),
        Value::Array(items) => Value::Array(items.into_iter().map(as_floats).collect()),
        Value::Object(map) => Value::Object(map.into_iter().map(|(k, v)| (k, as_floats(v))).collect()),
        other => other,
    }
}

fn browser_programs() -> Option<(PathBuf, PathBuf)> {
    match (on_path(&["chromium", "chromium-browser"]), on_path(&["chromedriver"])) {
        (Some(c), Some(d)) => Some((c, d)),
        _ if std::env::var("ORCHESTRATE_SKIP_BROWSER").is_ok_and(|v| v == "1") => None,
        _ => panic!(
            "chromium and chromedriver must be on PATH to test the editor in a browser: install them \
             (apt-get install chromium chromium-driver), or set ORCHESTRATE_SKIP_BROWSER=1 to skip this test"
        ),
    }
}

#[test]
fn in_chromium_a_user_edits_the_vineyard_sees_the_error_at_its_field_runs_picks_a_plan_and_saves() {
    let Some((chromium, driver)) = browser_programs() else {
        eprintln!(
            "SKIPPED: chromium or chromedriver is missing and ORCHESTRATE_SKIP_BROWSER=1: the editor was not opened"
        );
        return;
    };
    let s = served();
    let downloads = tempfile::tempdir().unwrap();
    let browser = Browser::start(&chromium, &driver, downloads.path());
    browser.command("POST", "/url", Some(json!({"url": format!("http://127.0.0.1:{}/?token={}", s.port, s.token)})));
    browser.find("#map .location[data-id=\"l9\"]");
    let shots = std::env::var("ORCHESTRATE_SCREENSHOTS").is_ok_and(|v| v == "1");
    if shots {
        browser.screenshot(&root().join("docs/editor.png"));
    }

    // t1l4 (the first instance of the first type) moves from l4 to l5: the map lists it there.
    browser.click("select[data-place=\"tasks[0].instances[0].location\"] option[value=\"l5\"]");
    browser.until("t1l4 at l5 on the map", || {
        let at = browser.text("#map .location[data-id=\"l5\"]");
        at.contains("t1l4").then_some(())
    });

    // A double click on the ground adds l10 there; Shift-dragging from it to l9 draws a path of the
    // straight distance; Undo takes back one, then the other (each a pause of the editing).
    let steps = || browser.script("return history.length").as_u64().unwrap();
    // The spec as loaded, then with t1l4 moved.
    let h0 = browser.until("the move remembered", || Some(steps()).filter(|&h| h == 2));
    browser.script(
        "const m = document.getElementById('map'); const b = m.getBoundingClientRect(); \
         m.dispatchEvent(new MouseEvent('dblclick', {clientX: b.left + 620, clientY: b.top + 40, bubbles: true}));",
    );
    browser.find("#map .location[data-id=\"l10\"]");
    browser.until("the new location remembered", || (steps() == h0 + 1).then_some(()));
    browser.script(
        "const c = (id) => document.querySelector(`#map .location[data-id=\"${id}\"] circle`).getBoundingClientRect(); \
         const [a, b] = [c('l10'), c('l9')]; \
         const at = (r) => ({clientX: r.x + r.width / 2, clientY: r.y + r.height / 2, pointerId: 7, bubbles: true}); \
         document.querySelector('#map .location[data-id=\"l10\"]').dispatchEvent(new PointerEvent('pointerdown', {...at(a), shiftKey: true})); \
         document.getElementById('map').dispatchEvent(new PointerEvent('pointerup', at(b)));",
    );
    browser.until("the new path remembered", || (steps() == h0 + 2).then_some(()));
    let path =
        browser.script("return spec.paths.find(p => p.start_location === 'l10' && p.end_location === 'l9') ?? null");
    let l10 = browser.script("return spec.locations.find(l => l.id === 'l10').coordinates");
    let expected_distance =
        ((l10["x"].as_f64().unwrap() - 3.0).hypot(l10["y"].as_f64().unwrap() - 3.0) * 100.0).round() / 100.0;
    assert_eq!(path["distance"].as_f64(), Some(expected_distance), "{path} from {l10}");
    browser.click("#undo");
    browser.until("the path undone", || (browser.script("return spec.paths.length") == json!(12)).then_some(()));
    assert_eq!(browser.script("return spec.locations.length"), json!(10));
    browser.click("#undo");
    browser.until("the location undone", || (browser.script("return spec.locations.length") == json!(9)).then_some(()));

    // A probability of 1.3: the field is marked, with S0's message, the one the CLI prints.
    let mut expected: Value = json(&std::fs::read_to_string(spec("vineyard")).unwrap());
    expected["tasks"][0]["instances"][0]["location"] = json!("l5");
    let original = expected["agents"][1]["tasks"][0]["probability_of_success"].clone();
    let field = "input[data-place=\"agents[1].tasks[0].probability_of_success\"]";
    browser.type_into(field, "1.3");
    let shown = browser.until("the field's error", || {
        let t = browser.text(".field-error");
        (!t.is_empty()).then_some(t)
    });
    let mut bad = expected.clone();
    bad["agents"][1]["tasks"][0]["probability_of_success"] = json!(1.3);
    let file = s.dir().join("bad.json");
    std::fs::write(&file, serde_json::to_string_pretty(&bad).unwrap()).unwrap();
    let o = orchestrate(&["run", "--spec", file.to_str().unwrap(), "--out", s.dir().join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let cli = stderr(&o);
    assert!(cli.contains(&format!("agents[1].tasks[0].probability_of_success: {shown}")), "{shown} vs {cli}");
    assert!(
        browser.script(&format!("return document.querySelector({field:?}).classList.contains('invalid')"))
            == json!(true)
    );
    assert!(cli.contains(&browser.text("#problem")));
    if shots {
        browser.screenshot(&root().join("docs/editor-error.png"));
    }
    // Fixed: the error goes.
    browser.type_into(field, &original.to_string());
    browser.until("no error", || browser.text(".field-error").is_empty().then_some(()));

    // Run: the front, the routes on the map, the summary.
    browser.click("#run");
    let status = browser.until("the run's end", || {
        let t = browser.text("#status");
        (t.starts_with("done") || t.starts_with("run failed")).then_some(t)
    });
    assert_eq!(status, "done: out/vineyard", "{}", browser.text("#problem"));
    browser.find("#front svg#pareto-plot");
    let routes = browser.script("return document.querySelectorAll('#map polyline.route').length");
    assert!(routes.as_u64().unwrap() >= 1, "{routes}");
    // A plan of the front (the last drawn, on top of any it overlaps): its bounds and timeline, and
    // its behaviour tree downloaded.
    let point = "#front circle.point:last-of-type";
    let n = browser.script(&format!("return document.querySelector({point:?}).dataset.index"));
    let n: usize = n.as_str().unwrap().parse().unwrap();
    browser.click(point);
    browser.find("#solution .timeline svg#timeline");
    assert!(browser.text("#solution h3").starts_with(&format!("Plan #{n}: P[success]")));
    browser.click("#behaviortree");
    let file = downloads.path().join(format!("behaviortree-{n}.xml"));
    let tree =
        browser.until("the download", || std::fs::read_to_string(&file).ok().filter(|t| t.ends_with("</root>\n")));
    let (_, exported) = s.api("GET", &format!("/api/behaviortree?n={n}"), "");
    assert_eq!(tree, exported);
    assert!(tree.contains("<root BTCPP_format=\"4\""), "{tree}");
    if shots {
        browser.screenshot(&root().join("docs/editor-run.png"));
    }

    // Saved, the spec is the page's, and the CLI runs it to the same front.
    browser.click("#save");
    browser.until("saved", || (browser.text("#status") == "saved vineyard.json").then_some(()));
    // The same values (the page writes 1.0 as 1, as JSON does).
    let saved = json(&std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap());
    assert_eq!(as_floats(saved), as_floats(expected));
    let o = orchestrate(&[
        "run",
        "--spec",
        s.dir().join("vineyard.json").to_str().unwrap(),
        "--out",
        s.dir().join("cli").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let front =
        |dir: &str| json(&std::fs::read_to_string(s.dir().join(dir).join("pareto.json")).unwrap())["solutions"].clone();
    assert_eq!(front("cli"), front("out/vineyard"));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(table.starts_with(&browser.text("#summary")), "{table}");
}
