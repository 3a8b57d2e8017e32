//! `orchestrate edit` as a client meets it over HTTP: the page and its checks by S0 with the CLI's
//! messages, saving by the rules of orchestrate's outputs, and what it refuses (no token, a foreign
//! Host or Origin, a path outside the spec's folder, a body past its bound), bound to loopback only.

use crate::common::*;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Stdio};

/// An editor on a copy of the vineyard in a folder of its own: the process, its port and token.
pub struct Served {
    child: Child,
    pub port: u16,
    pub token: String,
    dir: tempfile::TempDir,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn served() -> Served {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(spec("vineyard"), dir.path().join("vineyard.json")).unwrap();
    let mut child = bin()
        .args(["edit", dir.path().join("vineyard.json").to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let url = line.trim().strip_prefix("http://127.0.0.1:").unwrap_or_else(|| panic!("the URL: {line}"));
    let (port, token) = url.split_once("/?token=").unwrap();
    Served { child, port: port.parse().unwrap(), token: token.to_string(), dir }
}

/// One HTTP/1.1 request with these headers (Host and the token are the caller's): status and body.
pub fn send(port: u16, method: &str, path: &str, headers: &[(&str, &str)], body: &str) -> (u16, String) {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let mut request = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\nContent-Length: {}\r\n", body.len());
    for (k, v) in headers {
        request += &format!("{k}: {v}\r\n");
    }
    request += "\r\n";
    stream.write_all(request.as_bytes()).unwrap();
    stream.write_all(body.as_bytes()).unwrap();
    // The reply's head, then its body by its length (a server may keep the connection open), by
    // chunks, or to the end.
    let mut reader = BufReader::new(stream);
    let mut head = Vec::new();
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
            break;
        }
        head.push(line.trim_end().to_string());
    }
    let status = head.first().and_then(|l| l.split(' ').nth(1)).and_then(|s| s.parse().ok()).unwrap_or(0);
    let header = |name: &str| {
        head.iter().find_map(|l| {
            l.split_once(':').filter(|(k, _)| k.eq_ignore_ascii_case(name)).map(|(_, v)| v.trim().to_string())
        })
    };
    let mut body = Vec::new();
    if let Some(n) = header("content-length").and_then(|n| n.parse::<usize>().ok()) {
        body.resize(n, 0);
        reader.read_exact(&mut body).unwrap();
    } else if header("transfer-encoding").is_some_and(|t| t.eq_ignore_ascii_case("chunked")) {
        loop {
            let mut size = String::new();
            reader.read_line(&mut size).unwrap();
            let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
            let mut chunk = vec![0; n + 2];
            reader.read_exact(&mut chunk).unwrap();
            if n == 0 {
                break;
            }
            body.extend_from_slice(&chunk[..n]);
        }
    } else {
        let _ = reader.read_to_end(&mut body);
    }
    (status, String::from_utf8_lossy(&body).to_string())
}

impl Served {
    pub fn dir(&self) -> &std::path::Path {
        self.dir.path()
    }

    fn host(&self) -> String {
        format!("127.0.0.1:{}", self.port)
    }

    /// A request as the page sends it: this server's Host, its token.
    pub fn api(&self, method: &str, path: &str, body: &str) -> (u16, String) {
        let host = self.host();
        let headers =
            [("Host", host.as_str()), ("x-orchestrate-token", &self.token), ("Content-Type", "application/json")];
        send(self.port, method, path, &headers, body)
    }
}

pub fn json(body: &str) -> serde_json::Value {
    serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body}"))
}

#[test]
fn the_page_and_the_spec_are_served_with_the_token_and_checked_by_s0_as_the_cli_does() {
    let s = served();
    let (status, page) = send(s.port, "GET", &format!("/?token={}", s.token), &[("Host", &s.host())], "");
    assert_eq!(status, 200);
    assert!(
        page.contains("Mission editor") && page.contains(&format!("<script src=\"editor.js?token={}\"", s.token)),
        "{page}"
    );
    let (status, script) = send(s.port, "GET", &format!("/editor.js?token={}", s.token), &[("Host", &s.host())], "");
    assert!(status == 200 && script.contains("/api/check"));
    let (status, body) = s.api("GET", "/api/spec", "");
    assert_eq!(status, 200);
    let served = json(&body);
    assert_eq!(served["file"], "vineyard.json");
    assert_eq!(served["text"].as_str().unwrap(), std::fs::read_to_string(spec("vineyard")).unwrap());

    // A bad probability: S0's place and the very message the CLI prints for the same file.
    let mut bad: serde_json::Value = json(&std::fs::read_to_string(spec("vineyard")).unwrap());
    bad["agents"][1]["tasks"][0]["probability_of_success"] = serde_json::json!(1.3);
    let text = serde_json::to_string_pretty(&bad).unwrap();
    let (status, body) = s.api("POST", "/api/check", &text);
    assert_eq!(status, 200);
    let error = &json(&body)["error"];
    assert_eq!(error["place"], "agents[1].tasks[0].probability_of_success");
    assert_eq!(error["exit_code"], 2);
    let file = s.dir.path().join("bad.json");
    std::fs::write(&file, &text).unwrap();
    let o = orchestrate(&["run", "--spec", file.to_str().unwrap(), "--out", s.dir.path().join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(error["message"].as_str().unwrap()), "{} vs {error}", stderr(&o));
    // The vineyard itself: no error.
    let (_, body) = s.api("POST", "/api/check", served["text"].as_str().unwrap());
    assert!(json(&body)["error"].is_null(), "{body}");
}

#[test]
fn saving_writes_a_spec_atomically_in_its_folder_and_refuses_paths_and_other_files() {
    let s = served();
    let mut spec_json: serde_json::Value = json(&std::fs::read_to_string(spec("vineyard")).unwrap());
    spec_json["tasks"][0]["instances"][0]["location"] = serde_json::json!("l5");
    let text = serde_json::to_string_pretty(&spec_json).unwrap();
    let save = |file: Option<&str>, replace: bool| {
        let body = serde_json::json!({ "file": file, "text": text, "replace": replace });
        s.api("POST", "/api/save", &body.to_string())
    };
    assert_eq!(save(None, false).0, 200);
    let saved = std::fs::read_to_string(s.dir.path().join("vineyard.json")).unwrap();
    assert_eq!(saved, text);
    assert!(saved.contains("\"_comment\""), "the comment is kept");
    assert_eq!(save(Some("copy.json"), false).0, 200);
    assert_eq!(std::fs::read_to_string(s.dir.path().join("copy.json")).unwrap(), text);
    // Outside the folder, hidden, or not a spec's name: refused, nothing written.
    for name in ["../escape.json", "sub/x.json", "/tmp/x.json", ".hidden.json", "notes.txt", "..json"] {
        let (status, body) = save(Some(name), false);
        assert_eq!(status, 400, "{name}: {body}");
        assert!(json(&body)["message"].as_str().unwrap().contains("is not a spec file name"), "{body}");
    }
    assert!(!s.dir.path().parent().unwrap().join("escape.json").exists());
    // Over a file that is not a spec: only when asked.
    std::fs::write(s.dir.path().join("mine.json"), "{\"not\": \"a spec\"}").unwrap();
    assert_eq!(save(Some("mine.json"), false).0, 409);
    assert_eq!(std::fs::read_to_string(s.dir.path().join("mine.json")).unwrap(), "{\"not\": \"a spec\"}");
    assert_eq!(save(Some("mine.json"), true).0, 200);
    // Through a link: the link is replaced, its target untouched.
    let victim = s.dir.path().join("victim.txt");
    std::fs::write(&victim, "mine").unwrap();
    std::os::unix::fs::symlink(&victim, s.dir.path().join("linked.json")).unwrap();
    save(Some("linked.json"), true);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
    // A spec S0 refuses is not saved.
    let (status, _) = s.api("POST", "/api/save", &serde_json::json!({ "text": "{}" }).to_string());
    assert_eq!(status, 422);
    assert_eq!(std::fs::read_to_string(s.dir.path().join("vineyard.json")).unwrap(), text);
    // And what was saved runs from the CLI.
    let o = orchestrate(&[
        "run",
        "--spec",
        s.dir.path().join("copy.json").to_str().unwrap(),
        "--out",
        s.dir.path().join("o").to_str().unwrap(),
        "--checker",
        "native",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn requests_without_the_token_from_another_host_or_origin_or_past_the_bound_are_refused() {
    let s = served();
    let host = s.host();
    let good = [("Host", host.as_str()), ("x-orchestrate-token", s.token.as_str())];
    assert_eq!(send(s.port, "GET", "/api/spec", &good, "").0, 200);
    let refused = |headers: &[(&str, &str)], path: &str| send(s.port, "GET", path, headers, "");
    assert_eq!(refused(&[("Host", &host)], "/api/spec").0, 403, "no token");
    assert_eq!(refused(&[("Host", &host), ("x-orchestrate-token", "0")], "/api/spec").0, 403, "a wrong token");
    assert_eq!(refused(&[("Host", &host)], "/?token=00000000000000000000000000000000").0, 403);
    let rebinding = format!("evil.example:{}", s.port);
    assert_eq!(refused(&[("Host", &rebinding), good[1]], "/api/spec").0, 403, "DNS rebinding");
    assert_eq!(refused(&[good[1]], "/api/spec").0, 403, "no Host");
    assert_eq!(refused(&[good[0], good[1], ("Origin", "http://evil.example")], "/api/spec").0, 403);
    assert_eq!(refused(&[good[0], good[1], ("Sec-Fetch-Site", "cross-site")], "/api/spec").0, 403);
    let (status, body) =
        send(s.port, "GET", "/api/spec", &[good[0], good[1], ("Origin", &format!("http://{host}"))], "");
    assert_eq!(status, 200, "{body}");
    // A body past the bound.
    let huge = "x".repeat(5 << 20);
    assert_eq!(send(s.port, "POST", "/api/check", &good, &huge).0, 413);
    // Bound to 127.0.0.1 alone: the kernel's table of listening sockets has the port there only.
    let listening: Vec<String> = std::fs::read_to_string("/proc/net/tcp")
        .unwrap()
        .lines()
        .chain(std::fs::read_to_string("/proc/net/tcp6").unwrap_or_default().lines())
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() > 3 && f[3] == "0A" && f[1].ends_with(&format!(":{:04X}", s.port))).then(|| f[1].to_string())
        })
        .collect();
    assert_eq!(listening, vec![format!("0100007F:{:04X}", s.port)]);
}

#[test]
fn a_name_that_is_no_spec_file_is_refused_before_anything_is_served() {
    let dir = tempfile::tempdir().unwrap();
    let o = orchestrate(&["edit", dir.path().join("notes.txt").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is not a spec file name"), "{}", stderr(&o));
}

#[test]
fn a_run_from_the_page_then_its_events_decide_as_the_cli_decides_them() {
    let s = served();
    let text = std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap();
    let (status, body) = s.api("POST", "/api/run", &serde_json::json!({ "text": text }).to_string());
    assert_eq!(status, 202, "{body}");
    // The progress streamed: a line event per stage, then the end with the state GET /api/run gives.
    let (status, stream) = s.api("GET", "/api/run/events", "");
    assert_eq!(status, 200);
    for stage in ["S0", "S1", "S2", "S3", "S4"] {
        assert!(stream.contains(&format!("event: line\ndata: [{stage}]")), "{stream}");
    }
    let done = stream.split("event: done\ndata: ").nth(1).expect("a done event").lines().next().unwrap();
    let state = json(done);
    assert_eq!(state, json(&s.api("GET", "/api/run", "").1));
    assert!(state["error"].is_null(), "{state}");
    let out = s.dir().join("out/vineyard");
    let pareto = json(&std::fs::read_to_string(out.join("pareto.json")).unwrap());
    assert_eq!(state["result"]["pareto"], pareto);
    // A plan's view: its bounds are pareto.json's.
    let (status, view) = s.api("GET", "/api/solution?n=1", "");
    assert_eq!(status, 200);
    assert_eq!(json(&view)["solution"], pareto["solutions"][1]);
    assert_eq!(s.api("GET", "/api/solution?n=100000", "").0, 400);

    let events = serde_json::json!([
        {"time": 0, "change": "mission_probability", "value": 0.97},
        {"time": 1, "change": "mission_probability", "value": 0.8}
    ]);
    let (status, body) = s.api("POST", "/api/adapt", &serde_json::json!({ "events": events }).to_string());
    assert_eq!(status, 200, "{body}");
    let page = json(&body);
    let file = s.dir().join("events.json");
    std::fs::write(&file, events.to_string()).unwrap();
    let o = orchestrate(&["adapt", "--run", out.to_str().unwrap(), "--events", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cli = json(&std::fs::read_to_string(out.join("adaptation.json")).unwrap());
    let decided = |d: &serde_json::Value| {
        (d["decision"].clone(), d["probability_of_success"].clone(), d["why"]["trigger"].clone())
    };
    let ours: Vec<_> = page["decisions"].as_array().unwrap().iter().map(decided).collect();
    let theirs: Vec<_> = cli["decisions"].as_array().unwrap().iter().map(decided).collect();
    assert_eq!(ours.len(), 2);
    assert_eq!(ours, theirs);
}

/// The pids of the processes whose tree token (ORCHESTRATE_TREE) starts with `prefix`.
fn tree_members(prefix: &str) -> Vec<u32> {
    let needle = format!("ORCHESTRATE_TREE={prefix}");
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let pid: u32 = e.file_name().to_str()?.parse().ok()?;
            let environ = std::fs::read(e.path().join("environ")).ok()?;
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            let zombie = stat.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z'));
            (!zombie && environ.split(|&b| b == 0).any(|v| v.starts_with(needle.as_bytes()))).then_some(pid)
        })
        .collect()
}

#[test]
fn a_cancelled_run_ends_every_process_it_started_and_leaves_no_output() {
    let s = served();
    let text = std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap();
    assert_eq!(s.api("POST", "/api/cancel", "{}").0, 409, "nothing to cancel yet");
    assert_eq!(s.api("POST", "/api/run", &serde_json::json!({ "text": text }).to_string()).0, 202);
    // The run's CLI is in the editor's tree; once it plans, its own tree holds the planner's driver.
    let editor_tree = format!("{}.", s.child.id());
    let started = std::time::Instant::now();
    let cli = loop {
        let state = json(&s.api("GET", "/api/run", "").1);
        let members = tree_members(&editor_tree);
        if state["lines"].as_array().unwrap().iter().any(|l| l.as_str().unwrap().starts_with("[S2]"))
            && !members.is_empty()
        {
            break members[0];
        }
        assert!(state["running"] == true, "the run ended before S2: {state}");
        assert!(started.elapsed() < std::time::Duration::from_secs(60));
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let cli_tree = format!("{cli}.");
    assert_eq!(s.api("POST", "/api/run", &serde_json::json!({ "text": text }).to_string()).0, 409, "one run at a time");
    assert_eq!(s.api("POST", "/api/cancel", "{}").0, 200);
    let state = loop {
        let state = json(&s.api("GET", "/api/run", "").1);
        if state["running"] == false {
            break state;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert_eq!(state["error"], serde_json::json!([143, "the run was cancelled"]), "{state}");
    assert!(tree_members(&editor_tree).is_empty() && tree_members(&cli_tree).is_empty(), "processes left");
    assert!(!s.dir().join("out/vineyard/pareto.json").exists(), "no output of the cancelled run");
    let left: Vec<String> = std::fs::read_dir(s.dir().join("out"))
        .map_or(Vec::new(), |d| d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect());
    assert!(left.iter().all(|n| !n.contains("partial")), "{left:?}");
}
