//! Where a live stream comes from or goes to (issue #15): `udp://HOST:PORT` (one datagram per
//! frame, an empty datagram ends the take) and `tcp://HOST:PORT` (the text as a byte stream; its
//! end ends the take). `listen` binds HOST:PORT (port 0: any free port, printed), `send`
//! connects or sends to it.

use std::net::{SocketAddr, ToSocketAddrs};

use super::LiveError;

/// A live stream's address.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// `udp://HOST:PORT`.
    Udp(String),
    /// `tcp://HOST:PORT`.
    Tcp(String),
}

impl Endpoint {
    /// `HOST:PORT`.
    pub fn host_port(&self) -> &str {
        match self {
            Endpoint::Udp(a) | Endpoint::Tcp(a) => a,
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
            .ok_or_else(|| bad("expected udp://HOST:PORT or tcp://HOST:PORT"))?;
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
            "vreng" | "greta" => Err(bad(
                "VREng's vaps and Greta's Thrift protocols are not implemented yet; \
                 udp:// and tcp:// carry .fap/.bap text",
            )),
            _ => Err(bad("unknown scheme: expected udp:// or tcp://")),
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
        for (url, why) in [
            ("127.0.0.1:9000", "expected udp://"),
            ("udp://127.0.0.1", "expected HOST:PORT"),
            ("udp://127.0.0.1:99999", "expected HOST:PORT"),
            ("http://x:1", "unknown scheme"),
            ("vreng://host:4150", "not implemented yet"),
        ] {
            let e = url.parse::<Endpoint>().unwrap_err().to_string();
            assert!(e.starts_with(url) && e.contains(why), "{url}: {e}");
        }
    }
}
