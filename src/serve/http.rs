//! The HTTP side: a request's head checked (Host, Origin, token) and
//! routed, its body read within the cap, the budget and the time limit,
//! and the answers: JSON, the page's files, export bytes.

use std::sync::Arc;
use std::time::Instant;

use hyper::body::{Body as _, Incoming};
use hyper::{Method, Request, Response};
use tokio::sync::OwnedSemaphorePermit;

use super::assets;
use super::body::Outgoing;
use super::message::{Head, Received, Reply};
use super::state::State;
use super::work;

/// Answer one request.
pub async fn handle(request: Request<Incoming>, state: Arc<State>) -> Response<Outgoing> {
    let arrived = Instant::now();
    let (parts, body) = request.into_parts();
    let head = Head {
        method: parts.method,
        path: parts.uri.path().to_string(),
        query: parts.uri.query().unwrap_or("").to_string(),
        headers: parts.headers,
        version: parts.version,
    };
    let host = head.header("Host");
    let origin = head.header("Origin");
    let api = head.path.starts_with("/api/");
    let checked = state
        .guard
        .check_site(host.as_deref(), origin.as_deref())
        .and_then(|()| {
            if api {
                let token = head
                    .header("X-Kinshape-Token")
                    .or_else(|| head.query_value("token").map(str::to_string));
                state.guard.check_token(token.as_deref())
            } else {
                Ok(())
            }
        });
    match checked {
        Err(denied) => Reply::error(denied.status(), &denied.message())
            .closing()
            .into_response(None),
        Ok(()) => route(head, body, state, arrived).await,
    }
}

fn page(path: &str) -> Reply {
    match assets::asset(path) {
        Some((content_type, bytes)) => Reply::new(200, content_type, bytes.into_owned())
            .with(
                "Content-Security-Policy",
                "default-src 'self'; img-src 'self' data: blob:; frame-ancestors 'none'",
            )
            .with("X-Frame-Options", "DENY"),
        None => Reply::error(404, &format!("no page {path}")),
    }
}

async fn route(
    head: Head,
    body: Incoming,
    state: Arc<State>,
    arrived: Instant,
) -> Response<Outgoing> {
    let path = head.path.as_str();
    let api = matches!(path, "/api/design" | "/api/simulate" | "/api/export");
    let refused = match head.method {
        Method::GET if !api => return page(path).into_response(None),
        Method::POST if api => None,
        _ if api => Some(Reply::error(405, "expected POST")),
        _ => Some(Reply::error(404, &format!("no endpoint {path}"))),
    };
    if let Some(reply) = refused {
        return reply.closing().into_response(None);
    }
    let order = if path == "/api/design" {
        match work::DesignOrder::of(&head) {
            Ok(order) => Some(order),
            Err(reply) => return reply.closing().into_response(None),
        }
    } else {
        None
    };
    let received = match read_body(body, &state).await {
        Ok(received) => received,
        Err(reply) => return reply.closing().into_response(None),
    };
    match (path, order) {
        ("/api/design", Some(order)) => work::design(state, order, received, arrived).await,
        ("/api/simulate", _) => work::simulate(state, received).await,
        _ => work::export(state, received).await,
    }
}

/// The body as text: refused with 413 past the cap (before any byte is
/// read when the length is declared), 408 past the time limit, 503 when
/// the bodies held at once would pass the budget.
async fn read_body(body: Incoming, state: &State) -> Result<Received, Reply> {
    let cap = state.config.max_body;
    let too_large = || {
        Reply::error(
            413,
            &format!("expected a body of at most {cap} bytes (the designer's body cap)"),
        )
    };
    let declared = body.size_hint().lower();
    if declared > cap as u64 {
        return Err(too_large());
    }
    let reading = async {
        let mut body = std::pin::pin!(body);
        let mut bytes = Vec::with_capacity(declared as usize);
        let mut budget: Option<OwnedSemaphorePermit> = None;
        while let Some(frame) = std::future::poll_fn(|cx| body.as_mut().poll_frame(cx)).await {
            let frame =
                frame.map_err(|e| Reply::error(400, &format!("could not read the body: {e}")))?;
            let Ok(data) = frame.into_data() else {
                continue; // trailers
            };
            if bytes.len() + data.len() > cap {
                return Err(too_large());
            }
            let share = u32::try_from(data.len()).unwrap_or(u32::MAX);
            let permit = Arc::clone(&state.bodies)
                .try_acquire_many_owned(share)
                .map_err(|_| {
                    Reply::error(
                        503,
                        "the server holds too many request bodies at once: try again",
                    )
                })?;
            match &mut budget {
                Some(held) => held.merge(permit),
                None => budget = Some(permit),
            }
            bytes.extend_from_slice(&data);
        }
        let text =
            String::from_utf8(bytes).map_err(|_| Reply::error(400, "expected a UTF-8 body"))?;
        Ok(Received {
            text,
            _budget: budget,
        })
    };
    let limit = state.config.body_timeout;
    tokio::time::timeout(limit, reading)
        .await
        .unwrap_or_else(|_| {
            Err(Reply::error(
                408,
                &format!(
                    "the body did not arrive within {} s (the designer's body time limit)",
                    limit.as_secs_f64()
                ),
            ))
        })
}
