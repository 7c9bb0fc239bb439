//! Fault campaigns in the closed loop: a short campaign (10⁶ control steps, the CI's) finds no
//! violation and injects and detects every fault class; the oracle catches a controller whose
//! rules are switched off; the report does not depend on the thread count.

use torso_core::config::{Device, DeviceConfig};
use torso_sim::ride::World;
use torso_sim::ride::campaign::{CampaignReport, CampaignSpec, FaultClass, Mutation, run_campaign};

fn device() -> Device {
    DeviceConfig::default().validate().expect("default device")
}

fn campaign(
    steps: u64,
    seed: u64,
    mutation: Option<Mutation>,
    threads: Option<usize>,
) -> CampaignReport {
    let spec = CampaignSpec {
        steps,
        seed,
        mutation,
        ..CampaignSpec::default()
    };
    run_campaign(&World::default(), &device(), &spec, threads, &|_| {})
}

#[test]
fn a_million_steps_of_faults_break_no_invariant_and_every_class_is_seen() {
    let r = campaign(1_000_000, 1, None, None);
    eprintln!("{}", r.table());
    assert!(r.steps >= 1_000_000);
    assert_eq!(
        r.violation_count,
        0,
        "{:#?}",
        &r.violations[..r.violations.len().min(5)]
    );
    for c in FaultClass::ALL {
        let row = &r.classes[c.name()];
        assert!(row.injected > 0, "{} never injected", c.name());
        if c.must_stop() {
            assert_eq!(row.detected, row.injected, "{}: {row:?}", c.name());
        }
    }
}

#[test]
fn a_controller_that_never_sees_the_faults_breaks_the_invariants() {
    // The rules as good as switched off: every fault that must stop the device goes unseen by
    // the controller, and the oracle must say so.
    let r = campaign(300_000, 2, Some(Mutation::Blind), None);
    assert!(r.violation_count > 0, "{}", r.table());
    let stop_classes = r
        .violations
        .iter()
        .filter_map(|f| f.violation.fault.clone())
        .collect::<std::collections::BTreeSet<_>>();
    assert!(stop_classes.len() >= 3, "{stop_classes:?}");
}

#[test]
fn a_controller_past_its_limits_breaks_the_invariants() {
    let r = campaign(100_000, 3, Some(Mutation::Unlimited), None);
    assert!(
        r.violations.iter().any(|f| f.violation.fault.is_none()),
        "{}",
        r.table()
    );
}

#[test]
fn the_report_is_the_same_whatever_the_thread_count() {
    let one = campaign(150_000, 4, None, Some(1));
    let two = campaign(150_000, 4, None, Some(2));
    assert_eq!(one, two);
}

#[test]
fn a_reset_while_one_fault_hides_another_is_judged_on_what_the_controller_saw() {
    // Seed 1's session 2189 (found at 10⁸ steps): an FSR shorted, then the rider lets go for
    // 1.8 s, which zeroes the shorted channel too; the rider's reset in that time is accepted
    // (the short no longer shows), and the device may drive again after the dead-zone hold,
    // though the short's scheduled end came later.
    use torso_sim::ride::campaign::{draw_session, run_session};
    let spec = CampaignSpec {
        seed: 1,
        ..CampaignSpec::default()
    };
    let (_, faults) = draw_session(&World::default(), &device(), &spec, 2189);
    let classes: Vec<_> = faults.iter().map(|f| f.class).collect();
    assert_eq!(classes, [FaultClass::FsrShorted, FaultClass::RiderLetsGo]);
    let s = run_session(&World::default(), &device(), &spec, 2189);
    assert!(s.violations.is_empty(), "{:#?}", s.violations);
}

#[test]
fn each_rule_switched_off_shows_in_its_own_class() {
    // The e-stop input never reaching the controller: violations under `estop`, and only there.
    let spec = CampaignSpec {
        steps: 200_000,
        seed: 5,
        classes: vec![FaultClass::Estop, FaultClass::ImuSilent],
        mutation: Some(Mutation::IgnoreEstop),
        ..CampaignSpec::default()
    };
    let r = run_campaign(&World::default(), &device(), &spec, None, &|_| {});
    assert!(r.classes["estop"].violations > 0, "{}", r.table());
    assert_eq!(r.classes["imu-silent"].violations, 0, "{}", r.table());
    // A controller that does not see a fall: violations under `rider-falls`.
    let spec = CampaignSpec {
        steps: 200_000,
        seed: 6,
        classes: vec![FaultClass::RiderFalls],
        mutation: Some(Mutation::Blind),
        ..CampaignSpec::default()
    };
    let r = run_campaign(&World::default(), &device(), &spec, None, &|_| {});
    assert!(r.classes["rider-falls"].violations > 0, "{}", r.table());
}

#[test]
fn the_report_lists_every_fault_with_where_and_when() {
    let r = campaign(100_000, 7, None, None);
    let per_class: u64 = r.classes.values().map(|c| c.injected).sum();
    let injected = r.faults.iter().filter(|f| f.outcome.injected).count() as u64;
    assert_eq!(per_class, injected);
    assert!(r.faults.iter().all(|f| f.session < r.sessions));
    let json = serde_json::to_value(&r).expect("JSON");
    let first = &json["faults"][0];
    assert!(
        first["fault"]["onset_s"].is_f64() && first["stopped"].is_boolean(),
        "{first}"
    );
}
