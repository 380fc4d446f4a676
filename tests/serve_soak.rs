//! A soak of `kinshape serve` (issue #36): the real binary under 16 clients
//! sending random valid and invalid requests, disconnecting mid-answer and
//! superseding their own designs, for a set time. It ends with the server
//! alive, its peak memory within the documented bound, and a final design
//! equal to the command line's on the same problem.
//!
//! The short soak runs with the tests (15 s). The full one:
//!
//! ```text
//! KINSHAPE_SOAK_SECONDS=600 cargo test --release --test serve_soak -- --ignored --nocapture
//! ```

mod common;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::http::{cli_design_shape, events, long_recover, parse_reply, Reply, RECOVER};
use serde_json::{json, Value};

/// The documented bound on the server's memory (docs/designer-api.md), bytes.
const MEMORY_BOUND: u64 = 1 << 30;
const CLIENTS: usize = 16;

/// The server as a child process, its address and token.
struct Served {
    child: Child,
    addr: SocketAddr,
    token: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn launch() -> Served {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["serve", "--port", "0", "--max-solves", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut first = String::new();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    stdout.read_line(&mut first).unwrap();
    // The rest of what it prints is read (and dropped) as it comes.
    std::thread::spawn(move || std::io::copy(&mut stdout, &mut std::io::sink()));
    // "kinshape designer: http://127.0.0.1:PORT/?token=TOKEN"
    let url = first.trim().rsplit(' ').next().unwrap().to_string();
    let rest = url.strip_prefix("http://").unwrap();
    let (host, token) = rest.split_once("/?token=").unwrap();
    Served {
        addr: host.parse().unwrap(),
        token: token.to_string(),
        child,
    }
}

/// The server's resident memory now and at its peak, bytes (Linux).
fn memory(pid: u32) -> (u64, u64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next()?.parse::<u64>().ok())
            .map_or(0, |kb| kb * 1024)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// One client's view of the server.
struct Client {
    addr: SocketAddr,
    token: String,
    id: String,
    edit: u64,
    rng: Rng,
}

impl Client {
    fn connect(&self) -> TcpStream {
        let s = TcpStream::connect(self.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
        s
    }

    fn head(&self, path: &str, extra: &str) -> String {
        format!(
            "POST {path} HTTP/1.1\r\nHost: {}\r\nX-Kinshape-Token: {}{extra}\r\nConnection: close\r\n",
            self.addr, self.token
        )
    }

    /// Send `bytes` and read the whole answer (None: closed without one).
    fn exchange(&self, bytes: &[u8]) -> Option<Reply> {
        let mut s = self.connect();
        let _ = s.write_all(bytes);
        let mut raw = Vec::new();
        let _ = s.read_to_end(&mut raw);
        raw.windows(4)
            .any(|w| w == b"\r\n\r\n")
            .then(|| parse_reply(&raw))
    }

    /// A whole POST of `body`, its length given.
    fn request(&self, path: &str, extra: &str, body: &str) -> String {
        let head = self.head(path, &format!("{extra}\r\nContent-Length: {}", body.len()));
        format!("{head}\r\n{body}")
    }

    /// Send a whole request and keep the connection open, its answer unread.
    fn send(&self, path: &str, extra: &str, body: &str) -> TcpStream {
        let mut s = self.connect();
        s.write_all(self.request(path, extra, body).as_bytes())
            .unwrap();
        s
    }

    fn post(&self, path: &str, extra: &str, body: &str) -> Option<Reply> {
        self.exchange(self.request(path, extra, body).as_bytes())
    }

    fn design_headers(&mut self) -> String {
        self.edit += 1;
        format!(
            "\r\nX-Kinshape-Client: {}\r\nX-Kinshape-Edit: {}",
            self.id, self.edit
        )
    }
}

/// recover_ks2 with one target point moved by `dx` and `iterations` iterations.
fn edited(dx: f64, iterations: usize) -> String {
    let mut v: Value = serde_json::from_str(RECOVER).unwrap();
    v["design"]["solver"]["max_iterations"] = iterations.into();
    v["design"]["solver"]["stagnation"] = json!({"steps": 2, "relative_decrease": 1e-2});
    v["start"]["theta"] = json!(4.9 + dx);
    v.to_string()
}

/// The statuses the actions saw, by name, and the check that each was allowed.
struct Tally<'a>(&'a mut BTreeMap<String, usize>);

impl Tally<'_> {
    /// Count `status` under `name` (None: closed without an answer, or never read).
    fn note(&mut self, name: &str, status: Option<u16>) -> Option<u16> {
        let key = format!(
            "{name} {}",
            status.map_or("closed".into(), |s| s.to_string())
        );
        *self.0.entry(key).or_default() += 1;
        status
    }

    /// Count `status` and require an answer with one of the `allowed` statuses.
    fn expect(&mut self, name: &str, status: Option<u16>, allowed: &[u16]) {
        let got = self.note(name, status);
        assert!(
            got.is_some_and(|s| allowed.contains(&s)),
            "{name}: status {got:?}, expected one of {allowed:?}"
        );
    }
}

/// One random action; the statuses it saw, by name.
fn act(c: &mut Client, tally: &mut BTreeMap<String, usize>) {
    let t = &mut Tally(tally);
    match c.rng.below(14) {
        0..=2 => stream_design(c, t),
        3 => supersede_design(c, t),
        4 => abandon_design(c, t),
        5 => simulate(c, t),
        6 => export(c, t),
        7 => bad_input(c, t),
        8 => wrong_token_or_host(c, t),
        9 => huge_length(c, t),
        10 => non_ascii_client(c, t),
        11 => unfinished_request(c, t),
        12 => unread_answer(c, t),
        _ => page(c, t),
    }
}

/// A short design streamed to its end: a result, or cancelled.
fn stream_design(c: &mut Client, t: &mut Tally) {
    let dx = c.rng.below(100) as f64 * 1e-3;
    let extra = c.design_headers() + "\r\nAccept: text/event-stream";
    let body = edited(dx, 3 + c.rng.below(6) as usize);
    let r = c.post("/api/design", &extra, &body);
    t.expect(
        "design (stream)",
        r.as_ref().map(|r| r.status),
        &[200, 409, 503],
    );
    if let Some(r) = r.filter(|r| r.status == 200) {
        let last = events(&r.body).pop().map(|e| e.0);
        assert!(
            matches!(last.as_deref(), Some("result" | "cancelled")),
            "{last:?}"
        );
    }
}

/// Supersede: a long stream, then a newer edit of the same client.
fn supersede_design(c: &mut Client, t: &mut Tally) {
    let extra = c.design_headers() + "\r\nAccept: text/event-stream";
    let mut older = c.send("/api/design", &extra, &long_recover(300));
    std::thread::sleep(Duration::from_millis(50 + c.rng.below(300)));
    let extra = c.design_headers();
    let newer = c.post("/api/design", &extra, &edited(0.01, 3));
    t.expect(
        "design (superseding)",
        newer.as_ref().map(|r| r.status),
        &[200, 409, 503],
    );
    let mut raw = Vec::new();
    let _ = older.read_to_end(&mut raw);
}

/// Disconnect mid-design.
fn abandon_design(c: &mut Client, t: &mut Tally) {
    let extra = c.design_headers();
    let _s = c.send("/api/design", &extra, &long_recover(300));
    std::thread::sleep(Duration::from_millis(c.rng.below(500)));
    t.note("design (abandoned)", None);
}

fn simulate(c: &mut Client, t: &mut Tally) {
    let mut v: Value = serde_json::from_str(RECOVER).unwrap();
    v.as_object_mut().unwrap().remove("design");
    let r = c.post("/api/simulate", "", &v.to_string());
    t.expect("simulate", r.map(|r| r.status), &[200, 503]);
}

fn export(c: &mut Client, t: &mut Tally) {
    let format = ["dxf", "svg", "stl", "csv"][c.rng.below(4) as usize];
    let shape =
        json!({"formula": "0.05*exp(0.1*sin(theta))", "from": 0.0, "to": std::f64::consts::TAU});
    let body = json!({"shape": shape, "format": format});
    let r = c.post("/api/export", "", &body.to_string());
    t.expect("export", r.map(|r| r.status), &[200, 503]);
}

fn bad_input(c: &mut Client, t: &mut Tally) {
    let bad = [
        "{\"name\": ",
        &RECOVER.replace("\"r_max\": 0.4", "\"r_max\": 1e308"),
        &RECOVER.replace("\"knots\": 16", "\"knots\": 1000000"),
        &RECOVER.replace("\"fv\": 120.0", "\"fv\": \"oops(\""),
    ][c.rng.below(4) as usize]
        .to_string();
    let extra = c.design_headers();
    let r = c.post("/api/design", &extra, &bad);
    t.expect("bad input", r.map(|r| r.status), &[400]);
}

fn wrong_token_or_host(c: &mut Client, t: &mut Tally) {
    let wrong = format!(
        "POST /api/design HTTP/1.1\r\nHost: {}\r\nX-Kinshape-Token: nope\r\nContent-Length: 2\r\n\r\n{{}}",
        c.addr
    );
    let foreign = "POST /api/design HTTP/1.1\r\nHost: evil.example\r\nContent-Length: 2\r\n\r\n{}"
        .to_string();
    let (name, bytes, status) = if c.rng.below(2) == 0 {
        ("wrong token", wrong, 401)
    } else {
        ("foreign host", foreign, 403)
    };
    t.expect(
        name,
        c.exchange(bytes.as_bytes()).map(|r| r.status),
        &[status],
    );
}

fn huge_length(c: &mut Client, t: &mut Tally) {
    let head = c.head("/api/design", "\r\nContent-Length: 1000000000000");
    let got = c.exchange(format!("{head}\r\n").as_bytes());
    t.expect("huge length", got.map(|r| r.status), &[413]);
}

fn non_ascii_client(c: &mut Client, t: &mut Tally) {
    let mut bytes = c.head("/api/design", "\r\nContent-Length: 2").into_bytes();
    bytes.extend_from_slice(b"X-Kinshape-Client: t\xff\r\n\r\n{}");
    t.expect(
        "non-ASCII client",
        c.exchange(&bytes).map(|r| r.status),
        &[400],
    );
}

/// A head or a body left unfinished, then dropped.
fn unfinished_request(c: &mut Client, t: &mut Tally) {
    let mut s = c.connect();
    let part = if c.rng.below(2) == 0 {
        format!("GET / HTTP/1.1\r\nHost: {}\r\nX-Slow:", c.addr)
    } else {
        c.head("/api/simulate", "\r\nContent-Length: 9000") + "\r\n{\"name\""
    };
    s.write_all(part.as_bytes()).unwrap();
    std::thread::sleep(Duration::from_millis(c.rng.below(1500)));
    t.note("unfinished request", None);
}

/// A simulation whose answer is never read, dropped after a while.
fn unread_answer(c: &mut Client, t: &mut Tally) {
    let mut v: Value = serde_json::from_str(RECOVER).unwrap();
    v.as_object_mut().unwrap().remove("design");
    v["output_rate"] = json!(1.0e5 / 0.8);
    let _s = c.send("/api/simulate", "", &v.to_string());
    std::thread::sleep(Duration::from_millis(500 + c.rng.below(1500)));
    t.note("unread answer", None);
}

fn page(c: &mut Client, t: &mut Tally) {
    let page = format!(
        "GET / HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n\r\n",
        c.addr
    );
    t.expect(
        "page",
        c.exchange(page.as_bytes()).map(|r| r.status),
        &[200],
    );
}

fn soak(seconds: u64) {
    let served = launch();
    let pid = served.child.id();
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let tally = Arc::new(Mutex::new(BTreeMap::<String, usize>::new()));
    let peak_seen = Arc::new(Mutex::new(0u64));
    std::thread::scope(|scope| {
        scope.spawn(|| {
            while Instant::now() < deadline {
                let (now, _) = memory(pid);
                let mut peak = peak_seen.lock().unwrap();
                *peak = (*peak).max(now);
                drop(peak);
                std::thread::sleep(Duration::from_millis(200));
            }
        });
        for i in 0..CLIENTS {
            let (tally, token, addr) = (Arc::clone(&tally), served.token.clone(), served.addr);
            scope.spawn(move || {
                let mut c = Client {
                    addr,
                    token,
                    id: format!("soak{i}"),
                    edit: 0,
                    rng: Rng(0x9e37_79b9_7f4a_7c15 ^ ((i as u64 + 1) * 0x1234_5678)),
                };
                let mut own = BTreeMap::new();
                while Instant::now() < deadline {
                    act(&mut c, &mut own);
                }
                let mut all = tally.lock().unwrap();
                for (k, n) in own {
                    *all.entry(k).or_default() += n;
                }
            });
        }
    });
    // Alive, within its bound, and designing as the command line does.
    let mut served = served;
    assert!(
        served.child.try_wait().unwrap().is_none(),
        "the server exited"
    );
    let (rss, hwm) = memory(pid);
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, |d| d.count());
    let final_client = Client {
        addr: served.addr,
        token: served.token.clone(),
        id: "final".into(),
        edit: 0,
        rng: Rng(1),
    };
    let page = final_client
        .post("/api/design", "", RECOVER)
        .expect("an answer");
    assert_eq!(page.status, 200, "{}", String::from_utf8_lossy(&page.body));
    let cli = cli_design_shape(RECOVER, "soak");
    let served_shape = &page.json()["shape"];
    assert_eq!(cli["definition"], served_shape["definition"]);
    assert_eq!(cli["samples"], served_shape["samples"]);
    let requests: usize = tally.lock().unwrap().values().sum();
    println!("soak of {seconds} s, {CLIENTS} clients, {requests} requests:");
    for (k, n) in tally.lock().unwrap().iter() {
        println!("  {k}: {n}");
    }
    let peak = (*peak_seen.lock().unwrap()).max(hwm);
    println!(
        "server at the end: {:.0} MB resident, peak {:.0} MB (bound {:.0} MB), {fds} descriptors open",
        rss as f64 / 1e6,
        peak as f64 / 1e6,
        MEMORY_BOUND as f64 / 1e6
    );
    assert!(peak < MEMORY_BOUND, "peak {peak} bytes");
    assert!(
        served.child.try_wait().unwrap().is_none(),
        "the server exited"
    );
}

#[test]
fn a_short_soak_leaves_the_server_alive_within_its_memory_and_right() {
    soak(15);
}

#[test]
#[ignore = "ten minutes: KINSHAPE_SOAK_SECONDS=600 cargo test --release --test serve_soak -- --ignored"]
fn the_full_soak() {
    let seconds = std::env::var("KINSHAPE_SOAK_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600);
    soak(seconds);
}
