//! A response's body as hyper sends it: bytes already made, or an event
//! stream fed by a solve. It holds what must live until the answer has
//! been delivered (a solve slot), and a stream that ends before its last
//! event (the client went away) raises its solve's flag.

use std::any::Any;
use std::convert::Infallible;
use std::pin::Pin;
use std::task::{Context, Poll};

use hyper::body::{Body, Bytes, Frame, SizeHint};
use tokio::sync::mpsc::Receiver;

use crate::cancel::Cancel;

/// Something held until the body has been sent or dropped (a solve slot).
pub type Hold = Box<dyn Any + Send>;

/// The most bytes handed to the connection at once.
const FRAME_BYTES: usize = 64 << 10;

enum Source {
    /// The rest of a finished answer.
    Bytes(Bytes),
    /// Events as a solve makes them; the channel's bound bounds what waits.
    Events(Receiver<Bytes>),
}

/// A response body.
pub struct Outgoing {
    source: Source,
    hold: Option<Hold>,
    /// Raised if the body is dropped before its end.
    flag: Option<Cancel>,
}

impl Outgoing {
    /// A finished answer.
    pub fn bytes(bytes: impl Into<Bytes>, hold: Option<Hold>) -> Outgoing {
        Outgoing {
            source: Source::Bytes(bytes.into()),
            hold,
            flag: None,
        }
    }

    /// An event stream from `events`; `flag` is raised if the client goes
    /// before the stream ends.
    pub fn events(events: Receiver<Bytes>, hold: Hold, flag: Cancel) -> Outgoing {
        Outgoing {
            source: Source::Events(events),
            hold: Some(hold),
            flag: Some(flag),
        }
    }

    /// The whole body has been handed to the connection: let go of what it holds.
    fn finish(&mut self) {
        self.hold = None;
        self.flag = None;
    }
}

impl Body for Outgoing {
    type Data = Bytes;
    type Error = Infallible;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Infallible>>> {
        let this = self.get_mut();
        let next = match &mut this.source {
            Source::Bytes(rest) if rest.is_empty() => None,
            Source::Bytes(rest) => Some(rest.split_to(rest.len().min(FRAME_BYTES))),
            Source::Events(events) => match events.poll_recv(cx) {
                Poll::Pending => return Poll::Pending,
                Poll::Ready(event) => event,
            },
        };
        if next.is_none() {
            this.finish();
        }
        Poll::Ready(next.map(|bytes| Ok(Frame::data(bytes))))
    }

    fn is_end_stream(&self) -> bool {
        matches!(&self.source, Source::Bytes(rest) if rest.is_empty())
    }

    fn size_hint(&self) -> SizeHint {
        match &self.source {
            Source::Bytes(rest) => SizeHint::with_exact(rest.len() as u64),
            Source::Events(_) => SizeHint::default(),
        }
    }
}

impl Drop for Outgoing {
    fn drop(&mut self) {
        if let Some(flag) = &self.flag {
            flag.cancel();
        }
    }
}
