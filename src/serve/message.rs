//! A request as the handlers read it (its head, its body read whole) and an
//! answer before it is sent: what the routing and the computations share.

use hyper::header::HeaderMap;
use hyper::{Method, Response, Version};
use serde_json::{json, Value};
use tokio::sync::OwnedSemaphorePermit;

use super::body::{Hold, Outgoing};
use crate::error::Error;

/// An answer before it is sent.
pub struct Reply {
    status: u16,
    content_type: &'static str,
    headers: Vec<(&'static str, String)>,
    body: Vec<u8>,
    close: bool,
}

impl Reply {
    /// An answer with the headers every answer carries: no caching, no
    /// sniffing, no referrer (the page's URL holds the token).
    pub fn new(status: u16, content_type: &'static str, body: Vec<u8>) -> Reply {
        Reply {
            status,
            content_type,
            headers: Vec::new(),
            body,
            close: false,
        }
    }

    /// A JSON answer.
    pub fn json(status: u16, value: &Value) -> Reply {
        Reply::new(status, "application/json", value.to_string().into_bytes())
    }

    /// `{"error": …}` with a status.
    pub fn error(status: u16, message: &str) -> Reply {
        Reply::json(status, &json!({ "error": message }))
    }

    /// With one more header.
    pub fn with(mut self, name: &'static str, value: impl Into<String>) -> Reply {
        self.headers.push((name, value.into()));
        self
    }

    /// Closing the connection after it (its request's body was not read).
    pub(super) fn closing(mut self) -> Reply {
        self.close = true;
        self
    }

    /// The status.
    pub fn status(&self) -> u16 {
        self.status
    }

    /// The body, as JSON (`null` if it is none).
    pub fn body_json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or(Value::Null)
    }

    /// The response, its body holding `hold` until it has been sent.
    pub fn into_response(self, hold: Option<Hold>) -> Response<Outgoing> {
        let mut response = Response::builder()
            .status(self.status)
            .header("Content-Type", self.content_type)
            .header("Cache-Control", "no-store")
            .header("X-Content-Type-Options", "nosniff")
            .header("Referrer-Policy", "no-referrer");
        for (name, value) in &self.headers {
            response = response.header(*name, value.as_str());
        }
        if self.close {
            response = response.header("Connection", "close");
        }
        response
            .body(Outgoing::bytes(self.body, hold))
            .unwrap_or_else(|_| {
                // Only a header value of this module's own could fail; none does.
                Response::new(Outgoing::bytes(Vec::new(), None))
            })
    }
}

/// An error of the library as a status and JSON: the CLI's one-line
/// message, and for bad input its origin, field path and message apart
/// (the page puts the message beside the control of that field). Bad input
/// is 400; a computation that failed on valid input is 422.
pub fn library_error(e: &Error) -> Reply {
    let text = e.to_string();
    match e {
        Error::Input(i) => Reply::json(
            400,
            &json!({
                "error": text,
                "origin": i.origin,
                "field": i.field,
                "message": crate::error::shorten_numbers(&i.message),
            }),
        ),
        Error::Io { .. } => Reply::error(400, &text),
        Error::Numerical(_) => Reply::error(422, &text),
    }
}

/// A request's head, as the handlers read it.
pub struct Head {
    pub(super) method: Method,
    pub(super) path: String,
    pub(super) query: String,
    pub(super) headers: HeaderMap,
    pub(super) version: Version,
}

impl Head {
    /// A header's value; bytes that are not ASCII come out as U+FFFD (so
    /// they fail every check a value must pass, with the check's message).
    pub fn header(&self, name: &str) -> Option<String> {
        self.headers
            .get(name)
            .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned())
    }

    /// The value of `key` in the query string (no percent-decoding:
    /// tokens, client ids and flags are plain ASCII).
    pub fn query_value(&self, key: &str) -> Option<&str> {
        self.query
            .split('&')
            .filter_map(|pair| pair.split_once('='))
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v)
    }

    /// Chunked answers (event streams) need HTTP/1.1.
    pub fn chunked(&self) -> bool {
        self.version >= Version::HTTP_11
    }
}

/// A request body read whole, with its share of the body budget.
pub struct Received {
    /// The body.
    pub text: String,
    pub(super) _budget: Option<OwnedSemaphorePermit>,
}
