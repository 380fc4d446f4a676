//! A raw HTTP/1.1 client for the tests of `kinshape serve`: requests as
//! bytes on a socket, replies parsed (chunked bodies decoded), event streams
//! split into events.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use kinshape::serve::{Config, Server};
use serde_json::Value;

/// The shipped recover_ks2 problem.
pub const RECOVER: &str = include_str!("../../problems/bench_recover_ks2.json");

pub fn server(config: impl FnOnce(&mut Config)) -> Server {
    let mut c = Config::at("127.0.0.1:0".parse().unwrap());
    config(&mut c);
    Server::start(c).unwrap()
}

pub struct Reply {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!("{e}: {}", String::from_utf8_lossy(&self.body));
        })
    }
}

/// A request as raw HTTP/1.1 (Connection: close), its reply with a chunked body decoded.
pub fn request(addr: SocketAddr, head: &str, body: &[u8]) -> Reply {
    let mut stream = TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(120)))
        .unwrap();
    let text = format!(
        "{head}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(text.as_bytes()).unwrap();
    // The server may answer (413) before reading all of a large body.
    let _ = stream.write_all(body);
    let mut raw = Vec::new();
    let _ = stream.read_to_end(&mut raw);
    parse_reply(&raw)
}

pub fn parse_reply(raw: &[u8]) -> Reply {
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a reply head");
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let mut lines = head.lines();
    let status = lines
        .next()
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let mut body = raw[split + 4..].to_vec();
    let chunked = headers
        .iter()
        .any(|(k, v)| k.eq_ignore_ascii_case("transfer-encoding") && v.contains("chunked"));
    if chunked {
        body = dechunk(&body);
    }
    Reply {
        status,
        headers,
        body,
    }
}

pub fn dechunk(mut data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let Some(end) = data.windows(2).position(|w| w == b"\r\n") else {
            return out;
        };
        let size =
            usize::from_str_radix(std::str::from_utf8(&data[..end]).unwrap().trim(), 16).unwrap();
        if size == 0 {
            return out;
        }
        out.extend_from_slice(&data[end + 2..end + 2 + size]);
        data = &data[end + 2 + size + 2..];
    }
}

pub fn post(s: &Server, path: &str, extra: &str, body: &str) -> Reply {
    let head = format!(
        "POST {path} HTTP/1.1\r\nHost: {}\r\nX-Kinshape-Token: {}{extra}",
        s.addr(),
        s.token()
    );
    request(s.addr(), &head, body.as_bytes())
}

/// The events of a stream: (event, data).
pub fn events(body: &[u8]) -> Vec<(String, Value)> {
    String::from_utf8_lossy(body)
        .split("\n\n")
        .filter(|b| !b.trim().is_empty())
        .map(|block| {
            let mut event = String::new();
            let mut data = Value::Null;
            for line in block.lines() {
                if let Some(e) = line.strip_prefix("event: ") {
                    event = e.to_string();
                } else if let Some(d) = line.strip_prefix("data: ") {
                    data = serde_json::from_str(d).unwrap();
                }
            }
            (event, data)
        })
        .collect()
}

/// recover_ks2 with the solver told to run `iterations` iterations (no RMS stop).
pub fn long_recover(iterations: usize) -> String {
    let mut v: Value = serde_json::from_str(RECOVER).unwrap();
    // A step cap far below the distance to the answer: every one of the
    // iterations runs (a solve that converges would end before the test
    // can cancel it, however fast the machine).
    v["design"]["solver"] = serde_json::json!({
        "rms_tolerance": 0.0,
        "max_iterations": iterations,
        "max_step": 1e-4,
    });
    v.to_string()
}

/// Read one event stream's reply until its end, from a raw socket.
pub fn stream_in_thread(
    addr: SocketAddr,
    token: String,
    client: &str,
    body: String,
) -> std::thread::JoinHandle<Vec<(String, Value)>> {
    let client = client.to_string();
    std::thread::spawn(move || {
        let head = format!(
            "POST /api/design HTTP/1.1\r\nHost: {addr}\r\nX-Kinshape-Token: {token}\r\nX-Kinshape-Client: {client}\r\nAccept: text/event-stream"
        );
        events(&request(addr, &head, body.as_bytes()).body)
    })
}

/// The shape.json `kinshape design` writes for `problem` (in a scratch
/// folder named after `tag`).
pub fn cli_design_shape(problem: &str, tag: &str) -> Value {
    let dir = std::env::temp_dir().join(format!("kinshape-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("problem.json"), problem).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["design", "problem.json", "-o", "out", "--json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let shape = std::fs::read_to_string(dir.join("out/shape.json")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    serde_json::from_str(&shape).unwrap()
}
