//! `fbaview web`: serves the web build (`dist/`, made by `scripts/web`; issue #18) over HTTP on
//! localhost, with the MIME types a browser needs (`application/wasm` for the module, which
//! `WebAssembly.instantiateStreaming` insists on). Any static server serves `dist/` as well;
//! this one needs nothing installed. The browser tests start it on a free port.
//!
//! GET and HEAD only, one connection per request (`Connection: close`), files under the root
//! only: a path with `..`, a backslash or a NUL is refused.

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum WebServerError {
    /// The directory to serve has no `index.html`.
    #[error("{}: no index.html (build the web viewer first: scripts/web)", dir.display())]
    NoIndex {
        /// The directory.
        dir: PathBuf,
    },
    /// The address could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
}

impl crate::blame::BadInput for WebServerError {
    fn is_bad_input(&self) -> bool {
        matches!(self, WebServerError::NoIndex { .. })
    }
}

/// A server running on a thread of its own until the process ends.
#[derive(Debug)]
pub struct WebServer {
    addr: SocketAddr,
}

impl WebServer {
    /// Serves `dir` on `addr` (port 0: a free one).
    pub fn start(dir: &Path, addr: SocketAddr) -> Result<WebServer, WebServerError> {
        if !dir.join("index.html").is_file() {
            return Err(WebServerError::NoIndex {
                dir: dir.to_path_buf(),
            });
        }
        let listener =
            TcpListener::bind(addr).map_err(|source| WebServerError::Bind { addr, source })?;
        let addr = listener
            .local_addr()
            .map_err(|source| WebServerError::Bind { addr, source })?;
        let root = dir.to_path_buf();
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let root = root.clone();
                std::thread::spawn(move || {
                    let _ = answer(&root, stream);
                });
            }
        });
        Ok(WebServer { addr })
    }

    /// Where it listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }
}

/// The MIME type of a file by its extension.
pub fn mime(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css; charset=utf-8",
        Some("png") => "image/png",
        Some("json") => "application/json",
        Some("wav") => "audio/wav",
        Some("glb" | "vrm") => "model/gltf-binary",
        Some("gltf") => "model/gltf+json",
        _ => "application/octet-stream",
    }
}

/// The file under `root` that a request path names (`/` is `index.html`; the query is left
/// out), or `None` when it would leave `root`.
pub fn resolve(root: &Path, target: &str) -> Option<PathBuf> {
    let path = target.split(['?', '#']).next().unwrap_or("");
    let decoded = percent_decode(path)?;
    let relative = decoded.trim_start_matches('/');
    let relative = if relative.is_empty() {
        "index.html"
    } else {
        relative
    };
    if relative.contains('\\')
        || relative.contains('\0')
        || relative
            .split('/')
            .any(|part| part == ".." || part.is_empty())
    {
        return None;
    }
    Some(root.join(relative))
}

/// `%XX` escapes decoded (`None` for a bad escape or text that is not UTF-8).
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Answers one request on `stream`.
fn answer(root: &Path, stream: TcpStream) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request = String::new();
    reader.read_line(&mut request)?;
    // The headers, up to the blank line.
    let mut line = String::new();
    while reader.read_line(&mut line)? > 2 {
        line.clear();
    }
    let mut parts = request.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let mut out = stream;
    if method != "GET" && method != "HEAD" {
        return respond(
            &mut out,
            "405 Method Not Allowed",
            "text/plain",
            b"GET only\n",
            true,
        );
    }
    let file = resolve(root, target).filter(|p| p.is_file());
    match file.and_then(|p| std::fs::read(&p).ok().map(|b| (p, b))) {
        Some((p, body)) => respond(&mut out, "200 OK", mime(&p), &body, method == "GET"),
        None => respond(
            &mut out,
            "404 Not Found",
            "text/plain",
            b"not found\n",
            true,
        ),
    }
}

fn respond(
    out: &mut TcpStream,
    status: &str,
    mime: &str,
    body: &[u8],
    with_body: bool,
) -> std::io::Result<()> {
    write!(
        out,
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    if with_body {
        out.write_all(body)?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_under_the_root() {
        let root = Path::new("/srv/dist");
        assert_eq!(resolve(root, "/"), Some(root.join("index.html")));
        assert_eq!(
            resolve(root, "/index.html?src=demo.fap"),
            Some(root.join("index.html"))
        );
        assert_eq!(
            resolve(root, "/samples/a%20b.fap"),
            Some(root.join("samples/a b.fap"))
        );
        assert_eq!(resolve(root, "/../etc/passwd"), None);
        assert_eq!(resolve(root, "/a/%2e%2e/%2e%2e/x"), None);
        assert_eq!(resolve(root, "/a//b"), None);
        assert_eq!(resolve(root, "/a%5cb"), None);
        assert_eq!(resolve(root, "/bad%zz"), None);
        assert_eq!(mime(Path::new("fbaview_web_bg.wasm")), "application/wasm");
    }

    #[test]
    fn serves_files_and_refuses_the_rest() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("index.html"), "<p>hi</p>").unwrap();
        let server = WebServer::start(dir.path(), "127.0.0.1:0".parse().unwrap()).unwrap();
        let get = |target: &str| {
            let mut s = TcpStream::connect(server.addr()).unwrap();
            write!(s, "GET {target} HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
            let mut text = String::new();
            std::io::Read::read_to_string(&mut s, &mut text).unwrap();
            text
        };
        let ok = get("/");
        assert!(ok.starts_with("HTTP/1.1 200 OK\r\n"), "{ok}");
        assert!(ok.contains("Content-Type: text/html") && ok.ends_with("<p>hi</p>"));
        assert!(get("/missing.js").starts_with("HTTP/1.1 404"));
        assert!(get("/../index.html").starts_with("HTTP/1.1 404"));
        let empty = tempfile::tempdir().unwrap();
        assert!(matches!(
            WebServer::start(empty.path(), "127.0.0.1:0".parse().unwrap()),
            Err(WebServerError::NoIndex { .. })
        ));
    }
}
