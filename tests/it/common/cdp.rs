//! A headless Chromium driven over the Chrome DevTools Protocol (issue #18's browser tests):
//! Debian's `chromium` started with a DevTools port, one page target attached in flat mode,
//! commands sent and answered over its WebSocket (tungstenite).

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// The browser process and the page it shows.
pub struct Browser {
    child: Child,
    socket: WebSocket<MaybeTlsStream<TcpStream>>,
    session: String,
    next_id: u64,
    /// The page's console lines and uncaught exceptions, as they came.
    pub console: Vec<String>,
    _profile: tempfile::TempDir,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The chromium binary (`FBAVIEW_CHROMIUM` overrides), or `None` when there is none.
pub fn chromium() -> Option<String> {
    if let Ok(p) = std::env::var("FBAVIEW_CHROMIUM") {
        return Some(p);
    }
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        })
        .map(String::from)
}

impl Browser {
    /// Starts headless Chromium (WebGL on SwiftShader) with a `width`×`height` window and one
    /// blank page attached.
    pub fn start(binary: &str, width: u32, height: u32) -> Browser {
        Self::start_with(binary, width, height, &[])
    }

    /// [`Browser::start`] with more command-line switches (and those of
    /// `FBAVIEW_CHROMIUM_ARGS`, for trying others).
    pub fn start_with(binary: &str, width: u32, height: u32, switches: &[&str]) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        let mut child = Command::new(binary)
            .args([
                "--headless=new",
                "--no-sandbox",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-background-timer-throttling",
                "--disable-renderer-backgrounding",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--remote-debugging-port=0",
                &format!("--window-size={width},{height}"),
                &format!("--user-data-dir={}", profile.path().display()),
                "about:blank",
            ])
            .args(switches)
            .args(
                std::env::var("FBAVIEW_CHROMIUM_ARGS")
                    .unwrap_or_default()
                    .split_whitespace(),
            )
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{binary}: {e}"));
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("DevTools listening on ") {
                    let _ = tx.send(url.trim().to_string());
                } else if std::env::var_os("FBAVIEW_CHROMIUM_LOG").is_some() {
                    eprintln!("chromium: {line}");
                }
            }
        });
        let url = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("chromium printed no DevTools address within 60 s");
        let (socket, _) = tungstenite::connect(&url).expect("DevTools WebSocket");
        let mut b = Browser {
            child,
            socket,
            session: String::new(),
            next_id: 0,
            console: Vec::new(),
            _profile: profile,
        };
        let target = b.call(None, "Target.createTarget", json!({"url": "about:blank"}));
        let target = target["targetId"].as_str().unwrap().to_string();
        let attached = b.call(
            None,
            "Target.attachToTarget",
            json!({"targetId": target, "flatten": true}),
        );
        b.session = attached["sessionId"].as_str().unwrap().to_string();
        b.send("Page.enable", json!({}));
        b.send("Runtime.enable", json!({}));
        b.send(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": width, "height": height, "deviceScaleFactor": 1, "mobile": false}),
        );
        b
    }

    fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        self.socket
            .send(Message::text(msg.to_string()))
            .expect("send to DevTools");
        loop {
            let reply = self.socket.read().expect("read from DevTools");
            let Message::Text(text) = reply else { continue };
            let v: Value = serde_json::from_str(&text).unwrap();
            match v["method"].as_str() {
                Some("Runtime.consoleAPICalled") => {
                    let args = v["params"]["args"].as_array().cloned().unwrap_or_default();
                    let line: Vec<String> = args
                        .iter()
                        .map(|a| {
                            a["value"]
                                .as_str()
                                .map_or_else(|| a["description"].to_string(), String::from)
                        })
                        .collect();
                    self.console.push(line.join(" "));
                }
                Some("Runtime.exceptionThrown") => {
                    let d = &v["params"]["exceptionDetails"];
                    self.console.push(format!(
                        "exception: {} {}",
                        d["text"], d["exception"]["description"]
                    ));
                }
                _ => {}
            }
            if v["id"] == json!(id) {
                assert!(v.get("error").is_none(), "{method}: {}", v["error"]);
                return v["result"].clone();
            }
        }
    }

    /// Sends a command to the page and returns its result.
    pub fn send(&mut self, method: &str, params: Value) -> Value {
        let session = self.session.clone();
        self.call(Some(&session), method, params)
    }

    /// Sends a command to the browser itself (not the page), e.g. `Browser.setDownloadBehavior`.
    pub fn browser_call(&mut self, method: &str, params: Value) -> Value {
        self.call(None, method, params)
    }

    /// A left click at `(x, y)` (CSS pixels), as a user's press and release.
    pub fn click(&mut self, (x, y): (u32, u32)) {
        for kind in ["mousePressed", "mouseReleased"] {
            self.send(
                "Input.dispatchMouseEvent",
                json!({"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1}),
            );
        }
    }

    /// Navigates the page to `url`.
    pub fn navigate(&mut self, url: &str) {
        self.send("Page.navigate", json!({"url": url}));
    }

    /// The value of a JavaScript expression in the page (`null` on an exception).
    pub fn eval(&mut self, expression: &str) -> Value {
        let r = self.send(
            "Runtime.evaluate",
            json!({"expression": expression, "returnByValue": true}),
        );
        r["result"]["value"].clone()
    }

    /// The value of an expression that gives a promise, once it resolves; a rejection or an
    /// exception panics with its message.
    pub fn eval_async(&mut self, expression: &str) -> Value {
        let r = self.send(
            "Runtime.evaluate",
            json!({"expression": expression, "returnByValue": true, "awaitPromise": true}),
        );
        if let Some(e) = r.get("exceptionDetails") {
            panic!(
                "{expression:.80}…: {}; console:\n{}",
                e["exception"]["description"]
                    .as_str()
                    .or(e["exception"]["value"].as_str())
                    .unwrap_or(&e["text"].to_string()),
                self.console.join("\n")
            );
        }
        r["result"]["value"].clone()
    }

    /// Waits (at most `timeout`) until `expression` is true in the page; how long it took.
    pub fn wait_for(&mut self, expression: &str, timeout: Duration) -> Option<Duration> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            if self.eval(expression) == json!(true) {
                return Some(start.elapsed());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    /// A `data-KEY` attribute of the page's body.
    pub fn body_data(&mut self, key: &str) -> Option<String> {
        self.eval(&format!("document.body.dataset.{key} ?? null"))
            .as_str()
            .map(String::from)
    }

    /// The page as drawn now.
    pub fn screenshot(&mut self) -> image::RgbaImage {
        let r = self.send("Page.captureScreenshot", json!({"format": "png"}));
        let png = base64_decode(r["data"].as_str().unwrap());
        image::load_from_memory(&png).unwrap().to_rgba8()
    }

    /// Gives the page's `<input type=file>` matched by `selector` these files (as a user picking
    /// them would; the page gets its `change` event).
    pub fn set_files(&mut self, selector: &str, files: &[std::path::PathBuf]) {
        let doc = self.send("DOM.getDocument", json!({}));
        let root = doc["root"]["nodeId"].clone();
        let node = self.send(
            "DOM.querySelector",
            json!({"nodeId": root, "selector": selector}),
        );
        // Absolute paths without `..` (the browser refuses to read others).
        let files: Vec<String> = files
            .iter()
            .map(|p| {
                std::fs::canonicalize(p)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
                    .display()
                    .to_string()
            })
            .collect();
        self.send(
            "DOM.setFileInputFiles",
            json!({"files": files, "nodeId": node["nodeId"]}),
        );
    }
}

/// Standard base64 (what DevTools sends screenshots in).
pub fn base64_decode(text: &str) -> Vec<u8> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for v in text.bytes().filter_map(value) {
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

#[test]
fn base64_decodes() {
    assert_eq!(base64_decode("aGVsbG8="), b"hello");
    assert_eq!(base64_decode("AAEC/w=="), [0, 1, 2, 255]);
}
