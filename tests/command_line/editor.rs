//! `orchestrate edit` as a client meets it over HTTP: the page and its checks by S0 with the CLI's
//! messages, saving by the rules of orchestrate's outputs, and what it refuses, as a hostile page,
//! local user or spec file tries it: no token or a wrong one, a foreign Host, Origin or site, a body
//! past its bound or slow to come, a name or file that is no spec file of the folder, a run folder
//! that is not the editor's to write, a flood of connections or streams, a client that never reads;
//! bound to loopback only, each refusal a Problem at its place, and no process left when it ends.

use crate::common::*;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::os::unix::fs::FileTypeExt;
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
    serve(dir)
}

/// An editor of `vineyard.json` in `dir`.
fn serve(dir: tempfile::TempDir) -> Served {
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
    // A server may answer (and close) before the body is all written: its answer is still read.
    let _ = stream.write_all(body.as_bytes());
    reply(stream)
}

/// These bytes, sent as they are: the status and body of the reply.
pub fn send_raw(port: u16, bytes: &[u8]) -> (u16, String) {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let _ = stream.write_all(bytes);
    reply(stream)
}

fn reply(stream: TcpStream) -> (u16, String) {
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
    // Outside the folder, hidden, or not a spec's name (one the file system would not take): refused,
    // nothing written.
    let long = format!("{}.json", "x".repeat(300));
    let paths = ["../escape.json", "sub/x.json", "sub\\x.json", "/tmp/x.json", ".hidden.json", "notes.txt", "..json"];
    let odd = ["", "..", "x.JSON", "x\0.json", "x.json\0.txt", "é.json", " x.json", "x.json/", "%2e%2e.json", &long];
    for name in paths.iter().chain(&odd) {
        let (status, body) = save(Some(name), false);
        assert_eq!(status, 400, "{name}: {body}");
        assert!(json(&body)["message"].as_str().unwrap().contains("is not a spec file name"), "{body}");
    }
    assert!(!s.dir.path().parent().unwrap().join("escape.json").exists());
    assert_eq!(names(s.dir()), ["copy.json", "vineyard.json"]);
    // Over a file that is not a spec: only when asked.
    std::fs::write(s.dir.path().join("mine.json"), "{\"not\": \"a spec\"}").unwrap();
    assert_eq!(save(Some("mine.json"), false).0, 409);
    assert_eq!(std::fs::read_to_string(s.dir.path().join("mine.json")).unwrap(), "{\"not\": \"a spec\"}");
    assert_eq!(save(Some("mine.json"), true).0, 200);
    // Through a link: refused unless asked, then the link is replaced, its target untouched.
    let victim = s.dir.path().join("victim.txt");
    std::fs::write(&victim, "mine").unwrap();
    std::os::unix::fs::symlink(&victim, s.dir.path().join("linked.json")).unwrap();
    assert_eq!(save(Some("linked.json"), false).0, 409);
    assert_eq!(save(Some("linked.json"), true).0, 200);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
    assert!(!s.dir.path().join("linked.json").is_symlink());
    // A link to a FIFO: the link goes, the FIFO is neither written nor replaced.
    let outside = tempfile::tempdir().unwrap();
    let fifo = outside.path().join("fifo");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    std::os::unix::fs::symlink(&fifo, s.dir.path().join("to-fifo.json")).unwrap();
    assert_eq!(save(Some("to-fifo.json"), true).0, 200);
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    // A folder, a FIFO or a socket there is no file to replace, asked or not.
    std::fs::create_dir(s.dir.path().join("folder.json")).unwrap();
    assert!(std::process::Command::new("mkfifo").arg(s.dir.path().join("fifo.json")).status().unwrap().success());
    let _socket = std::os::unix::net::UnixListener::bind(s.dir.path().join("socket.json")).unwrap();
    for (name, what) in [("folder.json", "a folder"), ("fifo.json", "a FIFO"), ("socket.json", "a socket")] {
        for replace in [false, true] {
            let (status, body) = save(Some(name), replace);
            assert_eq!((status, refused_at(&body).as_str()), (409, name), "{body}");
            assert!(body.contains(&format!("is {what}, not a file")), "{body}");
        }
    }
    assert!(std::fs::symlink_metadata(s.dir.path().join("fifo.json")).unwrap().file_type().is_fifo());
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

/// The place a refusal names, and that its message is there.
fn refused_at(body: &str) -> String {
    let problem = json(body);
    assert!(!problem["message"].as_str().unwrap_or("").is_empty(), "no message: {body}");
    problem["place"].as_str().unwrap_or_else(|| panic!("no place: {body}")).to_string()
}

/// What is tried, its headers, its request target, the status, the place refused (none: served).
type Tried<'a> = (&'a str, Vec<(&'a str, String)>, String, u16, Option<&'a str>);

/// What a file or folder is made, and how.
type Planted<'a> = (&'a str, Box<dyn Fn() + 'a>);

#[test]
fn requests_without_the_token_from_another_host_origin_or_site_are_refused_at_the_header_at_fault() {
    let s = served();
    let host = s.host();
    let token = s.token.as_str();
    let port = s.port;
    let good = [("Host", host.as_str()), ("x-orchestrate-token", token)];
    assert_eq!(send(port, "GET", "/api/spec", &good, "").0, 200);
    let tokened = |t: String| vec![("Host", host.clone()), ("x-orchestrate-token", t)];
    let with = |extra: Vec<(&'static str, String)>| [tokened(token.to_string()), extra].concat();
    let no_token = |extra: (&'static str, String)| vec![("Host", host.clone()), extra];
    let rebound = |name: &str| vec![("Host", name.to_string()), ("x-orchestrate-token", token.to_string())];
    let bare = || vec![("Host", host.clone())];
    let plain = || "/api/spec".to_string();
    let cases: Vec<Tried> = vec![
        ("no token", bare(), plain(), 403, Some("token")),
        ("a wrong token", tokened("0".repeat(32)), plain(), 403, Some("token")),
        ("a token cut short", tokened(token[..31].into()), plain(), 403, Some("token")),
        ("the token in capitals", tokened(token.to_uppercase()), plain(), 403, Some("token")),
        ("the token as a cookie", no_token(("Cookie", format!("token={token}"))), plain(), 403, Some("token")),
        ("the token as a bearer", no_token(("Authorization", format!("Bearer {token}"))), plain(), 403, Some("token")),
        ("the token in the path", bare(), format!("/api/spec/token={token}"), 403, Some("token")),
        ("the token percent-encoded", bare(), format!("/api/spec?%74oken={token}"), 403, Some("token")),
        ("a wrong token first", bare(), format!("/api/spec?token=0&token={token}"), 403, Some("token")),
        ("a wrong token in the query", with(vec![]), "/api/spec?token=0".into(), 403, Some("token")),
        ("the token among others", bare(), format!("/api/spec?a=1&token={token}"), 200, None),
        ("no Host", vec![("x-orchestrate-token", token.to_string())], plain(), 403, Some("Host")),
        ("DNS rebinding", rebound(&format!("evil.example:{port}")), plain(), 403, Some("Host")),
        ("LOCALHOST", rebound(&format!("LOCALHOST:{port}")), plain(), 403, Some("Host")),
        ("a trailing dot", rebound(&format!("localhost.:{port}")), plain(), 403, Some("Host")),
        ("no port", rebound("127.0.0.1"), plain(), 403, Some("Host")),
        ("IPv6", rebound(&format!("[::1]:{port}")), plain(), 403, Some("Host")),
        ("127.1", rebound(&format!("127.1:{port}")), plain(), 403, Some("Host")),
        ("localhost", rebound(&format!("localhost:{port}")), plain(), 200, None),
        ("two Hosts", with(vec![("Host", format!("evil.example:{port}"))]), plain(), 400, Some("host")),
        ("another host in the target", with(vec![]), "http://evil.example/api/spec".into(), 403, Some("Host")),
        ("another origin", with(vec![("Origin", "http://evil.example".into())]), plain(), 403, Some("Origin")),
        ("a null origin", with(vec![("Origin", "null".into())]), plain(), 403, Some("Origin")),
        ("https", with(vec![("Origin", format!("https://{host}"))]), plain(), 403, Some("Origin")),
        ("an IPv6 origin", with(vec![("Origin", format!("http://[::1]:{port}"))]), plain(), 403, Some("Origin")),
        ("an origin that is no text", with(vec![("Origin", "http://ÿ.example".into())]), plain(), 403, Some("Origin")),
        ("our origin", with(vec![("Origin", format!("http://{host}"))]), plain(), 200, None),
        (
            "ours, then another",
            with(vec![("Origin", format!("http://{host}")), ("Origin", "http://evil.example".into())]),
            plain(),
            400,
            Some("origin"),
        ),
        ("cross-site", with(vec![("Sec-Fetch-Site", "cross-site".into())]), plain(), 403, Some("Sec-Fetch-Site")),
        ("CROSS-SITE", with(vec![("Sec-Fetch-Site", "CROSS-SITE".into())]), plain(), 403, Some("Sec-Fetch-Site")),
        ("another port", with(vec![("Sec-Fetch-Site", "same-site".into())]), plain(), 403, Some("Sec-Fetch-Site")),
        ("the page", with(vec![("Sec-Fetch-Site", "same-origin".into())]), plain(), 200, None),
        ("the URL opened", with(vec![("Sec-Fetch-Site", "none".into())]), plain(), 200, None),
        ("no such page", with(vec![]), "/api/nothing".into(), 404, Some("/api/nothing")),
        ("no such method", with(vec![]), "/api/save".into(), 405, Some("/api/save")),
    ];
    for (what, headers, target, status, place) in cases {
        let headers: Vec<(&str, &str)> = headers.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let (got, body) = send(port, "GET", &target, &headers, "");
        assert_eq!(got, status, "{what}: {body}");
        if let Some(place) = place {
            assert_eq!(refused_at(&body), place, "{what}");
        }
    }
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
fn bodies_past_the_bound_slow_or_malformed_are_refused_at_the_request_body() {
    let s = served();
    let host = s.host();
    let head = |extra: &str| {
        format!("POST /api/check HTTP/1.1\r\nHost: {host}\r\nx-orchestrate-token: {}\r\n{extra}\r\n", s.token)
    };
    let text = std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap();
    // Past the bound with a Content-Length, chunked without one, or one that says far more than is sent.
    let huge = "x".repeat(5 << 20);
    let mut chunked = head("Transfer-Encoding: chunked\r\n").into_bytes();
    for _ in 0..5 {
        chunked.extend(format!("{:x}\r\n{}\r\n", 1 << 20, &huge[..1 << 20]).bytes());
    }
    chunked.extend(b"0\r\n\r\n");
    let cases: Vec<(&str, (u16, String))> = vec![
        ("5 MiB", s.api("POST", "/api/check", &huge)),
        ("5 MiB chunked", send_raw(s.port, &chunked)),
        ("a Content-Length of 99999999999", send_raw(s.port, head("Content-Length: 99999999999\r\n").as_bytes())),
    ];
    for (what, (status, body)) in cases {
        assert_eq!(status, 413, "{what}: {body}");
        assert_eq!(refused_at(&body), "request body", "{what}");
    }
    // What does not parse, or is not JSON, or not of the shape asked for.
    let typed = |content_type: &str, path: &str, body: &[u8]| {
        let mut request = format!(
            "POST {path} HTTP/1.1\r\nHost: {host}\r\nx-orchestrate-token: {}\r\nConnection: close\r\nContent-Type: \
             {content_type}\r\nContent-Length: {}\r\n\r\n",
            s.token,
            body.len()
        )
        .into_bytes();
        request.extend_from_slice(body);
        send_raw(s.port, &request)
    };
    let save = serde_json::json!({ "text": text }).to_string();
    let cases = [
        ("no JSON", typed("text/plain", "/api/save", save.as_bytes()), 415),
        ("cut short", typed("application/json", "/api/save", b"{\"text\":"), 400),
        ("a number for the text", typed("application/json", "/api/save", b"{\"text\":5}"), 422),
        ("no text to run", typed("application/json", "/api/run", b"{}"), 422),
        ("not UTF-8", typed("text/plain", "/api/check", b"\xff\xfe{}"), 400),
        ("not UTF-8 in JSON", typed("application/json", "/api/save", b"{\"text\":\"\xff\"}"), 400),
    ];
    for (what, (status, body), expected) in cases {
        assert_eq!(status, expected, "{what}: {body}");
        assert_eq!(refused_at(&body), "request body", "{what}");
    }
    assert_eq!(std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap(), text, "nothing saved");
    // A body that never comes whole: refused within the editor's 5 s.
    let started = std::time::Instant::now();
    let (status, body) = send_raw(s.port, format!("{}{{", head("Content-Length: 100\r\n")).as_bytes());
    assert_eq!((status, refused_at(&body).as_str()), (408, "request body"), "{body}");
    assert!(started.elapsed() < std::time::Duration::from_secs(8), "{:?}", started.elapsed());
}

#[test]
fn a_name_that_is_no_spec_file_or_a_spec_that_is_no_file_is_refused_before_anything_is_served() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    // Whatever the name, the run's folder is out/<name> of a plain NAME.json: nothing else is served.
    for name in [at("notes.txt"), at("..json"), at(".hidden.json"), "../x".into(), "/etc".into(), "".into(), ".".into()]
    {
        let o = orchestrate(&["edit", &name]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        // An empty name is clap's to refuse.
        assert!(name.is_empty() || stderr(&o).contains("is not a spec file name"), "{name}: {}", stderr(&o));
    }
    std::os::unix::fs::symlink("/etc/passwd", dir.path().join("link.json")).unwrap();
    std::fs::create_dir(dir.path().join("folder.json")).unwrap();
    assert!(std::process::Command::new("mkfifo").arg(dir.path().join("fifo.json")).status().unwrap().success());
    for (name, what) in
        [("link.json", "is a symbolic link"), ("folder.json", "is a folder"), ("fifo.json", "is a FIFO")]
    {
        let o = orchestrate(&["edit", &at(name)]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(&format!("{name}: {what}")), "{name}: {}", stderr(&o));
    }
    // Too few open files for a run's workers: said before serving.
    std::fs::copy(spec("vineyard"), dir.path().join("vineyard.json")).unwrap();
    let o = std::process::Command::new("sh")
        .args([
            "-c",
            "ulimit -n 16 && exec \"$0\" edit \"$1\"",
            env!("CARGO_BIN_EXE_orchestrate"),
            &at("vineyard.json"),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("ulimit -n"), "{}", stderr(&o));
}

#[test]
fn a_spec_file_replaced_meanwhile_by_a_link_a_fifo_or_a_folder_is_neither_read_nor_written_through() {
    let s = served();
    let spec_file = s.dir().join("vineyard.json");
    let text = std::fs::read_to_string(&spec_file).unwrap();
    let run = serde_json::json!({ "text": text }).to_string();
    let outside = tempfile::tempdir().unwrap();
    std::fs::write(outside.path().join("secret.json"), "{\"secret\": 1}").unwrap();
    let replaced: [Planted; 3] = [
        (
            "is a symbolic link",
            Box::new(|| std::os::unix::fs::symlink(outside.path().join("secret.json"), &spec_file).unwrap()),
        ),
        (
            "is a FIFO",
            Box::new(|| assert!(std::process::Command::new("mkfifo").arg(&spec_file).status().unwrap().success())),
        ),
        ("is a folder", Box::new(|| std::fs::create_dir(&spec_file).unwrap())),
    ];
    for (what, replace) in replaced {
        let _ = std::fs::remove_file(&spec_file).or_else(|_| std::fs::remove_dir(&spec_file));
        replace();
        // Read at once (a FIFO is not opened), and refused at the file.
        let (status, body) = s.api("GET", "/api/spec", "");
        assert_eq!((status, refused_at(&body).as_str()), (422, "vineyard.json"), "{what}: {body}");
        assert!(body.contains(what) && !body.contains("secret"), "{body}");
        for path in ["/api/save", "/api/run"] {
            let (status, body) = s.api("POST", path, &run);
            assert_eq!((status, refused_at(&body).as_str()), (409, "vineyard.json"), "{what} {path}: {body}");
        }
    }
    assert_eq!(std::fs::read_to_string(outside.path().join("secret.json")).unwrap(), "{\"secret\": 1}");
    assert!(!s.dir().join("out").exists(), "no run");
}

#[test]
fn a_run_from_the_page_then_its_events_decide_as_the_cli_decides_them() {
    let s = served();
    let text = std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap();
    // Before any run: nothing to show or adapt.
    for (method, path, body) in [
        ("GET", "/api/solution?n=0", ""),
        ("GET", "/api/behaviortree?n=0", ""),
        ("POST", "/api/adapt", "{\"events\": []}"),
    ] {
        let (status, body) = s.api(method, path, body);
        assert_eq!((status, refused_at(&body).as_str()), (409, "run"), "{path}: {body}");
    }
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
    // What is no solution's index: refused at `n`; past the last solution, at the solution.
    for path in ["/api/solution", "/api/behaviortree"] {
        for n in ["?n=-1", "?n=18446744073709551616", "?n=abc", "?n=", "", "?n=1e3", "?n=0x1", "?n=%31", "?m=1"] {
            let (status, body) = s.api("GET", &format!("{path}{n}"), "");
            assert_eq!((status, refused_at(&body).as_str()), (400, "n"), "{path}{n}: {body}");
        }
        let (status, body) = s.api("GET", &format!("{path}?n=18446744073709551615"), "");
        assert_eq!((status, refused_at(&body).as_str()), (400, "solution"), "{body}");
    }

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

    // An event refused: 422, the decisions before it, and the error at the event's place, as the CLI
    // says it for the same file.
    let adapt =
        |events: &serde_json::Value| s.api("POST", "/api/adapt", &serde_json::json!({ "events": events }).to_string());
    let mut many: Vec<serde_json::Value> =
        (0..1000).map(|t| serde_json::json!({"time": t, "change": "mission_probability", "value": 0.9})).collect();
    assert_eq!(adapt(&serde_json::json!(many)).0, 200, "a thousand events");
    many.truncate(3);
    for (bad, place) in [
        (serde_json::json!({"time": 9, "change": "mission_probability", "value": 1.5}), "events[3].value"),
        (serde_json::json!({"time": 1, "change": "mission_probability", "value": 0.9}), "events[3].time"),
        (serde_json::json!({"time": 9, "change": "agent_lost", "agent": "nobody"}), "events[3].agent"),
        (serde_json::json!({"time": 9, "change": "explode"}), "events[3]"),
        (serde_json::json!(5), "events[3]"),
    ] {
        let events = serde_json::json!([many.clone(), vec![bad]].concat());
        let (status, body) = adapt(&events);
        assert_eq!(status, 422, "{body}");
        let page = json(&body);
        assert_eq!(page["error"]["place"], place, "{body}");
        assert_eq!(page["decisions"].as_array().unwrap().len(), 3, "{body}");
        std::fs::write(&file, events.to_string()).unwrap();
        let o = orchestrate(&["adapt", "--run", out.to_str().unwrap(), "--events", file.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(page["error"]["message"].as_str().unwrap()), "{} vs {body}", stderr(&o));
    }
    let (status, body) = s.api("POST", "/api/adapt", "{\"events\": 5}");
    assert_eq!((status, refused_at(&body).as_str()), (422, "request body"), "{body}");
}

/// The live processes (no zombies) whose /proc entry `keep` picks from their environment and stat.
fn processes(keep: impl Fn(&[u8], &str) -> bool) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let pid: u32 = e.file_name().to_str()?.parse().ok()?;
            let environ = std::fs::read(e.path().join("environ")).ok()?;
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            let (_, rest) = stat.rsplit_once(')')?;
            (!rest.trim_start().starts_with('Z') && keep(&environ, rest)).then_some(pid)
        })
        .collect()
}

/// The pids of the processes whose tree token (ORCHESTRATE_TREE) starts with `prefix`.
fn tree_members(prefix: &str) -> Vec<u32> {
    let needle = format!("ORCHESTRATE_TREE={prefix}");
    processes(|environ, _| environ.split(|&b| b == 0).any(|v| v.starts_with(needle.as_bytes())))
}

/// The children of `parent`: the editor's is the run's CLI.
fn children(parent: u32) -> Vec<u32> {
    processes(|_, stat| stat.split_whitespace().nth(1) == Some(&parent.to_string()))
}

impl Served {
    /// Starts a run of the spec and waits for it to plan (S2, its planner's driver started): the run's
    /// CLI, whose own tree then holds the driver.
    fn planning(&self) -> u32 {
        let text = std::fs::read_to_string(self.dir().join("vineyard.json")).unwrap();
        assert_eq!(self.api("POST", "/api/run", &serde_json::json!({ "text": text }).to_string()).0, 202);
        let started = std::time::Instant::now();
        loop {
            let state = json(&self.api("GET", "/api/run", "").1);
            let planning = state["lines"].as_array().unwrap().iter().any(|l| l.as_str().unwrap().starts_with("[S2]"));
            if let Some(&cli) = children(self.child.id()).first()
                && planning
                && !tree_members(&format!("{cli}.")).is_empty()
            {
                return cli;
            }
            assert!(state["running"] == true, "the run ended before S2: {state}");
            assert!(started.elapsed() < std::time::Duration::from_secs(60));
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}

/// Whether the run's CLI and its tree are gone within a few seconds, with no output of it left.
fn ended_without_output(cli: u32, dir: &std::path::Path) {
    let started = std::time::Instant::now();
    while !(processes(|_, _| true).iter().all(|&p| p != cli) && tree_members(&format!("{cli}.")).is_empty()) {
        assert!(started.elapsed() < std::time::Duration::from_secs(15), "processes left");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(!dir.join("out/vineyard/pareto.json").exists(), "no output of the stopped run");
    let left: Vec<String> = std::fs::read_dir(dir.join("out"))
        .map_or(Vec::new(), |d| d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect());
    assert!(left.iter().all(|n| !n.contains("partial")), "{left:?}");
}

#[test]
fn a_cancelled_run_ends_every_process_it_started_and_leaves_no_output() {
    let s = served();
    let text = std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap();
    assert_eq!(s.api("POST", "/api/cancel", "{}").0, 409, "nothing to cancel yet");
    let cli = s.planning();
    let (status, body) = s.api("POST", "/api/run", &serde_json::json!({ "text": text }).to_string());
    assert_eq!((status, refused_at(&body).as_str()), (409, "run"), "one run at a time");
    // Event streams are bounded: the page's, a few more, then refused (their connections held open).
    let host = s.host();
    let open: Vec<TcpStream> = (0..8)
        .map(|_| {
            let mut stream = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
            let request = format!("GET /api/run/events?token={} HTTP/1.1\r\nHost: {host}\r\n\r\n", s.token);
            stream.write_all(request.as_bytes()).unwrap();
            let mut first = [0u8; 12];
            stream.read_exact(&mut first).unwrap();
            assert_eq!(&first, b"HTTP/1.1 200");
            stream
        })
        .collect();
    let (status, body) = s.api("GET", "/api/run/events", "");
    assert_eq!((status, refused_at(&body).as_str()), (429, "/api/run/events"), "{body}");
    assert_eq!(s.api("POST", "/api/cancel", "{}").0, 200);
    let state = loop {
        let state = json(&s.api("GET", "/api/run", "").1);
        if state["running"] == false {
            break state;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert_eq!(state["error"], serde_json::json!([143, "the run was cancelled"]), "{state}");
    ended_without_output(cli, s.dir());
    let (status, body) = s.api("POST", "/api/cancel", "{}");
    assert_eq!((status, refused_at(&body).as_str()), (409, "run"), "cancelled twice: {body}");
    drop(open);
}

#[test]
fn an_editor_ended_by_a_signal_during_a_run_ends_the_run_with_it_and_leaves_no_output() {
    for signal in [libc::SIGTERM, libc::SIGKILL] {
        let mut s = served();
        let cli = s.planning();
        // SAFETY: kill(2) on the editor this test started.
        unsafe {
            libc::kill(s.child.id() as libc::pid_t, signal);
        }
        let _ = s.child.wait();
        ended_without_output(cli, s.dir());
    }
}

#[test]
fn a_run_refuses_a_run_folder_that_is_not_the_editors_to_write_as_orchestrate_run_does() {
    let s = served();
    let text = std::fs::read_to_string(s.dir().join("vineyard.json")).unwrap();
    let run = || {
        assert_eq!(s.api("POST", "/api/run", &serde_json::json!({ "text": text }).to_string()).0, 202);
        loop {
            let state = json(&s.api("GET", "/api/run", "").1);
            if state["running"] == false {
                return state;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    };
    let refused = |state: serde_json::Value, said: &str| {
        let error = &state["error"];
        assert!(error[0] == 2 && error[1].as_str().is_some_and(|e| e.contains(said)), "{said}: {error}");
        assert!(state["result"].is_null(), "{said}: ran");
    };
    let out = s.dir().join("out");
    let victim = tempfile::tempdir().unwrap();
    std::fs::write(victim.path().join("precious"), "mine").unwrap();
    let cases: [Planted; 4] = [
        (
            "out/vineyard: is a symbolic link",
            Box::new(|| std::os::unix::fs::symlink(victim.path(), out.join("vineyard")).unwrap()),
        ),
        (
            "out: is a symbolic link",
            Box::new(|| {
                std::fs::remove_dir(&out).unwrap();
                std::os::unix::fs::symlink(victim.path(), &out).unwrap();
            }),
        ),
        (
            "holds files that orchestrate did not write",
            Box::new(|| {
                std::fs::create_dir(out.join("vineyard")).unwrap();
                std::fs::write(out.join("vineyard/mine.txt"), "mine").unwrap();
            }),
        ),
        ("out/vineyard: is a file, not a folder", Box::new(|| std::fs::write(out.join("vineyard"), "mine").unwrap())),
    ];
    for (said, plant) in cases {
        let _ = std::fs::remove_file(&out).or_else(|_| std::fs::remove_dir_all(&out));
        std::fs::create_dir(&out).unwrap();
        plant();
        refused(run(), said);
    }
    assert_eq!(names(victim.path()), ["precious"], "nothing written through a link");
    assert_eq!(std::fs::read_to_string(out.join("vineyard")).unwrap(), "mine");
    // The run's folder while a live `orchestrate adapt` session holds it.
    std::fs::remove_file(out.join("vineyard")).unwrap();
    assert!(run()["error"].is_null());
    let mut session = bin()
        .args(["adapt", "--run", out.join("vineyard").to_str().unwrap(), "--events", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    while !out.join("vineyard/.orchestrate-adapt.lock/pid").exists() {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    refused(run(), "an adapt session");
    drop(session.stdin.take());
    assert!(session.wait().unwrap().success());
    assert!(out.join("vineyard/pareto.json").exists(), "the session's folder is left as it was");
    // The run's folder moved away and a link left in its place: neither read nor adapted through.
    std::fs::rename(out.join("vineyard"), victim.path().join("vineyard")).unwrap();
    let _ = std::fs::remove_file(victim.path().join("vineyard/adaptation.json"));
    std::os::unix::fs::symlink(victim.path().join("vineyard"), out.join("vineyard")).unwrap();
    for (method, path, body) in [("GET", "/api/solution?n=0", ""), ("POST", "/api/adapt", "{\"events\": []}")] {
        let (status, body) = s.api(method, path, body);
        assert_eq!((status, refused_at(&body).as_str()), (409, "run"), "{path}: {body}");
        assert!(body.contains("out/vineyard is no longer the run's folder"), "{body}");
    }
    assert!(!victim.path().join("vineyard/adaptation.json").exists());
}

#[test]
fn connections_are_bounded_and_one_that_idles_or_never_reads_is_closed() {
    let s = served();
    let descriptors = || std::fs::read_dir(format!("/proc/{}/fd", s.child.id())).unwrap().count();
    let before = descriptors();
    // A flood of connections that send nothing: the editor holds 32 of them at most, the rest wait
    // in the kernel's queue; once the flood goes, the page is served.
    let flood: Vec<TcpStream> = (0..80).map(|_| TcpStream::connect(("127.0.0.1", s.port)).unwrap()).collect();
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert!(descriptors() <= before + 32, "{} descriptors, {before} before", descriptors());
    drop(flood);
    assert_eq!(s.api("GET", "/api/spec", "").0, 200);
    // A client that sends nothing, and one that asks for the script again and again and never reads:
    // each is closed once it has been waited on for 10 s.
    let started = std::time::Instant::now();
    let mut silent = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    let mut greedy = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    let request = format!("GET /editor.js?token={} HTTP/1.1\r\nHost: {}\r\n\r\n", s.token, s.host());
    greedy.set_write_timeout(Some(std::time::Duration::from_secs(2))).unwrap();
    let _ = greedy.write_all(request.repeat(500).as_bytes());
    silent.set_read_timeout(Some(std::time::Duration::from_secs(20))).unwrap();
    assert_eq!(silent.read(&mut [0; 16]).unwrap(), 0, "closed by the editor");
    while descriptors() > before {
        assert!(started.elapsed() < std::time::Duration::from_secs(20), "{} descriptors", descriptors());
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert!(started.elapsed() >= std::time::Duration::from_secs(9), "not before 10 s: {:?}", started.elapsed());
}
