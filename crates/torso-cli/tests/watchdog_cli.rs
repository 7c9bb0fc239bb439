//! A crash must not leave the wheelchair driving: `torso emulate` serves the emulated device
//! from a process of its own, `torso run --source emulator` drives it through the hardware
//! source, and each test ends that `torso run` while the device drives (SIGKILL, an abort, a
//! SIGSTOP, a panic in the loop thread, a stalled loop) and waits for the emulator to report
//! the drive's input in neutral. Everything is synchronised on what the two processes print;
//! the one timing assertion is the functional bound, on the emulator's `CLOCK_MONOTONIC`
//! stamps: neutral within the circuit's timeout of the last heartbeat edge, plus a margin for
//! a loaded machine.
//!
//! The emulated circuit retriggers on rising edges only, as the README's 74HC123 does. The
//! tests after the crashes break the heartbeat's path outside torso (its wire, for half a
//! second: the circuit drops the drive and enables it again when the edges arrive) and stall
//! the loop just under and over the circuit's timeout: each time the drive's input must not
//! move again for the rest of the run (torso latched an e-stop; nothing resets it). Then a
//! sensor reader's panic ends the run with an error once the drive is at rest, a second
//! `torso run` on the board is told another holds it, and a run whose emulator is killed says
//! what the DAC was last given.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

/// The circuit's timeout of the defaults (`[hardware] heartbeat_timeout_s`).
const TIMEOUT_NS: u64 = 200_000_000;
/// How late the emulator's own watcher thread may notice on a loaded 2-core machine.
const MARGIN_NS: u64 = 300_000_000;
/// Long enough for anything that does happen; reaching it is a failure, not a wait.
const PATIENCE: Duration = Duration::from_secs(90);

fn now_ns() -> u64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Lines a child prints, on a thread, as a channel.
fn lines(r: impl std::io::Read + Send + 'static) -> Receiver<String> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for l in BufReader::new(r).lines() {
            let Ok(l) = l else { break };
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    rx
}

/// A running `torso emulate`, killed when dropped.
struct Emulator {
    child: Child,
    events: Receiver<String>,
    seen: Vec<Value>,
    socket: PathBuf,
    _dir: tempfile::TempDir,
}

impl Emulator {
    fn start() -> Emulator {
        Self::start_with(false)
    }

    /// With `commands`, faults are injected through its stdin ([`Emulator::inject`]).
    fn start_with(commands: bool) -> Emulator {
        Self::start_args(commands, &[])
    }

    /// The same with more arguments of `torso emulate`.
    fn start_args(commands: bool, extra: &[&str]) -> Emulator {
        let dir = tempfile::tempdir().unwrap();
        let socket = dir.path().join("emu.sock");
        let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
            .args(["emulate", "--socket", socket.to_str().unwrap()])
            .args(commands.then_some("--commands"))
            .args(extra)
            .stdin(if commands {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawn torso emulate");
        let events = lines(child.stdout.take().unwrap());
        let mut e = Emulator {
            child,
            events,
            seen: Vec::new(),
            socket,
            _dir: dir,
        };
        e.next("ready");
        e
    }

    /// The next event.
    fn next_any(&mut self) -> Value {
        let line = self
            .events
            .recv_timeout(PATIENCE)
            .unwrap_or_else(|_| panic!("no more events; so far: {:?}", self.seen));
        let v: Value = serde_json::from_str(&line).expect("a JSON line");
        self.seen.push(v.clone());
        v
    }

    /// The next event of `kind` (the ones before it are kept in `seen`).
    fn next(&mut self, kind: &str) -> Value {
        loop {
            let v = self.next_any();
            if v["event"] == kind {
                return v;
            }
        }
    }

    /// The next event of each of two kinds the emulator reports on the same tick, in whichever
    /// order they come (the circuit's `expired` and the drive's `neutral` are 15 µs apart, and
    /// either may be written first).
    fn next_both(&mut self, a: &str, b: &str) -> (Value, Value) {
        let (mut first, mut second) = (None, None);
        while first.is_none() || second.is_none() {
            let v = self.next_any();
            if v["event"] == a && first.is_none() {
                first = Some(v);
            } else if v["event"] == b && second.is_none() {
                second = Some(v);
            }
        }
        (first.unwrap_or_default(), second.unwrap_or_default())
    }

    /// A fault outside torso, as a line on its stdin; returns its `fault` event.
    fn inject(&mut self, command: &str) -> Value {
        use std::io::Write as _;
        let stdin = self.child.stdin.as_mut().expect("started with commands");
        writeln!(stdin, "{command}").unwrap();
        stdin.flush().unwrap();
        self.next("fault")
    }

    /// Every event up to the next `disconnected` (the run ended), for a check on each.
    fn until_disconnected(&mut self) -> Vec<Value> {
        let mut got = Vec::new();
        loop {
            let v = self.next_any();
            let end = v["event"] == "disconnected";
            got.push(v);
            if end {
                return got;
            }
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A `torso run --source emulator` with its stderr lines.
struct Run {
    child: Child,
    stderr: Receiver<String>,
    stdout: Option<Receiver<String>>,
    said: Vec<String>,
}

impl Run {
    /// Starts `torso run --source emulator SOCKET EXTRA...`, keeping its stdout (the end
    /// report) when asked.
    fn spawn(socket: &Path, extra: &[&str], keep_stdout: bool) -> Run {
        let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
            .args(["run", "--source", "emulator", socket.to_str().unwrap()])
            .args(extra)
            .stdout(if keep_stdout {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn torso run");
        let stderr = lines(child.stderr.take().unwrap());
        let stdout = child.stdout.take().map(lines);
        Run {
            child,
            stderr,
            stdout,
            said: Vec::new(),
        }
    }

    /// [`Run::wait`], and the stdout.
    fn wait_with_stdout(mut self) -> (std::process::ExitStatus, String, String) {
        let out = self.stdout.take().expect("started with stdout");
        let (status, said) = self.wait();
        let mut printed = Vec::new();
        while let Ok(l) = out.recv_timeout(Duration::from_secs(5)) {
            printed.push(l);
        }
        (status, said, printed.join("\n"))
    }

    /// Waits for a status line that shows the controller driving; `Err` with what it said when
    /// a status line shows a latched fault first.
    fn wait_driving(&mut self) -> Result<(), String> {
        loop {
            let l = self
                .stderr
                .recv_timeout(PATIENCE)
                .unwrap_or_else(|_| panic!("torso run never drove: {:?}", self.said));
            self.said.push(l.clone());
            let status = l.trim_start().starts_with("t ");
            if status && l.contains("driving") {
                return Ok(());
            }
            if status && l.contains(" fault ") {
                return Err(self.said.join("\n"));
            }
        }
    }

    /// A run that drives. On a loaded 2-core machine a run's first steps can overrun or its
    /// first samples come late, and the controller latches SAF-4 before it ever drives (with
    /// no reset to clear it): such a run is stopped and started again, up to three times.
    fn driving(socket: &Path, extra: &[&str], keep_stdout: bool) -> Run {
        for attempt in 1.. {
            let mut run = Self::spawn(socket, extra, keep_stdout);
            match run.wait_driving() {
                Ok(()) => return run,
                Err(said) if attempt < 3 => {
                    eprintln!("attempt {attempt} latched a fault before driving: {said}");
                }
                Err(said) => panic!("torso run never drove in three starts: {said}"),
            }
        }
        unreachable!()
    }

    fn signal(&self, sig: &str) -> u64 {
        let t = now_ns();
        let ok = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill {sig}");
        t
    }

    /// Waits for the process to end; its status and everything it said on stderr.
    fn wait(mut self) -> (std::process::ExitStatus, String) {
        let status = self.child.wait().unwrap();
        self.said.extend(self.stderr.try_iter());
        // The reader thread ends with the pipe: collect what is left.
        while let Ok(l) = self.stderr.recv_timeout(Duration::from_secs(5)) {
            self.said.push(l);
        }
        (status, self.said.join("\n"))
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What the emulator saw when the heartbeat stopped.
struct Stopped {
    /// The circuit's expiry.
    expired: Value,
    /// The drive's last move to neutral: the circuit's (right after the expiry) or, when the
    /// drive was already neutral then, the DAC's own.
    neutral: Value,
}

impl Stopped {
    fn last_edge(&self) -> u64 {
        self.expired["last_heartbeat_ns"].as_u64().unwrap()
    }

    fn neutral_at(&self) -> u64 {
        self.neutral["t_ns"].as_u64().unwrap()
    }
}

/// Reads the emulator's events up to the circuit's first expiry after motion, and checks the
/// bound: the drive's input neutral within the circuit's timeout (plus the margin) of the last
/// heartbeat edge.
fn heartbeat_stopped(emu: &mut Emulator, case: &str) -> Stopped {
    emu.next("driving");
    let mut moving = true;
    let mut last_neutral = None;
    let expired = loop {
        let e = emu.next_any();
        match e["event"].as_str() {
            Some("driving") => moving = true,
            Some("neutral") => {
                moving = false;
                last_neutral = Some(e);
            }
            Some("expired") => break e,
            _ => {}
        }
    };
    let neutral = if moving {
        let n = emu.next_any();
        assert_eq!(
            n["event"], "neutral",
            "the circuit's neutral follows its expiry: {n}"
        );
        n
    } else {
        last_neutral.expect("a neutral after the motion")
    };
    let s = Stopped { expired, neutral };
    let took = s.neutral_at().saturating_sub(s.last_edge());
    eprintln!(
        "{case}: drive neutral ({}) {:.1} ms after the last heartbeat edge",
        s.neutral["cause"],
        took as f64 / 1e6
    );
    assert!(
        took <= TIMEOUT_NS + MARGIN_NS,
        "{case}: neutral {took} ns after the last edge: {}",
        s.neutral
    );
    assert_eq!(
        s.expired["at_ns"].as_u64().unwrap(),
        s.last_edge() + TIMEOUT_NS,
        "the circuit's exact expiry"
    );
    s
}

/// The DAC still holds a deflected joystick: only the circuit made the drive neutral.
fn dac_deflected(n: &Value) -> bool {
    let a = n["dac_a"].as_f64().unwrap();
    let b = n["dac_b"].as_f64().unwrap();
    (a - 2.5).abs() > 1e-3 || (b - 2.5).abs() > 1e-3
}

/// Signals a driving `torso run` with `sig` and checks the emulated drive goes neutral.
fn signalled_while_driving(sig: &str) {
    let mut emu = Emulator::start();
    let run = Run::driving(&emu.socket, &[], false);
    let sent = run.signal(sig);
    let s = heartbeat_stopped(&mut emu, sig);
    assert_eq!(s.neutral["cause"], "watchdog", "{}", s.neutral);
    assert!(
        dac_deflected(&s.neutral),
        "the DAC was left deflected: {}",
        s.neutral
    );
    assert!(s.last_edge() <= sent, "no edge after the signal");
    let took = s.neutral_at().saturating_sub(sent);
    eprintln!(
        "{sig}: {:.1} ms from the signal to neutral",
        took as f64 / 1e6
    );
    assert!(took <= TIMEOUT_NS + MARGIN_NS, "{}", s.neutral);
}

#[test]
fn sigkill_while_driving_the_emulated_drive_is_neutral_within_the_heartbeat_timeout() {
    signalled_while_driving("-KILL");
}

#[test]
fn sigstop_while_driving_the_emulated_drive_is_neutral_within_the_heartbeat_timeout() {
    signalled_while_driving("-STOP");
}

#[test]
fn sigabrt_while_driving_the_emulated_drive_is_neutral_within_the_heartbeat_timeout() {
    signalled_while_driving("-ABRT");
}

/// A `torso run` with an injected fault of the runtime at t = 4 s, once it drives.
fn faulted_while_driving(fault: &str) -> (Stopped, std::process::ExitStatus, String, Emulator) {
    let mut emu = Emulator::start();
    let run = Run::driving(&emu.socket, &["--fault", fault, "--duration", "8"], false);
    let s = heartbeat_stopped(&mut emu, fault);
    let (status, said) = run.wait();
    (s, status, said, emu)
}

#[test]
fn an_abort_in_the_loop_thread_leaves_the_dac_deflected_and_the_circuit_makes_it_neutral() {
    let (s, status, said, _emu) = faulted_while_driving("loop-abort@4");
    assert_eq!(s.neutral["cause"], "watchdog", "{}", s.neutral);
    assert!(dac_deflected(&s.neutral), "{}", s.neutral);
    assert!(!status.success(), "{said}");
    assert!(said.contains("aborting from the control loop"), "{said}");
}

#[test]
fn a_panic_in_the_loop_thread_puts_the_drive_in_neutral_and_ends_the_run_with_an_error() {
    let (s, status, said, _emu) = faulted_while_driving("loop-panic@4");
    // The panic handler wrote neutral to the DAC itself, before the circuit's timeout.
    assert_eq!(s.neutral["cause"], "command", "{}", s.neutral);
    assert!(s.neutral_at() < s.expired["at_ns"].as_u64().unwrap());
    assert_eq!(status.code(), Some(1), "{said}");
    assert!(
        said.contains("the control loop panicked") && said.contains("drive was put in neutral"),
        "{said}"
    );
}

#[test]
fn a_stalled_loop_thread_in_a_live_process_stops_the_heartbeat_and_the_drive() {
    // The process and its other threads live on; only the loop stops (a hang): the circuit
    // sees no edge, since only the loop thread toggles the line.
    // The software watchdog (drive.watchdog_s, 0.1 s) writes neutral first; the circuit
    // expires too, proof that the edges stopped while the process lived.
    let (s, status, said, _emu) = faulted_while_driving("loop-stall@4:1.5");
    assert_eq!(s.neutral["cause"], "command", "{}", s.neutral);
    assert!(s.neutral_at() < s.expired["at_ns"].as_u64().unwrap());
    assert!(status.success(), "{said}");
}

fn t_ns(v: &Value) -> u64 {
    v["t_ns"].as_u64().unwrap()
}

/// The drive's input never moves again: no `driving` event among `after`.
fn never_drives_again(after: &[Value], case: &str) {
    let again: Vec<&Value> = after.iter().filter(|e| e["event"] == "driving").collect();
    assert!(
        again.is_empty(),
        "{case}: the drive's input moved again without a reset and a re-arm: {again:?}"
    );
}

#[test]
fn a_break_in_the_heartbeat_wire_while_driving_is_an_e_stop_and_the_drive_does_not_start_again_when_the_wire_is_back()
 {
    let mut emu = Emulator::start_with(true);
    let run = Run::driving(&emu.socket, &["--duration", "8"], false);
    emu.next("driving");
    // A second torso on the same board is told that another holds it.
    let second = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(["run", "--source", "emulator", emu.socket.to_str().unwrap()])
        .args(["--duration", "1"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success(), "{said}");
    assert!(said.contains("another client holds the board"), "{said}");
    emu.next("refused");
    // The wire from the heartbeat line to the circuit breaks for half a second.
    let cut = emu.inject("heartbeat-cut 0.5");
    let (expired, neutral) = emu.next_both("expired", "neutral");
    assert!(
        expired["at_ns"].as_u64().unwrap() <= t_ns(&cut) + TIMEOUT_NS,
        "the circuit times out within its timeout of the break: {expired}"
    );
    assert_eq!(neutral["cause"], "watchdog", "{neutral}");
    // The wire is back: the edges reach the circuit, which enables the drive again ...
    let back = emu.next("enabled");
    assert!(t_ns(&back) >= t_ns(&cut) + 500_000_000);
    // ... and the drive's input does not move for the rest of the run (seconds more), the
    // rider leaning as before: torso saw the enable drop and latched an e-stop.
    let rest = emu.until_disconnected();
    never_drives_again(&rest, "heartbeat wire cut");
    let (status, said) = run.wait();
    assert!(status.success(), "{said}");
    assert!(said.contains("the drive enable dropped"), "{said}");
    assert!(
        said.contains("estop") && said.contains("(drive: enable dropped 1)"),
        "{said}"
    );
}

/// The loop stalls for `stall` s while driving: from the neutral the stall brought (the
/// software watchdog's, or the circuit's) to the end of the run, the drive's input never
/// moves again. A trial in which the drive was not moving when the stall came (the rider had
/// stopped, or a loaded machine's overruns had stopped the controller) tests nothing and is
/// run again, up to three times.
fn stalled_while_driving(stall: &str) {
    for attempt in 1..=3 {
        match stall_trial(stall) {
            Ok(()) => return,
            Err(why) if attempt < 3 => eprintln!("attempt {attempt}: {why}"),
            Err(why) => panic!("three trials, never moving at the stall: {why}"),
        }
    }
}

fn stall_trial(stall: &str) -> Result<(), String> {
    let mut emu = Emulator::start();
    let fault = format!("loop-stall:{stall}@4");
    let run = Run::driving(&emu.socket, &["--fault", &fault, "--duration", "7"], false);
    emu.next("driving");
    let all = emu.until_disconnected();
    let (status, said) = run.wait();
    assert!(status.success(), "{said}");
    // The first rising edge after the stall came a stall or more after the one before it.
    let stall_ns = (stall.parse::<f64>().unwrap() * 1e9) as u64;
    let gap = all
        .iter()
        .find(|e| e["event"] == "heartbeat_gap" && e["gap_ns"].as_u64().unwrap() >= stall_ns)
        .unwrap_or_else(|| panic!("{fault}: no gap in the heartbeat: {all:?}"));
    let began = t_ns(gap) - gap["gap_ns"].as_u64().unwrap();
    let moving_then = all
        .iter()
        .rfind(|e| t_ns(e) < began && matches!(e["event"].as_str(), Some("driving" | "neutral")))
        .is_none_or(|e| e["event"] == "driving");
    if !moving_then {
        return Err(format!(
            "{fault}: the drive was not moving when the stall came"
        ));
    }
    let stopped = all
        .iter()
        .find(|e| e["event"] == "neutral" && t_ns(e) >= began)
        .unwrap_or_else(|| panic!("{fault}: the stall did not stop the drive: {all:?}"));
    assert!(t_ns(stopped) <= t_ns(gap), "{stopped} {gap}");
    let after: Vec<Value> = all
        .iter()
        .filter(|e| t_ns(e) > t_ns(stopped))
        .cloned()
        .collect();
    never_drives_again(&after, &fault);
    assert!(
        said.contains("the software watchdog forced the drive neutral"),
        "{said}"
    );
    eprintln!(
        "{fault}: stopped by the {} {:.0} ms into the stall; the circuit was {} when the heartbeat resumed",
        if stopped["cause"] == "watchdog" {
            "circuit"
        } else {
            "software watchdog"
        },
        (t_ns(stopped) - began) as f64 / 1e6,
        if gap["was_on"] == true { "on" } else { "off" }
    );
    Ok(())
}

#[test]
fn after_a_loop_stall_of_0_15_s_the_drive_does_not_jump_back_to_its_speed() {
    stalled_while_driving("0.15");
}

#[test]
fn after_a_loop_stall_just_under_the_circuits_timeout_the_drive_does_not_start_again() {
    // With rising-edge retriggering, the last retrigger was up to two periods before the
    // stall: 0.185 s is just under the circuit's 0.2 s, or just over.
    stalled_while_driving("0.185");
}

#[test]
fn after_a_loop_stall_over_the_circuits_timeout_the_re_enabled_circuit_finds_the_drive_neutral() {
    stalled_while_driving("0.21");
}

/// The log's events `(kind, text)`.
fn logged_events(log: &Path) -> Vec<(String, String)> {
    let bytes = std::fs::read(log).expect("the log");
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("a message");
        if m.channel.topic == "/torso/events" {
            let e: Value = serde_json::from_slice(&m.data).expect("event JSON");
            out.push((
                e["kind"].as_str().unwrap_or_default().to_string(),
                e["text"].as_str().unwrap_or_default().to_string(),
            ));
        }
    }
    out
}

#[test]
fn a_panic_in_the_fsr_reader_ends_the_run_with_an_error_once_the_drive_is_at_rest() {
    let mut emu = Emulator::start();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.mcap");
    let run = Run::driving(
        &emu.socket,
        &[
            "--fault",
            "fsr-panic@4",
            "--duration",
            "60",
            "--log",
            log.to_str().unwrap(),
        ],
        false,
    );
    let rest = emu.until_disconnected();
    // The controller's own stop brought the DAC to neutral: not the circuit's doing.
    let last = rest
        .iter()
        .rev()
        .find(|e| e["event"] == "neutral")
        .expect("the drive's input went neutral");
    assert_eq!(last["cause"], "command", "{last}");
    let (status, said) = run.wait();
    assert!(!status.success(), "{said}");
    assert!(
        said.contains(
            "the FSR reader thread has stopped (thread torso-fsr panicked: injected fault"
        ) && said.contains("so that the service manager restarts torso"),
        "{said}"
    );
    let events = logged_events(&log);
    assert!(
        events
            .iter()
            .any(|(k, t)| k == "panic" && t.contains("thread torso-fsr panicked: injected fault")),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|(k, t)| k == "device" && t.contains("the FSR reader thread has stopped")),
        "{events:?}"
    );
}

#[test]
fn a_run_whose_emulator_was_killed_says_what_the_dac_was_last_given() {
    let mut emu = Emulator::start();
    let run = Run::driving(&emu.socket, &["--duration", "60"], true);
    emu.next("driving");
    let _ = emu.child.kill();
    let _ = emu.child.wait();
    let (status, said, out) = run.wait_with_stdout();
    // The IMUs' ports went with the emulator: the run ends with an error, to be restarted.
    assert!(!status.success(), "{said}");
    let drive = out
        .lines()
        .find(|l| l.starts_with("drive: "))
        .unwrap_or_else(|| panic!("a drive line: {out}"));
    assert!(
        drive.contains("the last command that reached the DAC in full: DAC A ")
            && drive.contains("it may still hold it"),
        "{drive}"
    );
}

#[test]
fn the_latching_circuit_needs_arm_and_a_stray_edge_after_a_kill_does_not_enable_the_drive() {
    // The README's latching circuit: the relay closes only from an arm press while torso's
    // heartbeat runs. After a kill -9 the DAC still holds the deflected command, and one stray
    // rising edge on the heartbeat line (a pin floating up, a glitch) must not close it again;
    // the plain circuit would, for its whole timeout.
    let mut emu = Emulator::start_args(true, &["--latching"]);
    emu.inject("arm-down");
    let mut run = Run::spawn(&emu.socket, &[], false);
    let enabled = emu.next("enabled");
    emu.inject("arm-up");
    run.wait_driving().expect("it drives once armed");
    let killed = run.signal("-KILL");
    let s = heartbeat_stopped(&mut emu, "SIGKILL, latching circuit");
    assert_eq!(s.neutral["cause"], "watchdog", "{}", s.neutral);
    assert!(
        dac_deflected(&s.neutral),
        "the DAC still deflected: {}",
        s.neutral
    );
    assert!(t_ns(&enabled) < killed);
    let glitch = emu.inject("heartbeat-glitch");
    // Nothing closes: an `enabled` would come before the next command's event (one queue).
    let after = emu.inject("arm-up");
    let between: Vec<&Value> = emu
        .seen
        .iter()
        .filter(|e| t_ns(e) > t_ns(&glitch) && t_ns(e) < t_ns(&after))
        .collect();
    assert!(
        between
            .iter()
            .all(|e| e["event"] != "enabled" && e["event"] != "driving"),
        "re-enabled after the kill: {between:?}"
    );
}

#[test]
fn an_emulator_that_ends_leaves_a_socket_another_emulator_has_since_taken() {
    let dir = tempfile::tempdir().unwrap();
    let socket = dir.path().join("emu.sock");
    let spawn = || {
        let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
            .args(["emulate", "--socket", socket.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawn torso emulate");
        let events = lines(child.stdout.take().unwrap());
        let ready = events.recv_timeout(PATIENCE).expect("its first event");
        assert!(ready.contains("\"ready\""), "{ready}");
        (child, events)
    };
    let (mut first, _e1) = spawn();
    // Someone removes the path and a second emulator serves there.
    std::fs::remove_file(&socket).unwrap();
    let (mut second, _e2) = spawn();
    let stop = |c: &mut Child| {
        let ok = Command::new("kill")
            .args(["-TERM", &c.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok);
        assert!(c.wait().unwrap().success(), "a clean exit on SIGTERM");
    };
    stop(&mut first);
    assert!(
        socket.exists(),
        "the first emulator removed the second's socket"
    );
    stop(&mut second);
    assert!(!socket.exists(), "the second removes its own");
}
