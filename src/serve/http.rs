//! The HTTP side: reading a request (its headers, query and capped body),
//! routing it, and writing JSON, file and event-stream responses.

use std::io::{Cursor, Read, Write};
use std::time::Instant;

use serde_json::{json, Value};
use tiny_http::{Header, Method, Request, Response, StatusCode};

use super::api::{self, Designed};
use super::assets;
use super::jobs::{Refused, Ticket};
use super::State;
use crate::error::Error;
use crate::optim::{Iteration, Observer};

/// A finished response.
pub type Reply = Response<Cursor<Vec<u8>>>;

/// Send `response`; a client that went away is no error of the server's.
fn send(request: Request, response: Reply) {
    let _ = request.respond(response);
}

fn header(name: &str, value: &str) -> Header {
    // Names and values here are ASCII written by this module.
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("an ASCII header")
}

/// A response with the headers every response carries: no caching, no
/// sniffing, no referrer (the page's URL holds the token).
fn reply(status: u16, content_type: &str, body: Vec<u8>) -> Reply {
    Response::from_data(body)
        .with_status_code(StatusCode(status))
        .with_header(header("Content-Type", content_type))
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"))
        .with_header(header("Referrer-Policy", "no-referrer"))
}

/// A JSON response.
pub fn json_reply(status: u16, value: &Value) -> Reply {
    reply(status, "application/json", value.to_string().into_bytes())
}

/// `{"error": …}` with a status.
fn error_reply(status: u16, message: &str) -> Reply {
    json_reply(status, &json!({ "error": message }))
}

/// An error of the library as JSON: the CLI's one-line message, and for
/// bad input its origin, field path and message apart (the page puts the
/// message beside the control of that field). Bad input is 400; a
/// computation that failed on valid input is 422.
pub fn library_error(e: &Error) -> Reply {
    let text = e.to_string();
    match e {
        Error::Input(i) => json_reply(
            400,
            &json!({
                "error": text,
                "origin": i.origin,
                "field": i.field,
                "message": crate::error::shorten_numbers(&i.message),
            }),
        ),
        Error::Io { .. } => error_reply(400, &text),
        Error::Numerical(_) => error_reply(422, &text),
    }
}

fn header_value<'a>(request: &'a Request, name: &'static str) -> Option<&'a str> {
    request
        .headers()
        .iter()
        .find(|h| h.field.equiv(name))
        .map(|h| h.value.as_str())
}

/// The value of `key` in the query string (no percent-decoding: tokens,
/// client ids and flags are plain ASCII).
fn query_value<'a>(url: &'a str, key: &str) -> Option<&'a str> {
    let query = url.split_once('?')?.1;
    query
        .split('&')
        .filter_map(|pair| pair.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
}

/// The body as text, refused with 413 past the cap (before reading it
/// when the length is declared).
fn read_body(request: &mut Request, cap: usize) -> Result<String, Reply> {
    let too_large = || {
        error_reply(
            413,
            &format!("expected a body of at most {cap} bytes (the designer's body cap)"),
        )
    };
    if request.body_length().is_some_and(|n| n > cap) {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    request
        .as_reader()
        .take(cap as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| error_reply(400, &format!("could not read the body: {e}")))?;
    if bytes.len() > cap {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|_| error_reply(400, "expected a UTF-8 body"))
}

/// The client a design belongs to: the `X-Kinshape-Client` header (the
/// page makes one per tab), 1–64 of A–Z a–z 0–9 - _; `anonymous` without one.
fn client_id(request: &Request) -> Result<String, Reply> {
    match header_value(request, "X-Kinshape-Client") {
        None => Ok("anonymous".into()),
        Some(id)
            if !id.is_empty()
                && id.len() <= 64
                && id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') =>
        {
            Ok(id.to_string())
        }
        Some(_) => Err(error_reply(
            400,
            "X-Kinshape-Client: expected 1 to 64 of A-Z a-z 0-9 - _",
        )),
    }
}

/// The client's count of this edit: the `X-Kinshape-Edit` header, a whole
/// number from 1 to 2^53 (the page counts its edits, so an older edit that
/// reaches the server late cannot supersede a newer one); none without it.
fn edit_number(request: &Request) -> Result<Option<u64>, Reply> {
    let Some(text) = header_value(request, "X-Kinshape-Edit") else {
        return Ok(None);
    };
    match text.trim().parse::<u64>() {
        Ok(n) if (1..=1 << 53).contains(&n) => Ok(Some(n)),
        _ => Err(error_reply(
            400,
            &format!("X-Kinshape-Edit: expected a whole number from 1 to 2^53, got '{text}'"),
        )),
    }
}

/// Answer one request.
pub fn handle(request: Request, state: &State) {
    let checked = state
        .guard
        .check_site(
            header_value(&request, "Host"),
            header_value(&request, "Origin"),
        )
        .and_then(|()| {
            if request.url().starts_with("/api/") {
                let token = header_value(&request, "X-Kinshape-Token")
                    .or_else(|| query_value(request.url(), "token"));
                state.guard.check_token(token)
            } else {
                Ok(())
            }
        });
    match checked {
        Err(denied) => send(request, error_reply(denied.status(), &denied.message())),
        Ok(()) => route(request, state),
    }
}

fn page(path: &str) -> Reply {
    match assets::asset(path) {
        Some((content_type, bytes)) => reply(200, content_type, bytes.into_owned())
            .with_header(header(
                "Content-Security-Policy",
                "default-src 'self'; img-src 'self' data: blob:; frame-ancestors 'none'",
            ))
            .with_header(header("X-Frame-Options", "DENY")),
        None => error_reply(404, &format!("no page {path}")),
    }
}

fn route(mut request: Request, state: &State) {
    let path = request.url().split('?').next().unwrap_or("").to_string();
    let api = matches!(
        path.as_str(),
        "/api/design" | "/api/simulate" | "/api/export"
    );
    let response = match request.method() {
        Method::Get if !api => page(&path),
        Method::Post if api => {
            let arrived = Instant::now();
            let body = match read_body(&mut request, state.config.max_body) {
                Ok(body) => body,
                Err(reply) => return send(request, reply),
            };
            match path.as_str() {
                "/api/design" => return design(request, state, &body, arrived),
                "/api/simulate" => simulate(state, &body),
                _ => export(&body),
            }
        }
        _ if api => error_reply(405, "expected POST"),
        _ => error_reply(404, &format!("no endpoint {path}")),
    };
    send(request, response)
}

fn refused(why: Refused) -> Reply {
    match why {
        Refused::Superseded => error_reply(409, "superseded by a newer design from this client"),
        Refused::Busy => error_reply(
            503,
            "every solve slot stayed busy: try again when a design has finished",
        ),
    }
}

fn simulate(state: &State, body: &str) -> Reply {
    // Simulations share the solve slots, but cancel nothing.
    let _slot = match state.jobs.slot(state.config.solve_wait) {
        Ok(slot) => slot,
        Err(why) => return refused(why),
    };
    match api::simulate(body) {
        Ok(v) => json_reply(200, &v),
        Err(e) => library_error(&e),
    }
}

fn export(body: &str) -> Reply {
    match api::export(body) {
        Ok((format, bytes)) => reply(200, format.content_type(), bytes).with_header(header(
            "Content-Disposition",
            &format!("attachment; filename=\"kinshape.{}\"", format.extension()),
        )),
        Err(e) => library_error(&e),
    }
}

/// Where a design's time went, ms: reading the body, waiting for its
/// client's older design to stop and for a slot, validating, the solve
/// (its progress events included), and building the response; of the
/// solve, the time to the first progress event sent and the time spent
/// building and sending the progress events (streams only).
#[derive(Debug, Clone, Copy, Default)]
struct Timing {
    read: f64,
    queued: f64,
    prepare: f64,
    solve: f64,
    first_event: f64,
    events: f64,
    respond: f64,
}

impl Timing {
    fn json(&self) -> Value {
        json!({
            "read_ms": self.read,
            "queued_ms": self.queued,
            "prepare_ms": self.prepare,
            "solve_ms": self.solve,
            "first_event_ms": self.first_event,
            "events_ms": self.events,
            "respond_ms": self.respond,
        })
    }
}

/// Milliseconds since `since`, and restart it.
fn lap(since: &mut Instant) -> f64 {
    let ms = since.elapsed().as_secs_f64() * 1e3;
    *since = Instant::now();
    ms
}

/// `POST /api/design`: wait for this client's older design to stop and for
/// a slot, validate (400 before any solving), then solve; with
/// `Accept: text/event-stream` (or `?stream=1`) the iterations stream as
/// server-sent events and the result is the last event.
fn design(request: Request, state: &State, body: &str, arrived: Instant) {
    let mut clock = arrived;
    let mut timing = Timing {
        read: lap(&mut clock),
        ..Timing::default()
    };
    let client = match client_id(&request) {
        Ok(c) => c,
        Err(reply) => return send(request, reply),
    };
    let edit = match edit_number(&request) {
        Ok(n) => n,
        Err(reply) => return send(request, reply),
    };
    let ticket = state.jobs.ticket(&client, edit);
    let _running = match state.jobs.run(&ticket, state.config.solve_wait) {
        Ok(r) => r,
        Err(why) => return send(request, refused(why)),
    };
    timing.queued = lap(&mut clock);
    // Validation builds the design problem (and may simulate for a warm
    // start), so it too runs in the slot; it ends before any event is sent.
    let prepared = match api::prepare_design(body) {
        Ok(p) => p,
        Err(e) => return send(request, library_error(&e)),
    };
    timing.prepare = lap(&mut clock);
    let streamed = header_value(&request, "Accept")
        .is_some_and(|a| a.contains("text/event-stream"))
        || query_value(request.url(), "stream") == Some("1");
    // Chunked event streams need HTTP/1.1.
    if streamed && *request.http_version() >= tiny_http::HTTPVersion(1, 1) {
        return stream_design(request, &prepared, &ticket, timing);
    }
    let mut observer = Progress::new(None, &prepared, &ticket);
    let solved = solve_timed(&prepared, &mut observer, &mut timing);
    let response = match solved {
        Ok(Designed::Done(v)) => json_reply(200, &v),
        Ok(Designed::Cancelled) => refused(Refused::Superseded),
        Err(e) => library_error(&e),
    };
    send(request, response)
}

/// Solve and build the response, timing each; the timing goes into the result.
fn solve_timed(
    prepared: &crate::design::Prepared,
    observer: &mut Progress<'_>,
    timing: &mut Timing,
) -> crate::error::Result<Designed> {
    let mut clock = Instant::now();
    observer.began = clock;
    let solved = api::solve(prepared, observer)?;
    timing.solve = lap(&mut clock);
    timing.first_event = observer.first_event.unwrap_or(0.0);
    timing.events = observer.events_s * 1e3;
    let Some(outcome) = solved else {
        return Ok(Designed::Cancelled);
    };
    let mut v = api::design_response(prepared, &outcome)?;
    timing.respond = lap(&mut clock);
    v["timing"] = timing.json();
    Ok(Designed::Done(v))
}

/// Receives the solver's iterations: sends each as an event with the
/// iterate's outline (when streaming), and stops the solve when a newer
/// design of the same client arrives or the client has gone.
struct Progress<'a> {
    out: Option<&'a mut dyn Write>,
    design: &'a crate::design::DesignProblem,
    /// The RMS units of the posed problem and of the integrated stage.
    units: crate::design::StageUnits,
    ticket: &'a Ticket,
    broken: bool,
    /// When the solve began, for `first_event`.
    began: Instant,
    /// Milliseconds from the solve's start to the first iteration event sent.
    first_event: Option<f64>,
    /// Seconds spent building and sending iteration events.
    events_s: f64,
}

impl<'a> Progress<'a> {
    fn new(
        out: Option<&'a mut dyn Write>,
        prepared: &'a crate::design::Prepared,
        ticket: &'a Ticket,
    ) -> Progress<'a> {
        Progress {
            out,
            design: &prepared.design,
            units: prepared.design.stage_units(),
            ticket,
            broken: false,
            began: Instant::now(),
            first_event: None,
            events_s: 0.0,
        }
    }

    /// Send one event (when streaming); a failed write marks the client gone.
    fn send(&mut self, event: &str, data: &Value) {
        if let Some(out) = self.out.as_mut() {
            if send_event(&mut **out, event, data).is_err() {
                self.broken = true;
            }
        }
    }
}

impl Observer for Progress<'_> {
    fn observe(&mut self, it: &Iteration) {
        if self.out.is_none() || self.broken {
            return;
        }
        let clock = Instant::now();
        let data = api::iteration_json(it, self.design, self.units.of(it.stage));
        self.send("iteration", &data);
        self.events_s += clock.elapsed().as_secs_f64();
        self.first_event
            .get_or_insert_with(|| self.began.elapsed().as_secs_f64() * 1e3);
    }

    fn interrupted(&mut self) -> bool {
        self.broken || self.ticket.superseded()
    }
}

/// One server-sent event as one chunk of a chunked body, in one write (an
/// outline's event is some 30 kB: one send, not three).
fn send_event(out: &mut dyn Write, event: &str, data: &Value) -> std::io::Result<()> {
    let text = format!("event: {event}\ndata: {data}\n\n");
    let chunk = format!("{:x}\r\n{text}\r\n", text.len());
    out.write_all(chunk.as_bytes())?;
    out.flush()
}

fn stream_design(
    request: Request,
    prepared: &crate::design::Prepared,
    ticket: &Ticket,
    mut timing: Timing,
) {
    let mut out = request.into_writer();
    let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n\
                X-Content-Type-Options: nosniff\r\nReferrer-Policy: no-referrer\r\n\
                Transfer-Encoding: chunked\r\n\r\n";
    if out.write_all(head.as_bytes()).is_err() {
        return;
    }
    let start = json!({
        "max_iterations": prepared.spec.solver.max_iterations,
        "knots": prepared.design.knots(),
        "rms_unit": prepared.design.error_unit().as_str(),
    });
    if send_event(&mut *out, "start", &start).is_err() {
        return;
    }
    let mut observer = Progress::new(Some(&mut *out), prepared, ticket);
    let (event, data) = match solve_timed(prepared, &mut observer, &mut timing) {
        Ok(Designed::Done(v)) => ("result", v),
        Ok(Designed::Cancelled) => (
            "cancelled",
            json!({"error": "superseded by a newer design from this client"}),
        ),
        Err(e) => {
            let reply = library_error(&e);
            let status = reply.status_code().0;
            let body: Value = serde_json::from_reader(reply.into_reader()).unwrap_or(Value::Null);
            ("error", json!({"status": status, "body": body}))
        }
    };
    observer.send(event, &data);
    let _ = out.write_all(b"0\r\n\r\n").and_then(|()| out.flush());
}
