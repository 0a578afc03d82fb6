//! The report pages in a real browser: headless Chromium driven through chromedriver's
//! WebDriver protocol (plain HTTP and JSON, spoken here over a `TcpStream`, so no crate is
//! needed). For a run's, a sweep's and the table's `report.html`, at a 1280-px-wide
//! window: the page loads, the console logs no error, every image decodes, nothing is
//! wider than the viewport; and a screenshot is taken and looked at (1280 px wide, not
//! blank). Screenshots are kept in `$CARGO_TARGET_TMPDIR/browser/` to look at by eye.
//!
//! Needs the Debian packages `chromium` and `chromium-driver`. Where they are missing the
//! test installs them itself when it can (root and `apt-get`: a fresh machine or CI runs the
//! README's `cargo test --workspace` with nothing installed first), once, under a lock that
//! keeps two test processes from racing. Where it cannot it says so on stderr and skips,
//! except under `CI=true`, where a missing browser fails the test (CI must run it).
//! `PADDYSIM_SKIP_BROWSER=1` skips it whatever is installed.
#![allow(clippy::unwrap_used)]

mod common;
use base64::Engine as _;
use common::{paddysim, text};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
const WIDTH_PX: u32 = 1280;

/// chromedriver, stopped (by its own handle) when dropped.
struct Driver {
    child: Child,
    port: u16,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One HTTP/1.1 request to chromedriver, the JSON body of its answer.
fn http(port: u16, method: &str, path: &str, body: Option<&Value>) -> Value {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let body = body.map(Value::to_string).unwrap_or_default();
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    // Read the head, then exactly Content-Length bytes (chromedriver keeps the connection
    // open whatever the request asks).
    let mut answer = Vec::new();
    let mut byte = [0u8; 1];
    while !answer.ends_with(b"\r\n\r\n") {
        stream.read_exact(&mut byte).unwrap();
        answer.push(byte[0]);
    }
    let head = String::from_utf8(answer).unwrap();
    let length: usize = head
        .lines()
        .find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case("content-length")
                .then(|| v.trim().parse().ok())
                .flatten()
        })
        .unwrap_or_else(|| panic!("{method} {path}: no Content-Length in {head}"));
    let mut body = vec![0u8; length];
    stream.read_exact(&mut body).unwrap();
    let rest = String::from_utf8(body).unwrap();
    serde_json::from_str(&rest).unwrap_or_else(|e| panic!("{method} {path}: {e}: {rest}"))
}

fn start_driver() -> Driver {
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let child = Command::new("chromedriver")
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let driver = Driver { child, port };
    let started = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "chromedriver did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    driver
}

/// `report.html` of `dir` checked in the browser; the screenshot written to `shot`.
fn check_page(port: u16, session: &str, page: &Path, shot: &Path) {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let s = |p: &str| format!("/session/{session}{p}");
    let nav = http(port, "POST", &s("/url"), Some(&json!({ "url": url })));
    assert!(nav["value"].is_null(), "{page:?}: {nav}");
    // Every image decoded (decode() rejects an image that cannot be), the page's width.
    let script = r#"
        const done = arguments[arguments.length - 1];
        const imgs = [...document.images];
        Promise.allSettled(imgs.map(i => i.decode())).then(results => done({
            ready: document.readyState,
            images: imgs.length,
            broken: results.map((r, k) => r.status === 'fulfilled' && imgs[k].naturalWidth > 0 ? null : imgs[k].alt).filter(x => x !== null),
            viewport: window.innerWidth,
            scroll: document.documentElement.scrollWidth,
            wide: [...document.body.querySelectorAll('*')]
                .filter(e => !e.closest('.wide') && e.getBoundingClientRect().right > window.innerWidth + 0.5)
                .map(e => e.tagName + ' ' + (e.alt || e.textContent.slice(0, 40))),
            footer: (document.querySelector('footer') || {}).textContent || '',
        }));"#;
    let r = http(
        port,
        "POST",
        &s("/execute/async"),
        Some(&json!({"script": script, "args": []})),
    )["value"]
        .clone();
    assert_eq!(r["ready"], "complete", "{page:?}: {r}");
    assert!(
        r["images"].as_u64().unwrap() >= 1,
        "{page:?}: no figure: {r}"
    );
    assert_eq!(
        r["broken"],
        json!([]),
        "{page:?}: images that do not decode"
    );
    assert!(
        r["viewport"].as_u64().unwrap() <= u64::from(WIDTH_PX),
        "{r}"
    );
    assert!(
        r["scroll"].as_u64().unwrap() <= r["viewport"].as_u64().unwrap(),
        "{page:?}: the page is wider than the viewport: {r}"
    );
    assert_eq!(
        r["wide"],
        json!([]),
        "{page:?}: elements beyond the viewport"
    );
    assert!(r["footer"].as_str().unwrap().contains("paddysim"), "{r}");
    let logs = http(
        port,
        "POST",
        &s("/se/log"),
        Some(&json!({"type": "browser"})),
    );
    let errors: Vec<&Value> = logs["value"]
        .as_array()
        .unwrap_or_else(|| panic!("browser log: {logs}"))
        .iter()
        .filter(|e| e["level"] == "SEVERE")
        .collect();
    assert!(errors.is_empty(), "{page:?}: console errors {errors:?}");
    let png = base64::engine::general_purpose::STANDARD
        .decode(
            http(port, "GET", &s("/screenshot"), None)["value"]
                .as_str()
                .unwrap(),
        )
        .unwrap();
    std::fs::write(shot, &png).unwrap();
    let (w, h, rgb) = reports::render::png_rgb(&png).expect("the screenshot is a PNG");
    assert_eq!(w, WIDTH_PX, "{page:?}");
    assert!(h > 200);
    // Not a blank page: a good share of the pixels is not white (text, figures).
    let inked = rgb.chunks(3).filter(|p| p.iter().any(|c| *c < 200)).count();
    assert!(
        inked * 100 > rgb.len() / 3,
        "{page:?}: {inked} inked pixels of {}",
        rgb.len() / 3
    );
}

fn ok(args: &[&str], out: &Path) {
    let o = paddysim().args(args).arg(out).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", text(&o));
}

fn installed() -> bool {
    Path::new(CHROMIUM).exists()
        && Command::new("chromedriver")
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
}

/// The Debian packages that give [`CHROMIUM`] and `chromedriver`.
const PACKAGES: [&str; 2] = ["chromium", "chromium-driver"];

/// A line on the test process's own stderr, which libtest does not capture (`eprintln!`
/// would be shown only for a failed test): what the test installs or why it skips is for
/// the person at the terminal.
fn say(line: &str) {
    let _ = writeln!(std::io::stderr(), "browser test: {line}");
}

/// Why the browser cannot be installed here, or `None` when it can (root, with `apt-get`).
fn cannot_install() -> Option<String> {
    let uid = Command::new("id").arg("-u").output().ok();
    let root = uid.is_some_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let apt = Command::new("apt-get").arg("--version").output().is_ok();
    match (root, apt) {
        (true, true) => None,
        (false, _) => Some("not root".into()),
        (true, false) => Some("no apt-get".into()),
    }
}

/// Install [`PACKAGES`] with apt-get. A lock file in the temporary directory (shared by every
/// worktree's tests on this machine) lets one process install while the others wait, then
/// find the browser there; apt-get itself waits for a dpkg lock another apt holds.
fn install() {
    let lock_path = std::env::temp_dir().join("paddysim-browser-install.lock");
    let lock = std::fs::File::create(&lock_path).unwrap();
    lock.lock().unwrap();
    if installed() {
        return;
    }
    say(&format!(
        "chromium or chromedriver missing: installing Debian's {} (apt-get update, apt-get install; a minute or two)",
        PACKAGES.join(" and ")
    ));
    let apt = |args: &[&str]| {
        let status = Command::new("apt-get")
            .args(["-qq", "-o", "DPkg::Lock::Timeout=600"])
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdout(Stdio::null())
            .status()
            .unwrap_or_else(|e| panic!("apt-get {args:?}: {e}"));
        assert!(status.success(), "apt-get {args:?} failed: {status}");
    };
    apt(&["update"]);
    apt(&[&["install", "-y"][..], &PACKAGES[..]].concat());
    assert!(
        installed(),
        "apt-get installed {PACKAGES:?} but {CHROMIUM} or chromedriver is still missing"
    );
    say("installed");
}

/// Whether the browser is there to test with: installed, or installed now. `false` means
/// skip (the reason said on stderr); under `CI=true` a browser that cannot be had fails.
fn browser_ready() -> bool {
    if std::env::var("PADDYSIM_SKIP_BROWSER").as_deref() == Ok("1") {
        say("SKIPPED (PADDYSIM_SKIP_BROWSER=1)");
        return false;
    }
    if installed() {
        return true;
    }
    match cannot_install() {
        None => {
            install();
            true
        }
        Some(why) => {
            let what = format!(
                "{CHROMIUM} or chromedriver missing and cannot be installed here ({why}): \
                 install Debian's {} (apt-get install {}), or set PADDYSIM_SKIP_BROWSER=1",
                PACKAGES.join(" and "),
                PACKAGES.join(" ")
            );
            assert!(std::env::var("CI").as_deref() != Ok("true"), "{what}");
            say(&format!("SKIPPED: {what}"));
            false
        }
    }
}

#[test]
fn report_pages_load_decode_and_fit_in_chromium() {
    if !browser_ready() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    ok(
        &["run", "paddy-field", "--seed", "1", "--out"],
        &t.join("run"),
    );
    let sweep = t.join("sweep.json");
    std::fs::write(
        &sweep,
        r#"{"base": "paper-row-0.7", "set": {"controller.field.row_length_m": 6.0, "run.duration_s": 8.0},
            "axes": [{"path": "controller.guidance.kp", "values": [0.2, 0.5]},
                     {"path": "controller.guidance.kd", "values": [0.1, 0.2, 0.4]}], "seeds": 2}"#,
    )
    .unwrap();
    ok(
        &["sweep", sweep.to_str().unwrap(), "--out"],
        &t.join("sweep"),
    );
    ok(&["table", "--seeds", "2", "--out"], &t.join("table"));

    let driver = start_driver();
    let caps = json!({"capabilities": {"alwaysMatch": {
        "browserName": "chrome",
        "goog:chromeOptions": {"binary": CHROMIUM, "args": [
            "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
            "--hide-scrollbars", format!("--window-size={WIDTH_PX},1000")]},
        "goog:loggingPrefs": {"browser": "ALL"}
    }}});
    let session = http(driver.port, "POST", "/session", Some(&caps));
    let id = session["value"]["sessionId"]
        .as_str()
        .unwrap_or_else(|| panic!("no session: {session}"))
        .to_string();
    let shots = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("browser");
    std::fs::create_dir_all(&shots).unwrap();
    for kind in ["run", "sweep", "table"] {
        check_page(
            driver.port,
            &id,
            &t.join(kind).join("report.html"),
            &shots.join(format!("{kind}.png")),
        );
    }
    http(driver.port, "DELETE", &format!("/session/{id}"), None);
}
