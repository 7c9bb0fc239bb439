//! `torso config`: print the commented default configuration, or check a configuration and
//! profile and explain what they mean.

use crate::inputs::DeviceArgs;
use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;
use torso_core::deg_from_rad as deg;
use torso_runtime::hardware::DriveMode;
use torso_runtime::templates::{
    DEFAULT_CONFIG_TOML, EXAMPLE_PROFILE_TOML, HARDWARE_CONFIG_TOML, LIVE_CONFIG_TOML,
};

/// `torso config` subcommands.
#[derive(Subcommand)]
pub enum ConfigCmd {
    /// Print a complete, commented default torso.toml (or, with --profile, an example profile).
    Default {
        /// Print an example rider profile instead.
        #[arg(long)]
        profile: bool,
        /// Include the `[hardware]` section (the wiring `torso run --source hardware` needs).
        #[arg(long, conflicts_with = "profile")]
        hardware: bool,
        /// Include the `[ros2]` and `[display]` sections (`torso run --ros2`, `--display`).
        #[arg(long, conflicts_with = "profile")]
        live: bool,
    },
    /// Validate a torso.toml (and optionally a rider profile) and explain the values in force.
    Check {
        /// The device configuration to check.
        file: PathBuf,
        /// A rider profile to check against it.
        #[arg(long, value_name = "FILE")]
        profile: Option<PathBuf>,
    },
}

/// Runs a `torso config` subcommand.
pub fn run(cmd: ConfigCmd) -> Result<()> {
    match cmd {
        ConfigCmd::Default {
            profile: false,
            hardware,
            live,
        } => {
            print!("{DEFAULT_CONFIG_TOML}");
            if hardware {
                print!("{HARDWARE_CONFIG_TOML}");
            }
            if live {
                print!("{LIVE_CONFIG_TOML}");
            }
        }
        ConfigCmd::Default { profile: true, .. } => print!("{EXAMPLE_PROFILE_TOML}"),
        ConfigCmd::Check { file, profile } => {
            let args = DeviceArgs {
                config: Some(file.clone()),
                profile: profile.clone(),
            };
            let (cfg, mapping) = args.load()?;
            let d = &cfg.device;
            let t = &d.thresholds;
            println!("{}: valid", file.display());
            println!(
                "  sensors: {} at {:?}",
                d.fsr_count(),
                d.locations.as_slice()
            );
            println!(
                "  contact: sum of offset-corrected conductances >= {} uS",
                d.contact_threshold_us
            );
            println!(
                "  bending: twist about the bar IMU's {} axis, sign {:+}",
                d.bend.axis.name(),
                d.bend.sign
            );
            println!(
                "  backward: over-bend <= {:.1} deg, full speed <= {:.1} deg, dead zone from {:.1} deg",
                deg(t.bst),
                deg(t.bm),
                deg(t.bt)
            );
            println!(
                "  forward: dead zone to {:.1} deg, full speed from theta_FM (default {:.1} deg), over-bend >= {:.1} deg",
                deg(t.ft),
                deg(d.theta_fm_default),
                deg(t.fst)
            );
            use torso_core::smoothing::SmoothingMode;
            let smoothing = match d.smoothing {
                // The time constant matters only to the EMA (and the stop assist's fall).
                SmoothingMode::Ema => format!("ema (tau {} s)", d.smoothing_tau_s),
                m => m.name().to_string(),
            };
            println!(
                "  speeds: v_max {} m/s (backward {} m/s), w_max {} rad/s; smoothing {smoothing}",
                d.v_max,
                d.v_max * d.backward_weight,
                d.w_max,
            );
            if d.smoothing == torso_core::smoothing::SmoothingMode::OneEuro {
                let e = &d.one_euro;
                println!(
                    "  one euro: theta_b and delta filtered, cutoff {} Hz at rest + {} Hz per unit/s of rate (rate filtered at {} Hz); the command is not smoothed",
                    e.min_cutoff_hz, e.beta, e.d_cutoff_hz
                );
            }
            match d.stop_assist {
                Some(a) => println!(
                    "  stop assist: on; {} follows with tau {} s, zero after {} s in the dead zone (decel limits still apply)",
                    if a.fall_threshold >= 1.0 {
                        "a falling demand".to_string()
                    } else {
                        format!("a demand below {} x the command", a.fall_threshold)
                    },
                    a.fall_tau_s,
                    a.zero_after_s
                ),
                None => println!("  stop assist: off"),
            }
            match d.backward_turn_max_radps {
                Some(w) => println!("  backward turning: on, at most {w} rad/s while reversing"),
                None => println!("  backward turning: off (no turn while reversing)"),
            }
            if d.drive_profiles.is_empty() {
                println!("  drive profiles: none (the speeds and limits above)");
            } else {
                let list: Vec<String> = d
                    .drive_profiles
                    .iter()
                    .enumerate()
                    .map(|(i, p)| {
                        format!(
                            "{} {} ({} m/s, {} rad/s, {} m/s^2)",
                            i + 1,
                            p.name,
                            p.v_max,
                            p.w_max,
                            p.max_accel_mps2
                        )
                    })
                    .collect();
                println!(
                    "  drive profiles: {}; {} in force at start-up, a {} s button hold at rest selects the next",
                    list.join(", "),
                    d.drive_profiles[0].name,
                    d.drive_profile_hold_s
                );
            }
            match d.offset_tracking {
                Some(o) => println!(
                    "  offset tracking: on; after {} s at rest (channels within {} uS sd) offsets move {} of the way to the reading, at most max({} uS, {} x offset) from calibration",
                    o.quiet_s, o.max_sd_us, o.gain, o.max_shift_us, o.max_shift_fraction
                ),
                None => println!("  offset tracking: off"),
            }
            let s = &d.safety;
            println!(
                "  safety: arm after {} s in the dead zone; stale FSR {} s, IMU {} s; fall at {:.0} deg or {:.0} deg/s (over {} s)",
                s.arm_time_s,
                s.fsr_timeout_s,
                s.imu_timeout_s,
                deg(s.fall_angle_rad),
                deg(s.fall_rate_radps),
                s.fall_rate_window_s
            );
            println!(
                "  limits: accel {} m/s^2, decel {} m/s^2, controlled stop {} m/s^2, angular {} rad/s^2; overrun above {} s at {} Hz",
                s.max_accel_mps2,
                s.max_decel_mps2,
                s.stop_decel_mps2,
                s.max_angular_accel_radps2,
                s.max_dt_s,
                d.rate_hz
            );
            match &cfg.hardware {
                None => println!(
                    "  hardware: no [hardware] section (torso run --source hardware needs one)"
                ),
                Some(h) => {
                    println!(
                        "  hardware: AD/DA board on {} at {} Hz; lines on {}: DRDY {}, RESET {}, ADS CS {}, DAC CS {}, button {}{}, LED {}",
                        h.spi_device,
                        h.spi_speed_hz,
                        h.gpiochip,
                        h.drdy_line,
                        h.reset_line,
                        h.ads_cs_line,
                        h.dac_cs_line,
                        h.button_line,
                        if h.button_active_low {
                            " (active low)"
                        } else {
                            ""
                        },
                        h.led_line
                    );
                    let line = |l: Option<u32>, what: &str| {
                        l.map_or(format!("no {what}"), |l| format!("{what} on line {l}"))
                    };
                    println!(
                        "  inputs: {} (SAF-8; without one a latched fault clears by restarting), {} (SAF-7; high = stop, so a broken wire stops too)",
                        line(h.reset_input_line, "reset input"),
                        line(h.estop_input_line, "e-stop input")
                    );
                    let fsrs: Vec<String> = h
                        .adc_channels
                        .iter()
                        .enumerate()
                        .map(|(i, c)| format!("FSR{} AIN{c}", i + 1))
                        .collect();
                    println!(
                        "  ADC: {}; gain {}, {} samples/s, Vref {} V (full scale {} V); stalled after {} s without DRDY",
                        fsrs.join(", "),
                        h.adc_pga,
                        h.adc_rate_sps,
                        h.adc_vref,
                        2.0 * h.adc_vref / f64::from(h.adc_pga),
                        h.adc_drdy_timeout_s
                    );
                    println!(
                        "  IMUs: bar {}, base {}, streaming at {} Hz",
                        h.imu_bar_port, h.imu_base_port, h.imu_rate_hz
                    );
                    let dr = &h.drive;
                    match dr.mode {
                        DriveMode::Joystick => println!(
                            "  drive: joystick emulation, DAC A forward {} V +/- {} V{}, DAC B turn {} V +/- {} V{}; neutral {} V / {} V",
                            dr.v_centre_volts,
                            dr.v_span_volts,
                            if dr.invert_v { " (inverted)" } else { "" },
                            dr.w_centre_volts,
                            dr.w_span_volts,
                            if dr.invert_w { " (inverted)" } else { "" },
                            dr.v_centre_volts,
                            dr.w_centre_volts
                        ),
                        DriveMode::Wheels => println!(
                            "  drive: wheel speeds, DAC A left / B right at {:.3} mV per rpm up to {} rpm ({:.2} m/s at radius {} m), direction lines {} / {} (high = {}); neutral 0 V",
                            dr.mv_per_rpm,
                            dr.max_rpm,
                            dr.max_rpm * std::f64::consts::TAU / 60.0 * dr.wheel_radius_m,
                            dr.wheel_radius_m,
                            dr.left_dir_line,
                            dr.right_dir_line,
                            if dr.reverse_high {
                                "reverse"
                            } else {
                                "forward"
                            }
                        ),
                    }
                    println!(
                        "  watchdog: neutral output when the loop has not run for {} s ({:.1} loop periods; at least 2); a trip holds the drive in neutral and is an e-stop (SAF-7)",
                        dr.watchdog_s,
                        dr.watchdog_s * d.rate_hz
                    );
                    match (h.heartbeat_output_line, h.allow_no_hardware_watchdog) {
                        (Some(l), _) => println!(
                            "  heartbeat: line {l}, toggled by the loop once per step after the command is written; the external watchdog circuit drops the JWX1's enable {} s (its shortest timeout, {:.0} loop periods; at least 8) after the last edge it retriggers on, so a killed, hung or crashed torso stops the drive; the loop counts the edges as lapsed {} s after the edge before the last one (half the timeout), holds the drive in neutral (an e-stop, SAF-7) and resumes the heartbeat only at a step at rest",
                            h.heartbeat_timeout_s,
                            h.heartbeat_timeout_s * d.rate_hz,
                            h.heartbeat_timeout_s / 2.0
                        ),
                        (None, true) => println!(
                            "  heartbeat: none, allowed (allow_no_hardware_watchdog = true): torso run warns at every start; nothing outside the process stops the drive if it is killed, hangs or crashes"
                        ),
                        (None, false) => println!(
                            "  heartbeat: none: torso run --source hardware refuses to start; wire the external watchdog circuit and set heartbeat_output_line (or, on a bench, allow_no_hardware_watchdog = true)"
                        ),
                    }
                    match (
                        h.heartbeat_output_line,
                        h.drive_enable_feedback_line,
                        h.allow_no_drive_enable_feedback,
                    ) {
                        (_, Some(l), _) => println!(
                            "  drive-enable feedback: line {l} (high = the circuit's relay holds the drive enabled), read every step; the enable dropping, or off under a moving command, is an e-stop (SAF-7): reset, then re-arm at rest"
                        ),
                        (None, None, _) => {}
                        (Some(_), None, true) => println!(
                            "  drive-enable feedback: none, allowed (allow_no_drive_enable_feedback = true): torso run warns at every start; if the circuit drops the drive for a cause outside torso, the drive starts again at the commanded speed when it re-enables"
                        ),
                        (Some(_), None, false) => println!(
                            "  drive-enable feedback: none: torso run --source hardware refuses to start; wire a spare relay contact to an input and set drive_enable_feedback_line (or allow_no_drive_enable_feedback = true)"
                        ),
                    }
                }
            }
            let r = cfg.ros2.clone().unwrap_or_default();
            println!(
                "  ros2 (--ros2): node {}/{} on domain {} over {}; e-stop heartbeat {}",
                r.namespace.trim_end_matches('/'),
                r.node_name,
                r.domain_id
                    .map_or("ROS_DOMAIN_ID or 0".into(), |d| d.to_string()),
                r.interfaces.join(", "),
                r.estop_heartbeat_s.map_or("off".into(), |h| format!(
                    "{h} s (silence = controlled stop, SAF-4)"
                ))
            );
            if r.estop_heartbeat_s.is_none() {
                println!("  warning: {}", crate::cmd::run::live::NO_HEARTBEAT);
            }
            let d = cfg.display.clone().unwrap_or_default();
            println!(
                "  display (--display): {} Hz, {}",
                d.rate_hz,
                if d.token.is_some() {
                    "a token is set: requests with it may stop the device or start a calibration"
                } else {
                    "read-only (no token)"
                }
            );
            if let Some(p) = profile {
                let pr = mapping.profile();
                println!("{}: valid for this device", p.display());
                println!("  beta (posture boundaries): {:?}", pr.beta);
                let names = ["SC", "TR", "BF", "TL", "SCC"];
                for (j, name) in names.iter().enumerate() {
                    let dj = pr.delta_postures[j];
                    println!(
                        "  {name:>3}: delta {dj:+.3}, theta_FM {:.1} deg (k_FM {:.3}, fitted {:.3})",
                        deg(pr.posture_max.theta_fm(dj, t.ft, t.fst)),
                        pr.k_fm[j],
                        pr.posture_max.f1.eval(dj)
                    );
                }
            }
        }
    }
    Ok(())
}
