//! Streams: ordered messages under a key, every one delivered while both
//! hosts are up (congestion control *block*: unlike a board, a stream is
//! not a latest value, and a slow reader holds the writer back rather than
//! lose a message).
//!
//! What the rig sends this way is the CAN traffic between the teleop
//! controller and devices on another host: each frame is a message, and a
//! lost one would be an unexplained loss on the link.

use zenoh::Wait;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;

use crate::error::HostError;
use crate::host::Host;
use crate::keys::check_board_key;

fn transport(e: zenoh::Error) -> HostError {
    HostError::Transport(e.to_string())
}

/// The sending end of a stream.
pub struct StreamOut {
    publisher: Publisher<'static>,
}

impl StreamOut {
    /// Send one message; blocks while the transport's queue is full.
    pub fn send(&self, message: Vec<u8>) -> Result<(), HostError> {
        self.publisher.put(message).wait().map_err(transport)
    }
}

/// The receiving end of a stream: its handler runs on zenoh's thread for
/// every message, in order. Dropping it stops the stream here.
pub struct StreamIn {
    _subscriber: Subscriber<()>,
}

impl Host {
    /// Send messages under `key` (key chunks as for boards).
    pub fn stream_out(&self, key: &str) -> Result<StreamOut, HostError> {
        check_board_key(key)?;
        let publisher = self
            .inner
            .session
            .declare_publisher(self.inner.keys.stream(key))
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(transport)?;
        Ok(StreamOut { publisher })
    }

    /// Take the messages sent under `key` by another host, in order.
    pub fn stream_in(
        &self,
        key: &str,
        handler: impl Fn(&[u8]) + Send + Sync + 'static,
    ) -> Result<StreamIn, HostError> {
        check_board_key(key)?;
        let subscriber = self
            .inner
            .session
            .declare_subscriber(self.inner.keys.stream(key))
            .callback(move |sample| handler(&sample.payload().to_bytes()))
            .wait()
            .map_err(transport)?;
        Ok(StreamIn {
            _subscriber: subscriber,
        })
    }
}
