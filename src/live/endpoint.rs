//! Where a live stream comes from or goes to (issue #15): `udp://HOST:PORT` (one datagram per
//! frame, an empty datagram ends the take), `tcp://HOST:PORT` (the text or bitstream as a byte
//! stream; its end ends the take) and `vreng://HOST[:PORT]/FILE` (VREng's `vaps` server asked
//! over TCP to play FILE, which comes back as datagrams), `greta://[HOST]:PORT` (a Thrift server
//! Greta's senders connect to). `listen` binds HOST:PORT (port 0: any
//! free port, printed), `send` connects or sends to it.

use std::net::{SocketAddr, ToSocketAddrs};

use super::LiveError;

/// VREng's `vaps` server port (`DEF_VAPS_PORT`, the port `vreng://` URLs default to).
pub const VAPS_PORT: u16 = 4150;

/// A live stream's address.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// `udp://HOST:PORT`.
    Udp(String),
    /// `tcp://HOST:PORT`.
    Tcp(String),
    /// `greta://[HOST]:PORT`: a Thrift server for Greta's `FAPSender` / `BAPSender` (HOST
    /// defaults to every address).
    Greta(String),
    /// `vreng://HOST[:PORT]/FILE[?rate=R]`: ask VREng's `vaps` server at HOST:PORT (default
    /// 4150) to play FILE to us (philippedax/vreng `src/servers/vaps/vaps.cpp`).
    Vreng {
        /// `HOST:PORT` of the server.
        server: String,
        /// The file the server plays (a path on the server, relative to its directory).
        file: String,
        /// The rate asked for (`r=`): the server sends at most this many frames a second, and
        /// never faster than the file's own rate.
        rate: u32,
    },
}

impl Endpoint {
    /// `HOST:PORT`: where to listen or send (for `vreng://`, the server's).
    pub fn host_port(&self) -> &str {
        match self {
            Endpoint::Udp(a) | Endpoint::Tcp(a) | Endpoint::Greta(a) => a,
            Endpoint::Vreng { server, .. } => server,
        }
    }

    /// The same kind of endpoint at `addr` (the address a listener bound, so that listening
    /// again keeps a port that the URL left to the system); `None` for `vreng://`, a client.
    pub fn at(&self, addr: SocketAddr) -> Option<Endpoint> {
        match self {
            Endpoint::Udp(_) => Some(Endpoint::Udp(addr.to_string())),
            Endpoint::Tcp(_) => Some(Endpoint::Tcp(addr.to_string())),
            Endpoint::Greta(_) => Some(Endpoint::Greta(addr.to_string())),
            Endpoint::Vreng { .. } => None,
        }
    }

    /// The socket addresses HOST:PORT resolves to (the first is used).
    pub fn resolve(&self) -> Result<SocketAddr, LiveError> {
        self.host_port()
            .to_socket_addrs()
            .map_err(|source| LiveError::Io {
                what: format!("{self}: cannot resolve {}", self.host_port()),
                source,
            })?
            .next()
            .ok_or_else(|| LiveError::Url {
                url: self.to_string(),
                why: "the host resolves to no address".into(),
            })
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Endpoint::Udp(a) => write!(f, "udp://{a}"),
            Endpoint::Tcp(a) => write!(f, "tcp://{a}"),
            Endpoint::Greta(a) => write!(f, "greta://{a}"),
            Endpoint::Vreng { server, file, .. } => write!(f, "vreng://{server}/{file}"),
        }
    }
}

impl std::str::FromStr for Endpoint {
    type Err = LiveError;

    fn from_str(url: &str) -> Result<Self, LiveError> {
        let bad = |why: &str| LiveError::Url {
            url: url.to_string(),
            why: why.to_string(),
        };
        let (scheme, rest) = url
            .split_once("://")
            .ok_or_else(|| bad("expected udp://HOST:PORT, tcp://HOST:PORT or vreng://HOST/FILE"))?;
        if scheme.eq_ignore_ascii_case("vreng") {
            let (rest, query) = rest.split_once('?').unwrap_or((rest, ""));
            let (server, file) = rest
                .split_once('/')
                .filter(|(h, f)| !h.is_empty() && !f.is_empty())
                .ok_or_else(|| bad("expected vreng://HOST[:PORT]/FILE"))?;
            let server = match server.rsplit_once(':') {
                Some((_, port)) if port.parse::<u16>().is_ok() => server.to_string(),
                Some((_, _)) if !server.ends_with(']') => {
                    return Err(bad("expected a port number after the host"));
                }
                _ => format!("{server}:{VAPS_PORT}"),
            };
            let rate = match query.strip_prefix("rate=") {
                Some(r) => r
                    .parse::<u32>()
                    .ok()
                    .filter(|r| *r > 0)
                    .ok_or_else(|| bad("expected ?rate=N with N frames a second (N > 0)"))?,
                None if query.is_empty() => 1000,
                None => return Err(bad("the only query vreng:// takes is ?rate=N")),
            };
            return Ok(Endpoint::Vreng {
                server,
                file: file.to_string(),
                rate,
            });
        }
        if scheme.eq_ignore_ascii_case("greta") {
            let rest = rest.trim_end_matches('/');
            let rest = if rest.starts_with(':') {
                format!("0.0.0.0{rest}")
            } else {
                rest.to_string()
            };
            return match rest.rsplit_once(':') {
                Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
                    Ok(Endpoint::Greta(rest))
                }
                _ => Err(bad(
                    "expected greta://[HOST]:PORT (Greta's Thrift port, e.g. :9090)",
                )),
            };
        }
        let rest = rest.trim_end_matches('/');
        let host_port = match rest.rsplit_once(':') {
            Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => rest,
            _ => {
                return Err(bad(
                    "expected HOST:PORT after the scheme (e.g. 127.0.0.1:9000)",
                ));
            }
        };
        match scheme.to_ascii_lowercase().as_str() {
            "udp" => Ok(Endpoint::Udp(host_port.to_string())),
            "tcp" => Ok(Endpoint::Tcp(host_port.to_string())),
            _ => Err(bad(
                "unknown scheme: expected udp://, tcp://, vreng:// or greta://",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_parse_into_endpoints_and_bad_ones_say_why() {
        assert_eq!(
            "udp://127.0.0.1:9000".parse::<Endpoint>().unwrap(),
            Endpoint::Udp("127.0.0.1:9000".into())
        );
        assert_eq!(
            "TCP://localhost:4150/".parse::<Endpoint>().unwrap(),
            Endpoint::Tcp("localhost:4150".into())
        );
        assert_eq!(
            "udp://[::1]:7".parse::<Endpoint>().unwrap().to_string(),
            "udp://[::1]:7"
        );
        assert_eq!(
            "vreng://example.org/bap/hi.bap"
                .parse::<Endpoint>()
                .unwrap(),
            Endpoint::Vreng {
                server: "example.org:4150".into(),
                file: "bap/hi.bap".into(),
                rate: 1000
            }
        );
        assert_eq!(
            "vreng://127.0.0.1:9999/hi.bap?rate=25"
                .parse::<Endpoint>()
                .unwrap(),
            Endpoint::Vreng {
                server: "127.0.0.1:9999".into(),
                file: "hi.bap".into(),
                rate: 25
            }
        );
        for (url, why) in [
            ("127.0.0.1:9000", "expected udp://"),
            ("udp://127.0.0.1", "expected HOST:PORT"),
            ("udp://127.0.0.1:99999", "expected HOST:PORT"),
            ("http://x:1", "unknown scheme"),
            ("greta://host", "expected greta://[HOST]:PORT"),
            ("vreng://host", "expected vreng://HOST[:PORT]/FILE"),
            ("vreng://host/x.bap?rate=0", "?rate=N"),
        ] {
            let e = url.parse::<Endpoint>().unwrap_err().to_string();
            assert!(e.starts_with(url) && e.contains(why), "{url}: {e}");
        }
    }
}
