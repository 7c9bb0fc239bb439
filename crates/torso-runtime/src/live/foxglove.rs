//! The Foxglove live view of `torso run --foxglove ADDR`: the run's records, encoded by the
//! log's own [`Encoder`] into the log's channels (same topics,
//! schemas and bytes as the MCAP file), served over the Foxglove WebSocket protocol by the
//! Foxglove SDK, so the layouts an engineer uses for recordings work live. It runs on its own
//! thread (and the SDK's runtime), fed by the bus; the control loop never waits for it.

use crate::log::Record;
use crate::log::encode::{Encoder, channels};
use crate::log::json::ConfigMsg;
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::Receiver;
use std::thread::JoinHandle;
use std::time::Duration;

/// A live view that could not start.
#[derive(Debug, thiserror::Error)]
pub enum FoxgloveError {
    /// A channel could not be declared.
    #[error("--foxglove: channel {topic}: {message}")]
    Channel {
        /// Its topic.
        topic: &'static str,
        /// What the SDK said.
        message: String,
    },
    /// The server could not bind or start.
    #[error("--foxglove {addr}: cannot serve there: {message}")]
    Start {
        /// The address.
        addr: SocketAddr,
        /// What the SDK said.
        message: String,
    },
    /// The view's thread could not start.
    #[error("--foxglove: cannot start its thread: {0}")]
    Thread(String),
}

/// The running live view; dropping it (after the loop ends) stops the server.
pub struct FoxgloveView {
    addr: SocketAddr,
    thread: Option<JoinHandle<()>>,
    server: Option<foxglove::WebSocketServerHandle>,
    sent: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    /// The SDK context the channels and the server live in (the server holds it weakly).
    _ctx: Arc<Context>,
}

impl FoxgloveView {
    /// Serves at `addr` (port 0: any free port) the records arriving on `rx`; `config` and
    /// `start_ns` are the log's (`/torso/config` and the wall-clock time of step time 0).
    pub fn start(
        addr: SocketAddr,
        rx: Receiver<Record>,
        config: &ConfigMsg,
        start_ns: u64,
    ) -> Result<FoxgloveView, FoxgloveError> {
        let ctx = Context::new();
        let mut by_topic: BTreeMap<&'static str, Arc<RawChannel>> = BTreeMap::new();
        for c in channels() {
            let ch = ctx
                .channel_builder(c.topic)
                .message_encoding(c.message_encoding)
                .schema(Schema::new(
                    c.schema_name.clone(),
                    c.schema_encoding,
                    c.schema.into_bytes(),
                ))
                .build_raw()
                .map_err(|e| FoxgloveError::Channel {
                    topic: c.topic,
                    message: e.to_string(),
                })?;
            by_topic.insert(c.topic, ch);
        }
        let server = WebSocketServer::new()
            .name(format!("torso {}", env!("CARGO_PKG_VERSION")))
            .context(&ctx)
            .bind(addr.ip().to_string(), addr.port())
            .start_blocking()
            .map_err(|e| FoxgloveError::Start {
                addr,
                message: e.to_string(),
            })?;
        let mut bound = addr;
        bound.set_port(server.port());
        let sent = Arc::new(AtomicU64::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let (counter, stopped) = (sent.clone(), stop.clone());
        let config = config.clone();
        let thread = std::thread::Builder::new()
            .name("torso-foxglove".into())
            .spawn(move || forward(rx, &by_topic, &config, start_ns, &counter, &stopped))
            .map_err(|e| FoxgloveError::Thread(e.to_string()))?;
        Ok(FoxgloveView {
            addr: bound,
            thread: Some(thread),
            server: Some(server),
            sent,
            stop,
            _ctx: ctx,
        })
    }

    /// Where it serves (the actual port when 0 was asked for).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Waits until every record of a bus that is gone has been served (the server stays up
    /// until the view is dropped).
    pub fn finish(&mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// Messages handed to the server so far.
    pub fn sent(&self) -> u64 {
        self.sent.load(Ordering::Relaxed)
    }
}

/// The view's thread: encodes each record as the log does and hands it to its channel. The
/// config is sent again every few seconds for clients that connect late (the live protocol
/// keeps no history).
fn forward(
    rx: Receiver<Record>,
    channels: &BTreeMap<&'static str, Arc<RawChannel>>,
    config: &ConfigMsg,
    start_ns: u64,
    sent: &AtomicU64,
    stop: &AtomicBool,
) {
    let mut enc = Encoder::new(start_ns);
    let mut out = Vec::new();
    let mut config_at: Option<u64> = None;
    let mut course: Option<Record> = None;
    crate::live::bus::drain_every(&rx, Duration::from_millis(10), stop, |r| {
        if matches!(r, Record::Course(_)) {
            course = Some(r.clone());
        }
        let now = enc.last_ns();
        if config_at.is_none_or(|at| now.saturating_sub(at) >= 2_000_000_000) {
            config_at = Some(now);
            let _ = enc.config(config, &mut out);
            if let Some(c) = &course {
                let _ = enc.record(c, &mut out);
            }
        }
        if enc.record(&r, &mut out).is_err() {
            out.clear();
            return;
        }
        for m in out.drain(..) {
            if let Some(ch) = channels.get(m.topic) {
                ch.log_with_meta(
                    &m.data,
                    PartialMetadata {
                        log_time: Some(m.log_ns),
                    },
                );
                sent.fetch_add(1, Ordering::Relaxed);
            }
        }
    });
}

impl Drop for FoxgloveView {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}
