//! `kinshape serve` under attack (issue #36), each case against a real
//! server over TCP: declared lengths it must not allocate, bodies and heads
//! that never come, heads and chunk lines without end, idle connections,
//! clients that stop reading, 500 hostile connections at once beside a
//! legitimate design, designs stopped inside their simulation (superseded,
//! abandoned), bad headers and inputs, and the command line's --bind. After
//! each, the server still answers.

mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use common::http::{events, long_recover, parse_reply, post, request, server, Reply, RECOVER};
use kinshape::serve::Server;
use serde_json::{json, Value};

/// A socket to the server that gives up reading after `secs`.
fn connect(addr: SocketAddr, secs: u64) -> TcpStream {
    let stream = TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(secs)))
        .unwrap();
    stream
}

/// Everything the server sends until it closes (or the read times out),
/// parsed if it is a reply.
fn reply_of(stream: &mut TcpStream) -> Option<Reply> {
    let mut raw = Vec::new();
    let _ = stream.read_to_end(&mut raw);
    raw.windows(4)
        .any(|w| w == b"\r\n\r\n")
        .then(|| parse_reply(&raw))
}

/// Whether the server has closed this connection (EOF or reset, not a timeout).
fn closed(stream: &mut TcpStream) -> bool {
    let mut byte = [0u8; 1];
    loop {
        match stream.read(&mut byte) {
            Ok(0) => return true,
            Ok(_) => continue, // a reply before the close
            Err(e) => {
                return !matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                )
            }
        }
    }
}

/// The server answers a page and a design.
fn assert_alive(s: &Server) {
    let page = request(
        s.addr(),
        &format!("GET / HTTP/1.1\r\nHost: {}", s.addr()),
        b"",
    );
    assert_eq!(page.status, 200);
    let designed = post(s, "/api/design", "", &long_recover(1));
    assert_eq!(designed.status, 200, "{}", designed.json());
}

fn api_head(s: &Server, path: &str, extra: &str) -> String {
    format!(
        "POST {path} HTTP/1.1\r\nHost: {}\r\nX-Kinshape-Token: {}{extra}\r\n",
        s.addr(),
        s.token()
    )
}

#[test]
fn huge_declared_lengths_are_answered_and_never_allocated() {
    let s = server(|_| {});
    let addr = s.addr();
    for round in 0..100 {
        // With the token: refused on its declared length, before a byte is read.
        let mut with_token = connect(addr, 10);
        let head = api_head(&s, "/api/design", "\r\nContent-Length: 1000000000000");
        with_token
            .write_all(format!("{head}\r\n").as_bytes())
            .unwrap();
        let r = reply_of(&mut with_token).expect("an answer");
        assert_eq!(r.status, 413, "round {round}");
        // No Host: refused before anything else.
        let mut no_host = connect(addr, 10);
        no_host
            .write_all(b"POST /api/design HTTP/1.1\r\nContent-Length: 1000000000000\r\n\r\n")
            .unwrap();
        assert_eq!(reply_of(&mut no_host).expect("an answer").status, 403);
        // 2^64 - 1 on a page: no length at all, the head is bad (hyper's 400).
        let mut max = connect(addr, 10);
        let page = format!(
            "GET / HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 18446744073709551615\r\n\r\n"
        );
        max.write_all(page.as_bytes()).unwrap();
        // hyper refuses the head itself (431: its length does not fit).
        let status = reply_of(&mut max).expect("an answer").status;
        assert!(status == 400 || status == 431, "{status}");
    }
    assert_alive(&s);
}

#[test]
fn bodies_that_never_come_are_answered_and_let_go() {
    let s = server(|c| c.body_timeout = Duration::from_millis(300));
    let addr = s.addr();
    // 100 at once without the token: 401 from the head alone, then closed.
    let mut waiting: Vec<TcpStream> = (0..100)
        .map(|_| {
            let mut c = connect(addr, 10);
            let head = format!(
                "POST /api/simulate HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 5000\r\n\r\n"
            );
            c.write_all(head.as_bytes()).unwrap();
            c
        })
        .collect();
    for c in &mut waiting {
        assert_eq!(reply_of(c).expect("an answer").status, 401);
    }
    // With the token: 408 once the body's time is up, for every one of 80.
    let clock = Instant::now();
    let mut slow: Vec<TcpStream> = (0..80)
        .map(|_| {
            let mut c = connect(addr, 10);
            let head = api_head(&s, "/api/simulate", "\r\nContent-Length: 5000");
            c.write_all(format!("{head}\r\n{{\"name\"").as_bytes())
                .unwrap();
            c
        })
        .collect();
    for c in &mut slow {
        let r = reply_of(c).expect("an answer");
        assert_eq!(r.status, 408);
        assert!(r.json()["error"].as_str().unwrap().contains("0.3 s"));
    }
    assert!(clock.elapsed() < Duration::from_secs(10));
    assert_alive(&s);
}

#[test]
fn heads_and_chunk_lines_without_end_are_cut_off() {
    let s = server(|c| c.body_timeout = Duration::from_millis(500));
    let addr = s.addr();
    // A header line of 8 MiB: 431 once the head passes 16 KiB; the rest is never read.
    let mut long_head = connect(addr, 10);
    long_head
        .write_all(format!("GET / HTTP/1.1\r\nHost: {addr}\r\nX-Long: ").as_bytes())
        .unwrap();
    let filler = vec![b'a'; 64 << 10];
    for _ in 0..128 {
        if long_head.write_all(&filler).is_err() {
            break; // the server has answered and closed
        }
    }
    assert_eq!(reply_of(&mut long_head).expect("an answer").status, 431);
    // A chunk-size line of 8 MiB of zeros: cut off by the body's time limit
    // or refused as a bad chunk, never buffered.
    let mut chunked = connect(addr, 10);
    let head = api_head(&s, "/api/simulate", "\r\nTransfer-Encoding: chunked");
    chunked.write_all(format!("{head}\r\n").as_bytes()).unwrap();
    let zeros = vec![b'0'; 64 << 10];
    for _ in 0..128 {
        if chunked.write_all(&zeros).is_err() {
            break;
        }
    }
    let status = reply_of(&mut chunked).map_or(0, |r| r.status);
    assert!(
        status == 0 || status == 400 || status == 408,
        "status {status}"
    );
    // A chunked body past the cap: 413 at the chunk that passes it.
    let mut big = connect(addr, 10);
    big.write_all(format!("{head}\r\n").as_bytes()).unwrap();
    let chunk = format!("{:x}\r\n{}\r\n", 1 << 20, "x".repeat(1 << 20));
    for _ in 0..3 {
        if big.write_all(chunk.as_bytes()).is_err() {
            break;
        }
    }
    assert_eq!(reply_of(&mut big).expect("an answer").status, 413);
    assert_alive(&s);
}

#[test]
fn idle_and_half_sent_connections_are_closed() {
    let s = server(|c| c.header_timeout = Duration::from_millis(300));
    let addr = s.addr();
    let mut idle: Vec<TcpStream> = (0..50).map(|_| connect(addr, 5)).collect();
    let mut partial: Vec<TcpStream> = (0..50)
        .map(|_| {
            let mut c = connect(addr, 5);
            c.write_all(b"GET / HTTP/1.1\r\nHost: ").unwrap();
            c
        })
        .collect();
    // A kept-alive connection after its answer, too.
    let mut kept = connect(addr, 5);
    kept.write_all(format!("GET /style.css HTTP/1.1\r\nHost: {addr}\r\n\r\n").as_bytes())
        .unwrap();
    let clock = Instant::now();
    for c in idle.iter_mut().chain(partial.iter_mut()) {
        assert!(closed(c), "a connection still open");
    }
    assert!(closed(&mut kept));
    assert!(
        clock.elapsed() < Duration::from_secs(4),
        "{:?}",
        clock.elapsed()
    );
    assert_alive(&s);
}

#[test]
fn connections_past_the_cap_wait_their_turn_and_the_server_goes_on() {
    let s = server(|c| {
        c.max_connections = 20;
        c.header_timeout = Duration::from_millis(500);
    });
    assert_eq!(s.connections(), 20);
    let addr = s.addr();
    // Twice the cap, idle: the kernel queues those past it.
    let _idle: Vec<TcpStream> = (0..40).map(|_| connect(addr, 10)).collect();
    let clock = Instant::now();
    let page = request(addr, &format!("GET / HTTP/1.1\r\nHost: {addr}"), b"");
    assert_eq!(page.status, 200);
    // Answered once the idle ones ahead of it have timed out (two rounds).
    assert!(
        clock.elapsed() < Duration::from_secs(5),
        "{:?}",
        clock.elapsed()
    );
    assert_alive(&s);
}

#[test]
fn a_server_whose_output_was_closed_goes_on_serving() {
    // A free port, then the server with its stdout closed before it prints.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["serve", "--port", &port.to_string()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let clock = Instant::now();
    while TcpStream::connect(addr).is_err() {
        assert!(clock.elapsed() < Duration::from_secs(10), "never listened");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Well past its printing, which once panicked on the broken pipe (exit
    // 101 some 0.1–0.5 s after it listened, its backtrace written first).
    let mut alive = true;
    while alive && clock.elapsed() < Duration::from_secs(3) {
        std::thread::sleep(Duration::from_millis(50));
        alive = child.try_wait().unwrap().is_none();
    }
    let page = TcpStream::connect(addr).ok().and_then(|mut c| {
        c.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let get = format!("GET / HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
        c.write_all(get.as_bytes()).ok()?;
        reply_of(&mut c)
    });
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(page.map(|r| r.status), Some(200));
    assert!(alive, "the server exited");
}

#[test]
fn under_a_low_descriptor_limit_the_cap_follows_it_and_every_client_is_served() {
    // The command line's server in a shell whose descriptor limit is 100.
    let mut child = std::process::Command::new("sh")
        .args(["-c", "ulimit -n 100 && exec \"$0\" serve --port 0"])
        .arg(env!("CARGO_BIN_EXE_kinshape"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(child.stdout.take().unwrap()));
    let url = lines.next().unwrap().unwrap();
    let limits = lines.next().unwrap().unwrap();
    assert!(limits.contains("at most 36 connections"), "{limits}");
    let host = url
        .split("http://")
        .nth(1)
        .unwrap()
        .split('/')
        .next()
        .unwrap();
    let addr: SocketAddr = host.parse().unwrap();
    // 200 clients at once, each asking for the page: served in turns.
    let clients: Vec<_> = (0..200)
        .map(|_| {
            std::thread::spawn(move || {
                request(addr, &format!("GET /app.js HTTP/1.1\r\nHost: {addr}"), b"").status
            })
        })
        .collect();
    let statuses: Vec<u16> = clients.into_iter().map(|c| c.join().unwrap()).collect();
    assert!(statuses.iter().all(|s| *s == 200), "{statuses:?}");
    assert!(child.try_wait().unwrap().is_none(), "the server exited");
    let _ = child.kill();
    let _ = child.wait();
}

/// recover_ks2 run forward for `samples` output samples (some 140 bytes each in the answer).
fn big_simulation(samples: f64) -> String {
    let mut v: Value = serde_json::from_str(RECOVER).unwrap();
    v.as_object_mut().unwrap().remove("design");
    v["output_rate"] = json!(samples / 0.8);
    v.to_string()
}

/// A request sent whole whose answer is never read.
fn never_read(s: &Server, path: &str, extra: &str, body: &str) -> TcpStream {
    let mut c = connect(s.addr(), 60);
    let head = api_head(
        s,
        path,
        &format!("{extra}\r\nContent-Length: {}", body.len()),
    );
    c.write_all(format!("{head}\r\n{body}").as_bytes()).unwrap();
    c
}

#[test]
fn a_client_that_stops_reading_lets_go_of_its_slot() {
    let s = server(|c| {
        c.max_solves = 1;
        c.write_stall = Duration::from_millis(400);
        c.solve_wait = Duration::from_secs(60);
    });
    // A 14 MB answer nobody reads, then a stream of 30 kB events nobody reads.
    let _answer = never_read(&s, "/api/simulate", "", &big_simulation(1e5));
    std::thread::sleep(Duration::from_millis(200));
    let clock = Instant::now();
    let next = post(&s, "/api/simulate", "", RECOVER);
    assert_eq!(next.status, 200);
    let freed_after_answer = clock.elapsed();
    let _stream = never_read(
        &s,
        "/api/design",
        "\r\nAccept: text/event-stream\r\nX-Kinshape-Client: deaf",
        &long_recover(1000),
    );
    std::thread::sleep(Duration::from_millis(200));
    let clock = Instant::now();
    let other = post(
        &s,
        "/api/design",
        "\r\nX-Kinshape-Client: other",
        &long_recover(1),
    );
    assert_eq!(other.status, 200, "{}", other.json());
    let freed_after_stream = clock.elapsed();
    println!(
        "slot freed {freed_after_answer:?} after an unread answer, {freed_after_stream:?} after an unread stream"
    );
    // Held until the client is taken as gone, not for ever (nor until the
    // 1000 iterations end).
    assert!(freed_after_answer < Duration::from_secs(20));
    assert!(freed_after_stream < Duration::from_secs(20));
    assert_alive(&s);
}

#[test]
fn five_hundred_hostile_connections_do_not_delay_a_legitimate_design() {
    let s = server(|_| {});
    assert!(s.connections() >= 600, "cap {}", s.connections());
    let addr = s.addr();
    let mut hostile = Vec::new();
    for i in 0..500 {
        let mut c = connect(addr, 30);
        let bytes = match i % 5 {
            // Idle.
            0 => String::new(),
            // A head that never ends.
            1 => format!("GET / HTTP/1.1\r\nHost: {addr}\r\nX-Slow: "),
            // A body that never ends (with the token).
            2 => api_head(&s, "/api/design", "\r\nContent-Length: 100000") + "\r\n{\"name\": ",
            // A length declared and never sent (refused at once).
            3 => api_head(&s, "/api/design", "\r\nContent-Length: 1000000000000") + "\r\n",
            // A page asked for 20 times over and never read.
            _ => format!("GET / HTTP/1.1\r\nHost: {addr}\r\n\r\n").repeat(20),
        };
        c.write_all(bytes.as_bytes()).unwrap();
        hostile.push(c);
    }
    // And one 14 MB answer nobody reads, holding a slot.
    let _deaf = never_read(&s, "/api/simulate", "", &big_simulation(1e5));
    let clock = Instant::now();
    let page = request(addr, &format!("GET / HTTP/1.1\r\nHost: {addr}"), b"");
    assert_eq!(page.status, 200);
    let page_time = clock.elapsed();
    let clock = Instant::now();
    let designed = post(
        &s,
        "/api/design",
        "\r\nX-Kinshape-Client: legit",
        &long_recover(1),
    );
    let design_time = clock.elapsed();
    assert_eq!(designed.status, 200, "{}", designed.json());
    println!("with 500 hostile connections open: page in {page_time:?}, design in {design_time:?}");
    assert!(page_time < Duration::from_secs(2), "{page_time:?}");
    assert!(design_time < Duration::from_secs(2), "{design_time:?}");
    drop(hostile);
    assert_alive(&s);
}

/// recover_ks2 on 64 knots over 30 s, targets over the whole run: each
/// simulation of it on duals takes seconds, within the designer's bound.
fn long_simulations() -> String {
    let mut v: Value = serde_json::from_str(RECOVER).unwrap();
    v["duration"] = json!(30.0);
    v["design"]["knots"] = json!(64);
    v["design"]["targets"][0]["times"] = json!({"from": 0.1, "to": 30.0, "step": 0.1});
    v["design"]["solver"] = json!({"rms_tolerance": 0.0, "max_iterations": 50});
    v.to_string()
}

/// A design's `queued_ms`: how long it waited for the one before it to stop.
fn queued_ms(reply: &Reply) -> f64 {
    reply.json()["timing"]["queued_ms"].as_f64().unwrap()
}

/// Sends a streamed request, tells `started` once the `start` event has come
/// (the solve's first simulation begins right after it), then reads the rest.
fn stream_after_start(
    addr: SocketAddr,
    head: &str,
    body: &[u8],
    started: std::sync::mpsc::Sender<()>,
) -> Reply {
    let mut stream = connect(addr, 120);
    let text = format!(
        "{head}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(text.as_bytes()).unwrap();
    stream.write_all(body).unwrap();
    let mut raw = Vec::new();
    let mut buf = [0u8; 4096];
    let mut told = false;
    loop {
        match stream.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => raw.extend_from_slice(&buf[..n]),
        }
        if !told && raw.windows(12).any(|w| w == b"event: start") {
            told = started.send(()).is_ok();
        }
    }
    parse_reply(&raw)
}

#[test]
fn a_superseded_design_stops_inside_its_simulation() {
    let s = server(|_| {});
    let (addr, token) = (s.addr(), s.token().to_string());
    let long = long_simulations();
    let (started, has_started) = std::sync::mpsc::channel();
    let first = std::thread::spawn(move || {
        let head = format!(
            "POST /api/design HTTP/1.1\r\nHost: {addr}\r\nX-Kinshape-Token: {token}\r\nX-Kinshape-Client: tab\r\nAccept: text/event-stream"
        );
        events(&stream_after_start(addr, &head, long.as_bytes(), started).body)
    });
    // Inside the first simulation on duals (64 knots over 30 s), however fast
    // the machine: the newer edit is sent as soon as the solve has begun.
    has_started
        .recv_timeout(Duration::from_secs(60))
        .expect("the first design's start event");
    let newer = post(
        &s,
        "/api/design",
        "\r\nX-Kinshape-Client: tab",
        &long_recover(1),
    );
    assert_eq!(newer.status, 200, "{}", newer.json());
    let ev = first.join().unwrap();
    assert_eq!(ev.last().unwrap().0, "cancelled", "{ev:?}");
    assert_eq!(ev.iter().filter(|e| e.0 == "iteration").count(), 0);
    let waited = queued_ms(&newer);
    println!("the superseded design stopped {waited:.1} ms after the newer edit arrived");
    assert!(waited < 100.0, "{waited} ms");
}

#[test]
fn an_abandoned_design_stops_inside_its_simulation() {
    let s = server(|c| c.max_solves = 1);
    let abandoned = never_read(
        &s,
        "/api/design",
        "\r\nX-Kinshape-Client: gone",
        &long_simulations(),
    );
    std::thread::sleep(Duration::from_millis(1500));
    abandoned.shutdown(std::net::Shutdown::Both).unwrap();
    drop(abandoned);
    let next = post(
        &s,
        "/api/design",
        "\r\nX-Kinshape-Client: next",
        &long_recover(1),
    );
    assert_eq!(next.status, 200, "{}", next.json());
    let waited = queued_ms(&next);
    println!("the abandoned design let go of the only slot {waited:.1} ms after the next arrived");
    assert!(waited < 100.0, "{waited} ms");
}

#[test]
fn a_cancelled_preparation_stops_within_a_load_case() {
    // 10 000 load cases (past the designer's bound; the command line takes
    // them): their checks and first simulations take minutes.
    let mut v: Value = serde_json::from_str(include_str!("../problems/gems_default.json")).unwrap();
    let cases: Vec<Value> = (0..10_000)
        .map(|i| json!({"name": format!("s{i}"), "fv": 700.0 + i as f64 * 1e-3}))
        .collect();
    v["design"]["scenarios"] = Value::Array(cases);
    let text = v.to_string();
    let flag = kinshape::cancel::Cancel::new();
    let raiser = flag.clone();
    let raised = std::thread::spawn(move || {
        // Past the parse (tenths of a second), inside the cases' checks or
        // the start's first simulations of all 10 000.
        std::thread::sleep(Duration::from_millis(1000));
        raiser.cancel();
        Instant::now()
    });
    let out = kinshape::cancel::run(&flag, 2, || {
        let (problem, design) = kinshape::serve::api::parse_problem(&text).unwrap();
        kinshape::design::prepare(&problem, design, "problem").map(|_| ())
    });
    let stopped = Instant::now();
    let raised = raised.join().unwrap();
    assert!(matches!(out, Ok(Err(kinshape::cancel::Cancelled))));
    let late = stopped.duration_since(raised);
    println!("the preparation stopped {late:?} after its flag was raised");
    assert!(late < Duration::from_millis(100), "{late:?}");
}

#[test]
fn bad_headers_and_inputs_get_clear_refusals() {
    let s = server(|_| {});
    // A byte that is not ASCII in the client id: the documented 400.
    let mut raw = connect(s.addr(), 30);
    let head = api_head(&s, "/api/design", "\r\nContent-Length: 2");
    let mut bytes = head.into_bytes();
    bytes.extend_from_slice(b"X-Kinshape-Client: tab\xe9\r\n\r\n{}");
    raw.write_all(&bytes).unwrap();
    let r = reply_of(&mut raw).expect("an answer");
    assert_eq!(r.status, 400);
    assert!(r.json()["error"]
        .as_str()
        .unwrap()
        .contains("X-Kinshape-Client"));
    let field = |body: &str| {
        let r = post(&s, "/api/design", "", body);
        assert_eq!(r.status, 400, "{}", r.json());
        r.json()["field"].as_str().unwrap().to_string()
    };
    let gems: Value = serde_json::from_str(include_str!("../problems/gems_default.json")).unwrap();
    let with = |path: &[&str], value: Value| {
        let mut v = gems.clone();
        let mut at = &mut v;
        for key in &path[..path.len() - 1] {
            at = &mut at[*key];
        }
        at[path[path.len() - 1]] = value;
        v.to_string()
    };
    assert_eq!(
        field(&with(&["design", "constraints", "r_max"], json!(1e308))),
        "design.constraints.r_max"
    );
    assert_eq!(
        field(&with(&["design", "knots"], json!(1_000_000))),
        "design.knots"
    );
    // The largest problem accepted, before any work: 256 knots over 100 s,
    // 10 000 load cases, a run of 3.6e5 samples.
    let mut long: Value = serde_json::from_str(RECOVER).unwrap();
    long["design"]["knots"] = json!(256);
    long["duration"] = json!(100.0);
    let clock = Instant::now();
    assert_eq!(field(&long.to_string()), "duration");
    let cases: Vec<Value> = (0..10_000)
        .map(|i| json!({"name": format!("s{i}"), "fv": 700.0 + i as f64}))
        .collect();
    assert_eq!(
        field(&with(&["design", "scenarios"], Value::Array(cases))),
        "design.scenarios"
    );
    let mut dense: Value = serde_json::from_str(RECOVER).unwrap();
    dense["design"]["targets"][0]["times"]["step"] = json!(1e-5);
    assert_eq!(field(&dense.to_string()), "design.targets");
    assert!(clock.elapsed() < Duration::from_secs(10));
    let r = post(&s, "/api/simulate", "", &big_simulation(3.6e5));
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["field"], "output_rate");
    // A constraint no shape can meet at the start: a reported stop, not a panic.
    let unreachable = with(
        &["design", "constraints", "min_curvature_radius"],
        json!(1.0),
    );
    let r = post(&s, "/api/design", "", &unreachable);
    assert_eq!(r.status, 200, "{}", r.json());
    assert_eq!(r.json()["summary"]["converged"], false);
    // An export label with control characters: still XML.
    let shape =
        json!({"formula": "0.05*exp(0.1*sin(theta))", "from": 0.0, "to": std::f64::consts::TAU});
    let body = json!({"shape": shape, "format": "svg", "label": "a\u{0}b\u{7}c"}).to_string();
    let svg = post(&s, "/api/export", "", &body);
    assert_eq!(svg.status, 200);
    roxmltree::Document::parse(std::str::from_utf8(&svg.body).unwrap()).unwrap();
    assert_alive(&s);
}

#[test]
fn the_command_line_binds_before_it_warns() {
    // 192.0.2.1 (TEST-NET-1) is no address of this machine: binding fails
    // at once, and no traffic goes anywhere.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["serve", "--bind", "192.0.2.1", "--port", "0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("could not listen"), "{err}");
    assert!(!err.contains("warning"), "{err}");
    assert!(String::from_utf8_lossy(&out.stdout).is_empty());
}
