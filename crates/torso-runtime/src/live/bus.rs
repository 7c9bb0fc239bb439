//! The live bus: each subscriber (a ROS 2 node, a Foxglove server, the display) gets its own
//! bounded queue of the loop's records. The loop only ever `try_send`s: a subscriber that falls
//! behind loses records (counted), the loop never waits.

use crate::log::Record;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};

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
    fn a_gone_subscriber_never_blocks_the_publisher() {
        let mut bus = Bus::new();
        drop(bus.subscribe("gone", 1));
        bus.publish(&event(1));
        assert_eq!(bus.dropped(), vec![("gone", 1)]);
    }
}
