//! The drive watchdog on a manual clock: the test moves time and asks the thread to check
//! (`check_now` returns once it has), so nothing here sleeps or depends on timing.

use std::sync::mpsc::{self, Receiver};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use torso_io::adda::clock::{ManualClock, MonotonicClock};
use torso_io::adda::watchdog::{CheckOutcome, Options, WatchdogEvent};
use torso_io::adda::{Drive, RecordingDrive, Watchdog};

const TIMEOUT: Duration = Duration::from_millis(100);

struct Rig {
    wd: Watchdog,
    drive: Arc<Mutex<RecordingDrive>>,
    clock: ManualClock,
    events: Receiver<WatchdogEvent>,
}

fn rig() -> Rig {
    let drive = Arc::new(Mutex::new(RecordingDrive::default()));
    let clock = ManualClock::new();
    let (tx, events) = mpsc::channel();
    let options = Options {
        // Only explicit checks: the periodic one would not come within a test's lifetime.
        check_period: Some(Duration::from_secs(3600)),
        events: Some(tx),
    };
    let wd = Watchdog::spawn_with(TIMEOUT, drive.clone(), Arc::new(clock.clone()), options)
        .expect("spawn");
    Rig {
        wd,
        drive,
        clock,
        events,
    }
}

impl Rig {
    fn drive(&self) -> std::sync::MutexGuard<'_, RecordingDrive> {
        self.drive.lock().expect("drive lock")
    }

    fn check(&self) -> CheckOutcome {
        self.wd.check_now().expect("watchdog thread alive")
    }

    /// Events sent so far (all of a check's events are sent before `check_now` returns).
    fn events(&self) -> Vec<WatchdogEvent> {
        self.events.try_iter().collect()
    }
}

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

#[test]
fn a_fed_loop_is_left_alone() {
    let r = rig();
    r.drive().send(0.5, 0.0).expect("send");
    r.clock.advance(ms(99));
    assert_eq!(r.check(), CheckOutcome::Fed);
    r.wd.feed();
    r.clock.advance(ms(99));
    assert_eq!(r.check(), CheckOutcome::Fed);
    assert_eq!((r.wd.tripped(), r.drive().neutrals()), (0, 0));
    assert!(!r.drive().is_neutral());
    assert_eq!(r.events(), vec![]);
}

#[test]
fn a_starved_loop_trips_and_the_drive_goes_neutral() {
    let r = rig();
    r.drive().send(0.5, 0.0).expect("send");
    r.clock.advance(TIMEOUT);
    assert_eq!(
        r.check(),
        CheckOutcome::Starved {
            first: true,
            neutral: Ok(())
        }
    );
    assert!(r.drive().is_neutral());
    assert_eq!((r.wd.tripped(), r.wd.is_starved()), (1, true));
    assert_eq!(
        r.events(),
        vec![WatchdogEvent::Tripped {
            since_feed: TIMEOUT
        }]
    );
}

#[test]
fn neutral_is_reasserted_until_fed_again() {
    let r = rig();
    r.clock.advance(ms(150));
    r.check();
    // Something moves the drive while the loop is still stalled.
    r.drive().send(0.7, 0.3).expect("send");
    r.clock.advance(ms(10));
    assert_eq!(
        r.check(),
        CheckOutcome::Starved {
            first: false,
            neutral: Ok(())
        }
    );
    assert!(r.drive().is_neutral());
    assert_eq!((r.wd.tripped(), r.drive().neutrals()), (1, 2));

    r.wd.feed();
    assert_eq!(r.check(), CheckOutcome::Fed);
    assert!(!r.wd.is_starved());
    r.drive().send(0.3, 0.0).expect("send");
    assert_eq!(r.check(), CheckOutcome::Fed);
    assert!(!r.drive().is_neutral(), "fed: the loop's command stands");

    r.clock.advance(TIMEOUT);
    assert!(matches!(
        r.check(),
        CheckOutcome::Starved { first: true, .. }
    ));
    assert_eq!(r.wd.tripped(), 2);
    assert_eq!(
        r.events(),
        vec![
            WatchdogEvent::Tripped {
                since_feed: ms(150)
            },
            WatchdogEvent::Reasserted {
                since_feed: ms(160)
            },
            WatchdogEvent::Recovered,
            WatchdogEvent::Tripped {
                since_feed: TIMEOUT
            },
        ]
    );
}

#[test]
fn a_failing_neutral_is_reported() {
    let r = rig();
    r.drive().fail_neutral(true);
    r.clock.advance(TIMEOUT);
    match r.check() {
        CheckOutcome::Starved {
            first: true,
            neutral: Err(_),
        } => {}
        other => panic!("expected a failed neutral, got {other:?}"),
    }
    let events = r.events();
    assert!(matches!(
        events.as_slice(),
        [
            WatchdogEvent::Tripped { .. },
            WatchdogEvent::NeutralFailed(_)
        ]
    ));
}

#[test]
fn dropping_the_watchdog_leaves_the_drive_neutral() {
    let r = rig();
    r.drive().send(0.5, 0.0).expect("send");
    let Rig {
        wd, drive, events, ..
    } = r;
    drop(wd);
    let d = drive.lock().expect("lock");
    assert!(d.is_neutral());
    assert_eq!(d.neutrals(), 1);
    assert_eq!(
        events.try_iter().collect::<Vec<_>>(),
        vec![WatchdogEvent::Stopped]
    );
}

#[test]
fn feeding_takes_no_lock_and_works_from_another_thread() {
    let r = rig();
    let feeder = r.wd.feeder();
    r.clock.advance(ms(90));
    {
        // The drive's lock is held: a feed that took it would deadlock here.
        let _held = r.drive();
        r.wd.feed();
    }
    r.clock.advance(ms(90));
    thread::spawn(move || feeder.feed())
        .join()
        .expect("feeder thread");
    r.clock.advance(ms(90));
    assert_eq!(r.check(), CheckOutcome::Fed);
}

#[test]
fn on_the_real_clock_an_unfed_watchdog_trips() {
    let drive = Arc::new(Mutex::new(RecordingDrive::default()));
    drive.lock().expect("lock").send(1.0, 0.0).expect("send");
    let (tx, events) = mpsc::channel();
    let options = Options {
        check_period: None,
        events: Some(tx),
    };
    let wd = Watchdog::spawn_with(
        ms(5),
        drive.clone(),
        Arc::new(MonotonicClock::new()),
        options,
    )
    .expect("spawn");
    // Waits for the event; the bound only keeps a broken watchdog from hanging the test.
    let first = events
        .recv_timeout(Duration::from_secs(60))
        .expect("a trip");
    assert!(matches!(first, WatchdogEvent::Tripped { since_feed } if since_feed >= ms(5)));
    assert!(drive.lock().expect("lock").is_neutral());
    assert!(wd.tripped() >= 1);
}
