//! The live bus: each subscriber (a ROS 2 node, a Foxglove server, the display) gets its own
//! bounded queue of the loop's records. The loop only ever `try_send`s: a subscriber that falls
//! behind loses records (counted), the loop never waits. Subscribers collect their records by
//! polling ([`drain_every`]) rather than blocking on the queue, so that a send never has a
//! sleeping thread to wake (a system call on the loop's path).

use crate::log::Record;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, TrySendError, sync_channel};
use std::time::Duration;

struct Subscriber {
    name: &'static str,
    tx: SyncSender<Record>,
    dropped: AtomicU64,
}

/// The loop's end of the live views.
#[derive(Default)]
pub struct Bus {
    subs: Vec<Subscriber>,
}

impl Bus {
    /// A bus without subscribers.
    pub fn new() -> Bus {
        Bus::default()
    }

    /// A new subscriber `name` whose queue holds `capacity` records.
    pub fn subscribe(&mut self, name: &'static str, capacity: usize) -> Receiver<Record> {
        let (tx, rx) = sync_channel(capacity.max(1));
        self.subs.push(Subscriber {
            name,
            tx,
            dropped: AtomicU64::new(0),
        });
        rx
    }

    /// No subscriber.
    pub fn is_empty(&self) -> bool {
        self.subs.is_empty()
    }

    /// Offers `r` to every subscriber without waiting (a full or closed queue counts a drop).
    pub fn publish(&self, r: &Record) {
        for s in &self.subs {
            match s.tx.try_send(r.clone()) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                    s.dropped.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
    }

    /// Records each subscriber could not take, by name.
    pub fn dropped(&self) -> Vec<(&'static str, u64)> {
        self.subs
            .iter()
            .map(|s| (s.name, s.dropped.load(Ordering::Relaxed)))
            .collect()
    }
}

/// A subscriber's loop: every `period`, hands each queued record to `f`, until the bus is gone
/// (the loop has ended) or `stop` is set; either way what was queued by then is handed over.
pub fn drain_every(
    rx: &Receiver<Record>,
    period: Duration,
    stop: &AtomicBool,
    mut f: impl FnMut(Record),
) {
    loop {
        loop {
            match rx.try_recv() {
                Ok(r) => f(r),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return,
            }
        }
        if stop.load(Ordering::Relaxed) {
            return;
        }
        std::thread::sleep(period);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(k: u32) -> Record {
        Record::Event {
            t: f64::from(k),
            kind: "test",
            text: k.to_string(),
        }
    }

    #[test]
    fn a_slow_subscriber_loses_records_counted_and_the_others_get_all() {
        let mut bus = Bus::new();
        let fast = bus.subscribe("fast", 100);
        let slow = bus.subscribe("slow", 2);
        for k in 0..10 {
            bus.publish(&event(k));
        }
        assert_eq!(fast.try_iter().count(), 10);
        assert_eq!(slow.try_iter().count(), 2);
        assert_eq!(bus.dropped(), vec![("fast", 0), ("slow", 8)]);
    }

    #[test]
    fn drain_every_hands_over_everything_then_ends_with_the_bus() {
        let mut bus = Bus::new();
        let rx = bus.subscribe("view", 100);
        for k in 0..5 {
            bus.publish(&event(k));
        }
        drop(bus);
        let mut got = Vec::new();
        drain_every(
            &rx,
            Duration::from_millis(1),
            &AtomicBool::new(false),
            |r| {
                if let Record::Event { t, .. } = r {
                    got.push(t);
                }
            },
        );
        assert_eq!(got, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn a_gone_subscriber_never_blocks_the_publisher() {
        let mut bus = Bus::new();
        drop(bus.subscribe("gone", 1));
        bus.publish(&event(1));
        assert_eq!(bus.dropped(), vec![("gone", 1)]);
    }
}
