//! Live streams end to end over loopback (issue #15): `fbaview send` → `fbaview listen --record`
//! over UDP (VREng's datagrams) and TCP (the text) reproduces every frame of every sample, as
//! `dump --json` prints them; a datagram sender written here from the protocol's description
//! (not with our sender) is taken the same way, with its late, lost and bad datagrams counted.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common;

/// The port in the first line a `listen` or `serve` prints: `fbaview: listening on
/// udp://127.0.0.1:0 (127.0.0.1:PORT)` or `fbaview: serving VREng clients on 127.0.0.1:PORT`.
fn bound_port(stderr: &mut BufReader<std::process::ChildStderr>) -> u16 {
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    line.rsplit_once(':')
        .and_then(|(_, p)| p.trim().trim_end_matches(')').parse().ok())
        .unwrap_or_else(|| panic!("no port in {line:?}"))
}

/// A `listen` running in the background, and the address it bound.
struct Listener {
    child: Child,
    port: u16,
    stderr: BufReader<std::process::ChildStderr>,
}

impl Listener {
    fn start(scheme: &str, record: &Path) -> Listener {
        Listener::start_for(scheme, record, "60")
    }

    /// `listen SCHEME://127.0.0.1:0 --record RECORD --duration SECONDS --headless`.
    fn start_for(scheme: &str, record: &Path, seconds: &str) -> Listener {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fbaview"))
            .args(["listen", &format!("{scheme}://127.0.0.1:0"), "--record"])
            .arg(record)
            .args(["--duration", seconds, "--headless"])
            .stderr(Stdio::piped())
            .spawn()
            .expect("run fbaview listen");
        let mut stderr = BufReader::new(child.stderr.take().unwrap());
        let port = bound_port(&mut stderr);
        Listener {
            child,
            port,
            stderr,
        }
    }

    /// Waits for the take to end; returns the exit code and everything it printed.
    fn wait(mut self) -> (i32, String) {
        let mut rest = String::new();
        let start = Instant::now();
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(90),
                "listen did not end"
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        std::io::Read::read_to_string(&mut self.stderr, &mut rest).unwrap();
        (status.code().unwrap_or(-1), rest)
    }
}

fn dump(path: &Path) -> String {
    let (code, out, err) = common::run(&["dump", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    out
}

#[test]
fn send_to_listen_reproduces_every_sample_over_udp_and_tcp() {
    let dir = tempfile::tempdir().unwrap();
    for sample in common::all_samples() {
        let ext = sample.extension().unwrap().to_str().unwrap().to_owned();
        let want = dump(&sample);
        for scheme in ["udp", "tcp"] {
            let record = dir.path().join(format!("take.{ext}"));
            let _ = std::fs::remove_file(&record);
            let listener = Listener::start(scheme, &record);
            // UDP is paced (50× real time) so that loopback's socket buffer never overflows;
            // TCP goes as fast as it takes.
            let rate = if scheme == "udp" { "50" } else { "0" };
            let (code, _, err) = common::run(&[
                "send",
                sample.to_str().unwrap(),
                "--to",
                &format!("{scheme}://127.0.0.1:{}", listener.port),
                "--rate",
                rate,
            ]);
            assert_eq!(code, 0, "{}: {err}", sample.display());
            let (code, said) = listener.wait();
            let what = format!("{} over {scheme}", sample.display());
            assert_eq!(code, 0, "{what}: {said}");
            assert!(said.contains("0 late, 0 lost, 0 bad"), "{what}: {said}");
            assert_eq!(dump(&record), want, "{what}");
        }
    }
}

#[test]
fn a_hand_written_vreng_sender_is_taken_with_its_late_lost_and_bad_datagrams() {
    // VREng's vaps (src/servers/vaps/vaps.cpp) as its protocol is described: the header line in
    // one datagram, each frame's mask and value lines in one datagram with the newlines turned
    // into spaces, an empty datagram at the end. Written here without fbaview's own sender.
    let text = std::fs::read_to_string(common::sample("hi.bap")).unwrap();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().unwrap().to_owned();
    let rest: Vec<&str> = lines.collect();
    let frames: Vec<String> = rest
        .chunks(2)
        .map(|pair| format!("{} {}", pair[0].trim_end(), pair[1]))
        .collect();
    assert_eq!(frames.len(), 49);

    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("take.bap");
    let listener = Listener::start("udp", &record);
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.connect(("127.0.0.1", listener.port)).unwrap();
    let send = |d: &str| {
        socket.send(d.as_bytes()).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    };
    send(&header);
    for (i, f) in frames.iter().enumerate() {
        match i {
            // Frame 10 is lost; frame 20 comes after frame 21.
            10 | 20 => {}
            21 => {
                send(f);
                send(&frames[20]);
            }
            // A datagram cut short, and one of garbage.
            30 => {
                send(&f[..f.len() / 2]);
                send("hello, world");
            }
            _ => send(f),
        }
    }
    send("");
    let (code, said) = listener.wait();
    assert_eq!(code, 0, "{said}");
    // 49 frames less the one never sent, the late one and the cut one (each missing from the
    // frame numbers when the next came: 3 lost; the late one is dropped when it comes).
    assert!(
        said.contains("46 frames (bap, 15 fps), 1 late, 3 lost, 2 bad"),
        "{said}"
    );
    // The cut datagram is told with its number (the 31st: the header, 30 frames before it).
    assert!(said.contains("udp://127.0.0.1:0:31"), "{said}");

    // The recording holds the frames taken: the sample's, without frames 10, 20 and 30.
    let recorded = dump(&record);
    let v: serde_json::Value = serde_json::from_str(&recorded).unwrap();
    let numbers: Vec<u64> = v["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(numbers.len(), 49, "the frame grid keeps every number");
    let original: serde_json::Value =
        serde_json::from_str(&dump(&common::sample("hi.bap"))).unwrap();
    // Before the first drop every frame is the sample's (later ones hold values of the frames
    // before them, so they differ where a dropped frame set something).
    for n in 0..10 {
        assert_eq!(v["frames"][n], original["frames"][n], "frame {n}");
    }
    // A lost frame holds the frame before it (mask semantics: nothing new arrived).
    assert_eq!(v["frames"][10]["bap"], original["frames"][9]["bap"]);
    assert_eq!(v["convention"], original["convention"]);
}

#[test]
fn an_fba_stream_over_tcp_is_decoded_as_it_arrives_and_recorded_byte_for_byte() {
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo.fba");
    let dir = tempfile::tempdir().unwrap();
    for (record, exact) in [("take.fba", true), ("take.fap", false)] {
        let record = dir.path().join(record);
        let listener = Listener::start("tcp", &record);
        let (code, _, err) = common::run(&[
            "send",
            demo.to_str().unwrap(),
            "--to",
            &format!("tcp://127.0.0.1:{}", listener.port),
            "--rate",
            "20",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("sent 250 frames"), "{err}");
        let (code, said) = listener.wait();
        assert_eq!(code, 0, "{said}");
        assert!(
            said.contains("250 frames (fba, 25 fps), 0 late, 0 lost, 0 bad"),
            "{said}"
        );
        if exact {
            assert_eq!(
                std::fs::read(&record).unwrap(),
                std::fs::read(&demo).unwrap()
            );
        } else {
            // Decoded and written as a .fap: the face track's values are the stream's.
            let v: serde_json::Value = serde_json::from_str(&dump(&record)).unwrap();
            let d: serde_json::Value = serde_json::from_str(&dump(&demo)).unwrap();
            assert_eq!(v["frames"].as_array().unwrap().len(), 250);
            for n in [0, 100, 249] {
                assert_eq!(v["frames"][n]["fap"], d["frames"][n]["fap"], "frame {n}");
            }
        }
    }
    // A bitstream cut in the middle of a plane and broken: the frames before it are kept.
    let mut broken = std::fs::read(&demo).unwrap();
    let n = broken.len();
    broken.truncate(n / 2);
    let cut = dir.path().join("cut.fba");
    std::fs::write(&cut, &broken).unwrap();
    let record = dir.path().join("cut-take.fba");
    let listener = Listener::start("tcp", &record);
    // Sent by hand (our sender refuses a file that does not decode).
    let mut s = std::net::TcpStream::connect(("127.0.0.1", listener.port)).unwrap();
    std::io::Write::write_all(&mut s, &broken).unwrap();
    drop(s);
    let (code, said) = listener.wait();
    assert_eq!(code, 0, "{said}");
    assert!(said.contains(", 0 late, 0 lost, 1 bad"), "{said}");
    assert!(said.contains("bit offset"), "{said}");
    assert_eq!(std::fs::read(&record).unwrap(), broken);
    // As many frames as the file decoder keeps of the same bytes (`dump` prints them before
    // its error).
    let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(["dump", "--json"])
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let kept = serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["frames"]
        .as_array()
        .unwrap()
        .len();
    assert!(kept > 50);
    assert!(said.contains(&format!("{kept} frames (fba")), "{said}");
}

/// `fbaview serve --vreng 0 --sessions N` in the background, and its port.
fn vaps_server(dir: &Path, sessions: usize) -> (Child, u16) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(["serve", "--vreng", "0", "--host", "127.0.0.1", "--sessions"])
        .arg(sessions.to_string())
        .arg("--dir")
        .arg(dir)
        .stderr(Stdio::piped())
        .spawn()
        .expect("run fbaview serve");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let port = bound_port(&mut stderr);
    // Keep reading its stderr so that it never blocks on a full pipe.
    std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut rest);
    });
    (child, port)
}

/// The content lines of a sample (no comments, no blanks), trimmed.
fn content_lines(name: &str) -> Vec<String> {
    std::fs::read_to_string(common::sample(name))
        .unwrap()
        .lines()
        .map(|l| l.trim().to_owned())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect()
}

#[test]
fn vreng_sessions_play_between_our_client_our_server_and_hand_written_peers() {
    let samples = common::sample("");
    let dir = tempfile::tempdir().unwrap();
    let tokens = |s: &str| s.split_whitespace().map(str::to_owned).collect::<Vec<_>>();

    // 1. Our client (listen vreng://) against our server (serve --vreng).
    let (mut server, port) = vaps_server(&samples, 1);
    let record = dir.path().join("show.bap");
    let (code, out, err) = common::run(&[
        "listen",
        &format!("vreng://127.0.0.1:{port}/show.bap?rate=100"),
        "--record",
        record.to_str().unwrap(),
        "--headless",
        "--duration",
        "30",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        err.contains("10 frames (bap, 10 fps), 0 late, 0 lost, 0 bad"),
        "{err}"
    );
    assert_eq!(dump(&record), dump(&common::sample("show.bap")));
    assert!(server.wait().unwrap().success());

    // 2. Our server against a client written here from the protocol: bind a UDP port, ask for
    // the file over TCP, take datagrams until an empty one.
    let (mut server, port) = vaps_server(&samples, 1);
    let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    udp.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut control = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    let udp_port = udp.local_addr().unwrap().port();
    std::io::Write::write_all(
        &mut control,
        format!("setup p={udp_port} r=50 f=show.bap").as_bytes(),
    )
    .unwrap();
    let mut datagrams = Vec::new();
    let mut buf = [0u8; 65536];
    loop {
        let (n, _) = udp.recv_from(&mut buf).expect("a datagram within 10 s");
        if n == 0 {
            break;
        }
        datagrams.push(String::from_utf8_lossy(&buf[..n]).into_owned());
    }
    std::io::Write::write_all(&mut control, b"teardown").unwrap();
    drop(control);
    let lines = content_lines("show.bap");
    assert_eq!(
        datagrams.len(),
        1 + (lines.len() - 1) / 2,
        "header + one per frame"
    );
    assert_eq!(tokens(&datagrams[0]), tokens(&lines[0]), "the header");
    for (d, pair) in datagrams[1..].iter().zip(lines[1..].chunks(2)) {
        assert_eq!(tokens(d), tokens(&format!("{} {}", pair[0], pair[1])));
    }
    assert!(server.wait().unwrap().success());

    // 3. Our client against a vaps-like server written here: it reads the setup command, and
    // plays hi.bap to the port it names as vaps does (newlines turned into spaces).
    let control = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = control.local_addr().unwrap().port();
    let lines = content_lines("hi.bap");
    let fake = std::thread::spawn(move || {
        let (mut s, peer) = control.accept().unwrap();
        let mut command = [0u8; 1024];
        let n = std::io::Read::read(&mut s, &mut command).unwrap();
        let command = String::from_utf8_lossy(&command[..n]).into_owned();
        let p: u16 = command
            .split_whitespace()
            .find_map(|w| w.strip_prefix("p="))
            .and_then(|p| p.parse().ok())
            .unwrap();
        assert!(
            command.starts_with("setup ") && command.contains("f=hi.bap"),
            "{command}"
        );
        let out = UdpSocket::bind("127.0.0.1:0").unwrap();
        let to = (peer.ip(), p);
        out.send_to(format!("{} ", lines[0]).as_bytes(), to)
            .unwrap();
        for pair in lines[1..].chunks(2) {
            out.send_to(format!("{} {} ", pair[0], pair[1]).as_bytes(), to)
                .unwrap();
            std::thread::sleep(Duration::from_millis(2));
        }
        out.send_to(&[], to).unwrap();
        command
    });
    let record = dir.path().join("hi.bap");
    let (code, out, err) = common::run(&[
        "listen",
        &format!("vreng://127.0.0.1:{port}/hi.bap"),
        "--record",
        record.to_str().unwrap(),
        "--headless",
        "--duration",
        "30",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let command = fake.join().unwrap();
    assert!(command.contains("r=1000"), "{command}");
    assert!(
        err.contains("49 frames (bap, 15 fps), 0 late, 0 lost, 0 bad"),
        "{err}"
    );
    assert_eq!(dump(&record), dump(&common::sample("hi.bap")));
}

#[test]
fn the_vreng_server_plays_nothing_outside_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(common::sample("show.bap"), dir.path().join("show.bap")).unwrap();
    let (mut server, port) = vaps_server(dir.path(), 1);
    let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    udp.set_read_timeout(Some(Duration::from_millis(700)))
        .unwrap();
    let mut control = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    let udp_port = udp.local_addr().unwrap().port();
    for file in ["../show.bap", "/etc/passwd"] {
        std::io::Write::write_all(
            &mut control,
            format!("setup p={udp_port} r=50 f={file}").as_bytes(),
        )
        .unwrap();
        let mut buf = [0u8; 1024];
        assert!(udp.recv_from(&mut buf).is_err(), "{file} was played");
    }
    std::io::Write::write_all(&mut control, b"teardown").unwrap();
    drop(control);
    assert!(server.wait().unwrap().success());
}

/// A `send(Message)` call of Greta's `SimpleCom` service in Thrift's binary protocol, written
/// here from `ThriftGreta.thrift` (isir/greta tools/ThriftGreta), as Greta's `APSender` fills it:
/// one `ThriftAnimParam {mask, value}` per parameter ordinal (0 is none), and the frame number.
fn greta_send(seq: i32, kind: &str, frames: &[(i32, Vec<Option<i32>>)]) -> Vec<u8> {
    let mut b = Vec::new();
    let string = |b: &mut Vec<u8>, s: &str| {
        b.extend_from_slice(&(s.len() as i32).to_be_bytes());
        b.extend_from_slice(s.as_bytes());
    };
    b.extend_from_slice(&0x8001_0001u32.to_be_bytes()); // VERSION_1 | CALL
    string(&mut b, "send");
    b.extend_from_slice(&seq.to_be_bytes());
    b.extend_from_slice(&[12, 0, 1]); // 1: Message m
    b.extend_from_slice(&[11, 0, 1]); // 1: string type
    string(&mut b, kind);
    b.extend_from_slice(&[11, 0, 2]); // 2: string id
    string(&mut b, "test-request");
    b.extend_from_slice(&[10, 0, 3]); // 3: i64 time
    b.extend_from_slice(&0i64.to_be_bytes());
    b.extend_from_slice(&[15, 0, 4, 12]); // 4: list<ThriftAnimParamFrame>
    b.extend_from_slice(&(frames.len() as i32).to_be_bytes());
    for (number, params) in frames {
        b.extend_from_slice(&[15, 0, 1, 12]); // 1: list<ThriftAnimParam>
        b.extend_from_slice(&(params.len() as i32).to_be_bytes());
        for p in params {
            b.extend_from_slice(&[2, 0, 1, u8::from(p.is_some())]); // 1: bool mask
            b.extend_from_slice(&[8, 0, 2]); // 2: i32 value
            b.extend_from_slice(&p.unwrap_or(0).to_be_bytes());
            b.push(0);
        }
        b.extend_from_slice(&[8, 0, 2]); // 2: i32 frameNumber
        b.extend_from_slice(&number.to_be_bytes());
        b.push(0);
    }
    b.push(0); // end of Message
    b.push(0); // end of the arguments
    b
}

#[test]
fn a_greta_shaped_thrift_client_sends_fap_frames_that_arrive_as_the_same_frames() {
    // The frames of xface_anger.fap as Greta's FAPFrame holds them: 69 ordinals, 0 unused.
    let lines = content_lines("xface_anger.fap");
    let frames: Vec<(i32, Vec<Option<i32>>)> = lines[1..]
        .chunks(2)
        .map(|pair| {
            let mask: Vec<bool> = pair[0].split_whitespace().map(|t| t == "1").collect();
            let mut values = pair[1].split_whitespace();
            let number: i32 = values.next().unwrap().parse().unwrap();
            let mut params = vec![None; 69];
            for (i, on) in mask.iter().enumerate() {
                if *on {
                    params[i + 1] = Some(values.next().unwrap().parse().unwrap());
                }
            }
            (number, params)
        })
        .collect();
    let original: serde_json::Value =
        serde_json::from_str(&dump(&common::sample("xface_anger.fap"))).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for framed in [false, true] {
        let record = dir.path().join(format!("greta-{framed}.fap"));
        let listener = Listener::start_for("greta", &record, "20");
        let port = listener.port;
        let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        // Ten frames a call, as Greta sends its frame lists; each call is answered.
        for (seq, batch) in frames.chunks(10).enumerate() {
            let call = greta_send(seq as i32, "FAPFrames", batch);
            let wire = if framed {
                [&(call.len() as u32).to_be_bytes()[..], &call].concat()
            } else {
                call
            };
            std::io::Write::write_all(&mut s, &wire).unwrap();
            let mut head = [0u8; 4];
            std::io::Read::read_exact(&mut s, &mut head).unwrap();
            let reply_version = if framed {
                let mut v = [0u8; 4];
                std::io::Read::read_exact(&mut s, &mut v).unwrap();
                v
            } else {
                head
            };
            assert_eq!(reply_version, [0x80, 0x01, 0, 2], "a REPLY");
            // The rest of the reply: the name, the sequence id, an empty result.
            let mut rest = [0u8; 4 + 4 + 4 + 1];
            std::io::Read::read_exact(&mut s, &mut rest).unwrap();
            assert_eq!(&rest[4..8], b"send");
            assert_eq!(
                i32::from_be_bytes(rest[8..12].try_into().unwrap()),
                seq as i32
            );
        }
        drop(s);
        let (code, said) = listener.wait();
        assert_eq!(code, 0, "{said}");
        assert!(
            said.contains("108 frames (fap, 25 fps), 0 late, 0 lost, 0 bad"),
            "{said}"
        );
        let got: serde_json::Value = serde_json::from_str(&dump(&record)).unwrap();
        let (a, b) = (
            got["frames"].as_array().unwrap(),
            original["frames"].as_array().unwrap(),
        );
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x["fap"], y["fap"], "frame {}", y["frame"]);
        }
    }
}
