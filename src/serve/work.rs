//! The computations a request asks for, off the connections' threads. Each
//! waits for its slot (a design also for its client's older design), then
//! runs on a rayon pool of its own under a cancellation flag
//! (`crate::cancel`), raised when a newer design of the same client
//! arrives, when the request is dropped (its client went away) or when an
//! event stream's reader has gone: the solve stops at its next step. The
//! answer keeps the slot until it has been sent, so memory held for
//! answers is bounded by the slots, however slowly clients read.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hyper::body::Bytes;
use hyper::Response;
use serde_json::{json, Value};
use tokio::sync::{mpsc, oneshot};

use super::api::{self, Designed};
use super::body::{Hold, Outgoing};
use super::jobs::{Refused, Ticket};
use super::message::{library_error, Head, Received, Reply};
use super::state::State;
use crate::cancel::{self, Cancel, Cancelled};
use crate::optim::{Iteration, Observer};

/// Events a stream holds before its solve waits for the reader.
const EVENT_QUEUE: usize = 8;
/// How often a solve waiting for a stream's reader looks at its flag.
const LOOK: Duration = Duration::from_millis(2);

/// How a computation begins answering: a whole reply, or a stream.
enum Begin {
    Reply(Reply, Option<Hold>),
    Stream(mpsc::Receiver<Bytes>, Hold),
}

/// Raises a flag when dropped while armed (the request's future dropped:
/// its client went away).
struct RaiseOnDrop(Option<Cancel>);

impl Drop for RaiseOnDrop {
    fn drop(&mut self) {
        if let Some(flag) = self.0.take() {
            flag.cancel();
        }
    }
}

/// Run `work` on the blocking pool under `flag` and wait for how it begins
/// answering; 503 when [`super::MAX_QUEUED`] requests already compute or wait.
async fn start(
    state: &State,
    flag: &Cancel,
    work: impl FnOnce(oneshot::Sender<Begin>) + Send + 'static,
) -> Response<Outgoing> {
    let Ok(queued) = Arc::clone(&state.queued).try_acquire_owned() else {
        return Reply::error(
            503,
            "too many requests at once: try again when a design has finished",
        )
        .into_response(None);
    };
    let mut armed = RaiseOnDrop(Some(flag.clone()));
    let (begin, begun) = oneshot::channel();
    tokio::task::spawn_blocking(move || {
        let _queued = queued;
        work(begin)
    });
    let begun = begun.await;
    armed.0 = None;
    match begun {
        Ok(Begin::Reply(reply, hold)) => reply.into_response(hold),
        Ok(Begin::Stream(events, hold)) => {
            let body = Outgoing::events(events, hold, flag.clone());
            Response::builder()
                .status(200)
                .header("Content-Type", "text/event-stream")
                .header("Cache-Control", "no-store")
                .header("X-Content-Type-Options", "nosniff")
                .header("Referrer-Policy", "no-referrer")
                .body(body)
                .unwrap_or_else(|_| Response::new(Outgoing::bytes(Vec::new(), None)))
        }
        Err(_) => internal_error().into_response(None),
    }
}

fn internal_error() -> Reply {
    Reply::error(
        500,
        "internal error: the computation failed (the server's log has the details); \
         the server goes on",
    )
}

/// How a computation ended, when not with its value.
enum Stopped {
    /// Its flag was raised.
    Cancelled,
    /// It failed in the server (a panic, no pool): 500.
    Failed(Reply),
}

/// `work` on a pool of its own under `flag`, a panic of its own caught.
fn computed<R: Send>(
    state: &State,
    flag: &Cancel,
    work: impl FnOnce() -> R + Send,
) -> Result<R, Stopped> {
    let threads = state.config.solve_threads;
    match catch_unwind(AssertUnwindSafe(|| cancel::run(flag, threads, work))) {
        Ok(Ok(Ok(value))) => Ok(value),
        Ok(Ok(Err(Cancelled))) => Err(Stopped::Cancelled),
        Ok(Err(_)) | Err(_) => Err(Stopped::Failed(internal_error())),
    }
}

fn refused(why: Refused) -> Reply {
    match why {
        Refused::Superseded => Reply::error(409, "superseded by a newer design from this client"),
        Refused::Busy => Reply::error(
            503,
            "every solve slot stayed busy: try again when a design has finished",
        ),
    }
}

fn stopped_reply(stopped: Stopped) -> Reply {
    match stopped {
        Stopped::Cancelled => Reply::error(409, "cancelled: its client went away"),
        Stopped::Failed(reply) => reply,
    }
}

/// Work in a global slot for the body: `answer` makes the reply from it.
async fn in_slot(
    state: Arc<State>,
    received: Received,
    answer: fn(&str) -> Reply,
) -> Response<Outgoing> {
    let flag = Cancel::new();
    let inner = flag.clone();
    let shared = Arc::clone(&state);
    start(&state, &flag, move |begin| {
        let (reply, hold) = match shared.jobs.slot(shared.config.solve_wait, &inner) {
            Err(why) => (refused(why), None),
            Ok(slot) => {
                let reply = computed(&shared, &inner, || answer(&received.text))
                    .unwrap_or_else(stopped_reply);
                (reply, Some(Box::new(slot) as Hold))
            }
        };
        drop(received);
        let _ = begin.send(Begin::Reply(reply, hold));
    })
    .await
}

/// `POST /api/simulate`: in a slot (simulations share them, but cancel nothing).
pub async fn simulate(state: Arc<State>, received: Received) -> Response<Outgoing> {
    in_slot(state, received, |text| match api::simulate(text) {
        Ok(v) => Reply::json(200, &v),
        Err(e) => library_error(&e),
    })
    .await
}

/// `POST /api/export`: the writers' bytes, in a slot.
pub async fn export(state: Arc<State>, received: Received) -> Response<Outgoing> {
    in_slot(state, received, |text| match api::export(text) {
        Ok((format, bytes)) => Reply::new(200, format.content_type(), bytes).with(
            "Content-Disposition",
            format!("attachment; filename=\"kinshape.{}\"", format.extension()),
        ),
        Err(e) => library_error(&e),
    })
    .await
}

/// What a design request asks, from its head (checked before its body is read).
pub struct DesignOrder {
    client: String,
    edit: Option<u64>,
    streamed: bool,
}

impl DesignOrder {
    /// The client, the edit count and whether to stream; 400 for a bad header.
    pub fn of(head: &Head) -> Result<DesignOrder, Reply> {
        let streamed = head
            .header("Accept")
            .is_some_and(|a| a.contains("text/event-stream"))
            || head.query_value("stream") == Some("1");
        Ok(DesignOrder {
            client: client_id(head)?,
            edit: edit_number(head)?,
            streamed: streamed && head.chunked(),
        })
    }
}

/// The client a design belongs to: the `X-Kinshape-Client` header (the
/// page makes one per tab), 1–64 of A–Z a–z 0–9 - _; `anonymous` without one.
fn client_id(head: &Head) -> Result<String, Reply> {
    match head.header("X-Kinshape-Client") {
        None => Ok("anonymous".into()),
        Some(id)
            if !id.is_empty()
                && id.len() <= 64
                && id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') =>
        {
            Ok(id)
        }
        Some(_) => Err(Reply::error(
            400,
            "X-Kinshape-Client: expected 1 to 64 of A-Z a-z 0-9 - _",
        )),
    }
}

/// The client's count of this edit: the `X-Kinshape-Edit` header, a whole
/// number from 1 to 2^53 (the page counts its edits, so an older edit that
/// reaches the server late cannot supersede a newer one); none without it.
fn edit_number(head: &Head) -> Result<Option<u64>, Reply> {
    let Some(text) = head.header("X-Kinshape-Edit") else {
        return Ok(None);
    };
    match text.trim().parse::<u64>() {
        Ok(n) if (1..=1 << 53).contains(&n) => Ok(Some(n)),
        _ => Err(Reply::error(
            400,
            &format!("X-Kinshape-Edit: expected a whole number from 1 to 2^53, got '{text}'"),
        )),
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
/// a slot, validate (400 before any solving), then solve; streamed, the
/// iterations go as server-sent events and the result is the last event.
pub async fn design(
    state: Arc<State>,
    order: DesignOrder,
    received: Received,
    arrived: Instant,
) -> Response<Outgoing> {
    let mut clock = arrived;
    let timing = Timing {
        read: lap(&mut clock),
        ..Timing::default()
    };
    let flag = Cancel::new();
    let inner = flag.clone();
    let shared = Arc::clone(&state);
    start(&state, &flag, move |begin| {
        run_design(&shared, order, received, inner, begin, timing, clock)
    })
    .await
}

/// How a design ended.
enum Ending {
    Done(Value),
    Cancelled,
    Failed(Reply),
}

fn run_design(
    state: &State,
    order: DesignOrder,
    received: Received,
    flag: Cancel,
    begin: oneshot::Sender<Begin>,
    mut timing: Timing,
    mut clock: Instant,
) {
    let ticket = state.jobs.ticket(&order.client, order.edit, flag.clone());
    let running: Arc<dyn std::any::Any + Send + Sync> =
        match state.jobs.run(&ticket, state.config.solve_wait) {
            Ok(running) => Arc::new(running),
            Err(why) => {
                let _ = begin.send(Begin::Reply(refused(why), None));
                return;
            }
        };
    timing.queued = lap(&mut clock);
    let mut answer = Answer {
        begin: Some(begin),
        events: None,
        running,
    };
    let ending = computed(state, &flag, || {
        // Validation builds the design problem (and may simulate for a warm
        // start), so it too runs in the slot; it ends before any event is sent.
        let prepared = api::prepare_design(&received.text);
        // The body's share of the budget goes back before the solve.
        drop(received);
        let prepared = match prepared {
            Ok(p) => p,
            Err(e) => return Ending::Failed(library_error(&e)),
        };
        timing.prepare = lap(&mut clock);
        if order.streamed {
            answer.stream(state, &flag, &prepared);
        }
        let mut observer = Progress::new(answer.events.as_ref(), &prepared, &ticket);
        match solve_timed(&prepared, &mut observer, &mut timing) {
            Ok(Designed::Done(v)) => Ending::Done(v),
            Ok(Designed::Cancelled) => Ending::Cancelled,
            Err(e) => Ending::Failed(library_error(&e)),
        }
    });
    answer.end(match ending {
        Ok(ending) => ending,
        Err(Stopped::Cancelled) => Ending::Cancelled,
        Err(Stopped::Failed(reply)) => Ending::Failed(reply),
    });
}

/// How a design answers: not begun (a reply to send), or a stream begun.
struct Answer {
    begin: Option<oneshot::Sender<Begin>>,
    events: Option<Events>,
    /// The design's turn and slot, held until the answer has been sent.
    running: Arc<dyn std::any::Any + Send + Sync>,
}

impl Answer {
    /// Begin the event stream, with its `start` event.
    fn stream(&mut self, state: &State, flag: &Cancel, prepared: &crate::design::Prepared) {
        let (sender, receiver) = mpsc::channel(EVENT_QUEUE);
        let hold: Hold = Box::new(Arc::clone(&self.running));
        if let Some(begin) = self.begin.take() {
            let _ = begin.send(Begin::Stream(receiver, hold));
        }
        let stream = self.events.insert(Events {
            sender,
            flag: flag.clone(),
            stall: state.config.write_stall,
        });
        let start = json!({
            "max_iterations": prepared.spec.solver.max_iterations,
            "knots": prepared.design.knots(),
            "rms_unit": prepared.design.error_unit().as_str(),
        });
        stream.send("start", &start);
    }

    /// The reply, or the stream's last event.
    fn end(self, ending: Ending) {
        match (self.begin, self.events) {
            (Some(begin), _) => {
                let reply = match ending {
                    Ending::Done(v) => Reply::json(200, &v),
                    Ending::Cancelled => refused(Refused::Superseded),
                    Ending::Failed(reply) => reply,
                };
                let _ = begin.send(Begin::Reply(reply, Some(Box::new(self.running))));
            }
            (None, Some(stream)) => {
                let (event, data) = match ending {
                    Ending::Done(v) => ("result", v),
                    Ending::Cancelled => (
                        "cancelled",
                        json!({"error": "superseded by a newer design from this client"}),
                    ),
                    Ending::Failed(reply) => (
                        "error",
                        json!({"status": reply.status(), "body": reply.body_json()}),
                    ),
                };
                stream.send_last(event, &data);
            }
            (None, None) => {}
        }
    }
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

/// A stream's sending end: a bounded queue the body reads from.
struct Events {
    sender: mpsc::Sender<Bytes>,
    flag: Cancel,
    /// How long the last event waits for room (then the reader is taken as gone).
    stall: Duration,
}

impl Events {
    /// One server-sent event, waiting for room while the design is wanted;
    /// false (and the flag raised) when the reader has gone.
    fn send(&self, event: &str, data: &Value) -> bool {
        self.push(event, data, None)
    }

    /// The last event: waits for room however the flag stands, at most `stall`.
    fn send_last(&self, event: &str, data: &Value) {
        self.push(event, data, Some(Instant::now() + self.stall));
    }

    fn push(&self, event: &str, data: &Value, last: Option<Instant>) -> bool {
        let mut item = Bytes::from(format!("event: {event}\ndata: {data}\n\n"));
        loop {
            match self.sender.try_send(item) {
                Ok(()) => return true,
                Err(mpsc::error::TrySendError::Closed(_)) => {
                    self.flag.cancel();
                    return false;
                }
                Err(mpsc::error::TrySendError::Full(back)) => {
                    let give_up = match last {
                        None => self.flag.is_cancelled(),
                        Some(deadline) => Instant::now() >= deadline,
                    };
                    if give_up {
                        return false;
                    }
                    item = back;
                    std::thread::sleep(LOOK);
                }
            }
        }
    }
}

/// Receives the solver's iterations: sends each as an event with the
/// iterate's outline (when streaming), and stops the solve when a newer
/// design of the same client arrives or the client has gone.
struct Progress<'a> {
    events: Option<&'a Events>,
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
        events: Option<&'a Events>,
        prepared: &'a crate::design::Prepared,
        ticket: &'a Ticket,
    ) -> Progress<'a> {
        Progress {
            events,
            design: &prepared.design,
            units: prepared.design.stage_units(),
            ticket,
            broken: false,
            began: Instant::now(),
            first_event: None,
            events_s: 0.0,
        }
    }
}

impl Observer for Progress<'_> {
    fn observe(&mut self, it: &Iteration) {
        let Some(events) = self.events.filter(|_| !self.broken) else {
            return;
        };
        let clock = Instant::now();
        let data = api::iteration_json(it, self.design, self.units.of(it.stage));
        self.broken = !events.send("iteration", &data);
        self.events_s += clock.elapsed().as_secs_f64();
        self.first_event
            .get_or_insert_with(|| self.began.elapsed().as_secs_f64() * 1e3);
    }

    fn interrupted(&mut self) -> bool {
        self.broken || self.ticket.superseded() || self.ticket.flag().is_cancelled()
    }
}
