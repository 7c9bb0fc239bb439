//! Every bad-input case the commands handle, as one table: the command line, the files it reads
//! (and stdin), and a fragment its error message must contain. Each case runs the real binary
//! in a fresh folder and checks the exit code (non-zero for an error), the message, and that no
//! file other than the inputs was written. The README's "Errors" section lists the same
//! fragments; a test checks that it lists every one.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Stdio};
use torso_runtime::templates::EXAMPLE_PROFILE_TOML;

/// One row of the table.
struct Case {
    /// The arguments after `torso`, run in the case's folder.
    args: &'static [&'static str],
    /// Files written into the folder first: (relative path, contents).
    files: Vec<(&'static str, String)>,
    /// Text on stdin.
    stdin: &'static str,
    /// The fragment stderr must contain.
    says: &'static str,
    /// `false` for the one input that is valid but worth a word (exit 0, outputs written).
    error: bool,
}

fn case(args: &'static [&'static str], files: &[(&'static str, &str)], says: &'static str) -> Case {
    Case {
        args,
        files: files.iter().map(|(n, t)| (*n, t.to_string())).collect(),
        stdin: "",
        says,
        error: true,
    }
}

impl Case {
    fn stdin(mut self, text: &'static str) -> Self {
        self.stdin = text;
        self
    }

    fn exits_ok(mut self) -> Self {
        self.error = false;
        self
    }
}

/// The example profile with one line replaced.
fn profile(key: &str, line: &str) -> String {
    EXAMPLE_PROFILE_TOML
        .lines()
        .map(|l| {
            if l.starts_with(&format!("{key} =")) {
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

const HEADER: &str = "t,fsr1,fsr2,fsr3,fsr4,fsr5,bar_qw,bar_qx,bar_qy,bar_qz,base_qw,base_qx,base_qy,base_qz,button,estop,reset";

/// A frame stream of `rows` rows at 100 Hz (the rider at rest, upright), with row `nan_row`
/// (counted from 1) carrying a NaN bar quaternion when given.
fn frames(rows: usize, nan_row: Option<usize>) -> String {
    let mut s = format!("{HEADER}\n");
    for k in 1..=rows {
        let bar_w = if Some(k) == nan_row { "NaN" } else { "1" };
        s.push_str(&format!(
            "{:.2},0.05,0.05,0.05,0.05,0.05,{bar_w},0,0,0,1,0,0,0,0,0,0\n",
            k as f64 * 0.01
        ));
    }
    s
}

/// The example stream that calibrates a rider (so `--save-profile` has a profile to save).
fn calibrating_stream() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/streams/calibrate-then-drive.csv");
    std::fs::read_to_string(p).expect("the example stream")
}

const METRICS_HEADER: &str = "participant,interface,task,metric,value";

fn table() -> Vec<Case> {
    let frames_ok = frames(3, None);
    let short_row = format!("{}{}", frames(1, None), "0.02,0.05,0.05\n");
    let long_row = format!(
        "{}{}",
        frames(1, None),
        "0.02,0.05,0.05,0.05,0.05,0.05,1,0,0,0,1,0,0,0,0,0,0,7\n"
    );
    let bad_cell = format!(
        "{}{}",
        frames(1, None),
        "0.02,0.05,0.05,x,0.05,0.05,1,0,0,0,1,0,0,0,0,0,0\n"
    );
    let no_reset = frames(2, None)
        .replace(",reset\n", "\n")
        .replace(",0,0,0\n", ",0,0\n");
    let calibrating = calibrating_stream();
    let sus_head = "participant,interface,task,q1,q2,q3,q4,q5,q6,q7,q8,q9,q10";
    let pref_pair = "P1,torso,path,4,3,2\nP1,joystick,path,3,5,2\n";
    vec![
        // torso.toml
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_bt_deg = 3\n")],
            "`mapping.theta_bt_deg`: expected a negative angle (θ_BT is a backward threshold and lies below 0), found 3",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_ft_deg = -1\n")],
            "`mapping.theta_ft_deg`: expected a positive angle (θ_FT is a forward threshold and lies above 0), found -1",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_bst_deg = -10\n")],
            "`mapping.theta_bst_deg`: expected an angle below `mapping.theta_bm_deg` (-12), found -10",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_fst_deg = 10\n")],
            "`mapping.theta_fst_deg`: expected an angle above `mapping.theta_fm_default_deg` (25), found 10",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\nv_max_mps = 5\n")],
            "`mapping.v_max_mps`: expected a speed in (0, 4.2] m/s",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_bt_deg = \"x\"\n")],
            "invalid type: string \"x\", expected a number",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[safety]\nmax_consecutive_overruns = 1.5\n")],
            "invalid type: floating point `1.5`, expected a whole number >= 0",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[safty]\narm_time_s = 1.0\n")],
            "unknown field `safty`, expected one of `fsr`",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nimu_rate_hz = 10\n")],
            "`hardware.imu_rate_hz`: expected a stream rate whose period (0.1 s) is at most half of safety.imu_timeout_s (0.1 s)",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nadc_drdy_timeout_s = 0.00001\n")],
            "`hardware.adc_drdy_timeout_s`: expected at least two conversions at adc_rate_sps (0.001 s), or every scan times out",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware.drive]\nv_centre_volts = 6.0\n")],
            "`hardware.drive.v_centre_volts`: expected a centre voltage above 0 V and below drive.dac_vref (5 V), found 6",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[safety]\nmax_dt_s = 0.01\n")],
            "`safety.max_dt_s`: expected at least two loop periods (2 / loop.rate_hz)",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nadc_rate_sps = 2.5\n")],
            "`hardware.adc_rate_sps`: expected a data rate whose scan of the 5 FSR inputs (2 s at this rate) takes at most half of safety.fsr_timeout_s (0.05 s)",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[loop]\nrate_hz = 20\n")],
            "`loop.rate_hz`: expected a rate whose period is at most half the shortest input timeout",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[loop]\nrate_hz = 1000\n")],
            "`loop.rate_hz`: expected a rate in (0, 400] Hz",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_fst_deg = 70\n")],
            "`mapping.theta_fst_deg`: expected an over-bend threshold inside `safety.fall_angle_deg`",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[mapping]\ntheta_bm_deg = -3.05\n")],
            "`mapping.theta_bm_deg`: expected an angle at least 5 below `mapping.theta_bt_deg`",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[safety]\nmax_accel_mps2 = 1000\n")],
            "`safety.max_accel_mps2`: expected an acceleration in (0, 3] m/s²",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[safety]\narm_time_s = 0\n")],
            "`safety.arm_time_s`: expected a hold of 0.2 to 10 s",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[safety]\nmax_dt_s = 5\n")],
            "`safety.max_dt_s`: expected a step no longer than the shortest input timeout",
        ),
        case(
            &["config", "check", "t.toml"],
            &[(
                "t.toml",
                "[[mapping.drive_profiles]]\nname = \"indoor\"\nv_max_mps = 0.4\nw_max_radps = 0.4\nmax_accel_mps2 = 0.5\n[[mapping.drive_profiles]]\nname = \"indoor\"\nv_max_mps = 0.5\nw_max_radps = 0.5\nmax_accel_mps2 = 0.5\n",
            )],
            "drive_profiles[1].name = \"indoor\": expected a name no earlier profile has (drive_profiles[0] is also called \"indoor\")",
        ),
        case(
            &["config", "check", "t.toml"],
            &[(
                "t.toml",
                "[[mapping.drive_profiles]]\nname = \"  \"\nv_max_mps = 0.4\nw_max_radps = 0.4\nmax_accel_mps2 = 0.5\n",
            )],
            "drive_profiles[0].name: expected a name that is not blank, found a blank one",
        ),
        case(
            &["config", "check", "none.toml"],
            &[],
            "none.toml: No such file or directory",
        ),
        // Rider profiles
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                (
                    "r.toml",
                    &profile("delta_postures", "delta_postures = [-0.8, -0.4, 0.0, 0.02, 0.8]"),
                ),
            ],
            "`calibration.delta_postures`: delta_postures[3] (TL) = 0.02 must exceed delta_postures[2] (BF) = 0 by at least 0.1",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                (
                    "r.toml",
                    &profile("delta_postures", "delta_postures = [0.8, 0.4, 0.0, -0.4, -0.8]"),
                ),
            ],
            "the sensor order is mirrored",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("beta", "beta = [-0.6, 0.2, -0.2, 0.6]")),
            ],
            "`calibration.beta`: beta[2] = -0.2 must be greater than beta[1] = 0.2",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("alpha", "alpha = [1, 1, 0, 1, 1]")),
            ],
            "`calibration.alpha`: alpha[2] (FSR 3) = 0: expected a finite weight > 0",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("alpha", "alpha = [1, 1]")),
            ],
            "`calibration.alpha`: expected one value per FSR (as many as fsr.locations), found 2 elements",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("k_fm", "k_fm = [0.6, 0.8, 1.0, 0.8, 3]")),
            ],
            "`calibration.k_fm`: k_fm[4] (SCC) = 3: expected a gain with",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("beta", "beta = [-0.9, -0.2, 0.2, 0.6]")),
            ],
            "`calibration.beta`: beta[0] = -0.9: expected a boundary between delta_postures[0] (SC) = -0.8 and delta_postures[1] (TR) = -0.4",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("alpha", "alpha = [1, 1, 1, 1, 20]")),
            ],
            "`calibration.alpha`: alpha[4] (FSR 5) = 20: expected a weight at most 10 times the smallest alpha",
        ),
        case(
            &["config", "check", "t.toml", "--profile", "r.toml"],
            &[
                ("t.toml", ""),
                ("r.toml", &profile("k_fm", "k_fm = [0.13, 0.8, 1.0, 0.8, 0.6]")),
            ],
            "`calibration.k_fm`: k_fm[0] (SC) = 0.13: expected a gain with theta_ft_deg + 5 <= k_fm * theta_fm_default_deg",
        ),
        // torso map
        case(&["map"], &[], "stdin line 2, column 19: invalid type: string \"x\", expected a number")
            .stdin(concat!(
                "{\"theta_b_deg\": 1, \"lambda_us\": [0, 0, 0, 0, 0]}\n",
                "{\"theta_b_deg\": \"x\", \"lambda_us\": [0, 0, 0, 0, 0]}\n"
            )),
        case(&["map"], &[], "stdin line 1: `lambda_us` has 2 values, expected 5")
            .stdin("{\"theta_b_deg\": 1, \"lambda_us\": [0, 0]}\n"),
        case(
            &["map"],
            &[],
            "stdin line 1: lambda_us[1] (FSR 2) = -1: expected an offset-corrected conductance >= 0",
        )
        .stdin("{\"theta_b_deg\": 1, \"lambda_us\": [0, -1, 0, 0, 0]}\n"),
        // Figures
        case(
            &["plot", "velocity-space", "--out", "nodir/v.png"],
            &[],
            "nodir/v.png: cannot write: the folder nodir does not exist",
        ),
        case(
            &["plot", "velocity-space", "--out", "v.pdf"],
            &[],
            "v.pdf: expected an output file ending in .svg or .png",
        ),
        // torso replay
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", "")],
            "f.csv: the file is empty: expected a header row",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", &format!("{HEADER}\n"))],
            "f.csv: no frames after the header",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", &short_row)],
            "f.csv: row 2 (line 3) has 3 cells, the header has 17",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", &long_row)],
            "f.csv: row 2 (line 3) has 18 cells, the header has 17",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", &bad_cell)],
            "f.csv: row 2 (line 3), column `fsr3`: expected a number, found `x`",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", &no_reset)],
            "f.csv: header: missing column `reset`",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "out.csv"],
            &[("f.csv", &frames(20, Some(10)))],
            "t=0.1 (row 10): fault SAF-5 latched (implausible input",
        )
        .exits_ok(),
        case(
            &["replay", "--input", "f.csv", "--output", "f.csv"],
            &[("f.csv", &frames_ok)],
            "--output f.csv: that is the --input file f.csv (the same file): writing it would replace what is read",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "./sub/../f.csv"],
            &[("f.csv", &frames_ok), ("sub/keep", "")],
            "--output ./sub/../f.csv: that is the --input file f.csv",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "o.csv", "--save-profile", "f.csv"],
            &[("f.csv", &frames_ok)],
            "--save-profile f.csv: that is the --input file f.csv",
        ),
        case(
            &["replay", "--input", "f.csv", "--output", "nodir/out.csv"],
            &[("f.csv", &frames_ok)],
            "nodir/out.csv: cannot write: the folder nodir does not exist",
        ),
        case(
            &[
                "replay",
                "--input",
                "f.csv",
                "--output",
                "out.csv",
                "--save-profile",
                "nodir/r.toml",
            ],
            &[("f.csv", &calibrating)],
            "nodir/r.toml: cannot write: the folder nodir does not exist",
        ),
        case(
            &[
                "replay",
                "--input",
                "f.csv",
                "--output",
                "out.csv",
                "--save-profile",
                "r.toml",
            ],
            &[("f.csv", &frames_ok)],
            "--save-profile r.toml: no calibration in f.csv produced a complete profile",
        ),
        case(
            &[
                "replay",
                "--input",
                "f.csv",
                "--output",
                "x.csv",
                "--save-profile",
                "x.csv",
            ],
            &[("f.csv", &calibrating)],
            "--output and --save-profile are both x.csv",
        ),
        case(
            &[
                "replay",
                "--profile",
                "r.toml",
                "--input",
                "f.csv",
                "--output",
                "out.csv",
            ],
            &[
                ("f.csv", &frames_ok),
                ("r.toml", &profile("alpha", "alpha = [1, 1]")),
            ],
            "r.toml: `calibration.alpha`: expected one value per FSR",
        ),
        case(
            &["replay", "--input", "log.mcap"],
            &[("log.mcap", "not an MCAP file")],
            "log.mcap: not a readable MCAP log: it does not start with the MCAP magic bytes",
        ),
        case(
            &["replay", "--input", "f.csv"],
            &[("f.csv", &frames_ok)],
            "--output OUT.csv is required to replay f.csv",
        ),
        // torso run (checks that need no loop)
        case(
            &["run", "--rate", "1000"],
            &[],
            "--rate 1000: expected a loop rate from 40 to 400 Hz",
        ),
        case(
            &["run", "--rate", "0.5"],
            &[],
            "--rate 0.5: expected a loop rate from 40 to 400 Hz (with these [safety] timeouts",
        ),
        case(
            &["run", "--source", "replay", "term.mcap", "--log", "term.mcap"],
            &[("term.mcap", "recorded")],
            "--log term.mcap: that is the --source replay file term.mcap (the same file)",
        ),
        case(
            &["run", "--config", "t.toml", "--save-profile", "./t.toml"],
            &[("t.toml", "")],
            "--save-profile ./t.toml: that is the --config file t.toml (the same file)",
        ),
        case(
            &["run", "--source", "emulated", "--fault", "estop@10", "--duration", "1"],
            &[],
            "--fault estop@10: at 10 s, not before the end of the 1 s run (--duration): it would never happen",
        ),
        case(
            &["run", "--realtime", "0"],
            &[],
            "'--realtime <PRIORITY>': expected a SCHED_FIFO priority from 1 to 99, found 0",
        ),
        case(
            &["run", "--realtime", "-1"],
            &[],
            "'--realtime <PRIORITY>': expected a SCHED_FIFO priority from 1 to 99, found -1",
        ),
        case(
            &["run", "--realtime", "abc"],
            &[],
            "'--realtime <PRIORITY>': expected a SCHED_FIFO priority from 1 to 99, found abc",
        ),
        case(
            &["run", "--realtime", "100"],
            &[],
            "'--realtime <PRIORITY>': expected a SCHED_FIFO priority from 1 to 99, found 100",
        ),
        case(
            &["run", "--source", "replay", "term.mcap", "--calibrate"],
            &[("term.mcap", "recorded")],
            "--calibrate is for the simulated rider; a replayed log calibrates only as it did when recorded",
        ),
        case(
            &["run", "--source", "hardware", "--config", "t.toml", "--latch-file", "latched"],
            &[("t.toml", "[hardware]\n"), ("latched", "torso run (pid 7) started")],
            "--latch-file latched: the previous run did not end cleanly (torso run (pid 7) started); without hardware.reset_input_line nothing could clear the latch: check the device and the rider, then remove latched to start",
        ),
        case(
            &["ride", "--replicates", "1"],
            &[],
            "invalid value '1' for '--replicates <K>': 1 is not in 2..=100",
        ),
        case(
            &["ride", "--replicates", "3", "--compare", "smoothing"],
            &[],
            "the argument '--replicates <K>' cannot be used with '--compare <COMPARE>'",
        ),
        case(
            &["ride", "--campaign", "faults", "--faults", "imu-silent,bogus", "--out", "c"],
            &[],
            "--faults: `bogus` is not a fault class; expected some of imu-silent, imu-frozen",
        ),
        case(
            &["ride", "--steps", "1000"],
            &[],
            "the following required arguments were not provided",
        ),
        case(
            &["run", "--rider", "alice"],
            &[],
            "--rider names the rider in a saved profile: give --save-profile FILE too",
        ),
        case(
            &["run", "--source", "emulated", "--fault", "loop-stall@2"],
            &[],
            "loop-stall:STALL_SECONDS (e.g. loop-stall:0.5@3)",
        ),
        case(
            &["run", "--source", "replay", "log.mcap"],
            &[("log.mcap", "not an MCAP file")],
            "log.mcap: not a readable MCAP log",
        ),
        case(
            &["run", "--source", "hardware", "--config", "t.toml"],
            &[("t.toml", "[loop]\nrate_hz = 100.0\n")],
            "--source hardware: t.toml has no [hardware] section",
        ),
        case(
            &["run", "--source", "warp"],
            &[],
            "--source warp: expected sim, emulated, hardware, emulator SOCKET or replay FILE.mcap",
        ),
        case(
            &["run", "--source", "replay"],
            &[],
            "--source replay needs the log: --source replay FILE.mcap",
        ),
        case(
            &["run", "--source", "sim", "x.mcap"],
            &[],
            "--source sim takes no file (got x.mcap)",
        ),
        case(
            &["run", "--duration", "0"],
            &[],
            "--duration 0: expected a positive number of seconds",
        ),
        case(
            &["run", "--source", "replay", "missing.mcap"],
            &[],
            "missing.mcap: No such file or directory",
        ),
        case(
            &["run", "--source", "sim", "--fault", "adc-stall@1"],
            &[],
            "--fault injects faults into emulated hardware: use it with --source emulated",
        ),
        case(
            &["run", "--source", "hardware", "--config", "t.toml"],
            &[(
                "t.toml",
                "[hardware]\nspi_device = \"/dev/no-such-spidev\"\nheartbeat_output_line = 26\ndrive_enable_feedback_line = 27\n",
            )],
            "--source hardware: cannot open SPI device /dev/no-such-spidev",
        ),
        case(
            &["run", "--source", "hardware", "--config", "t.toml"],
            &[(
                "t.toml",
                "[hardware]\nspi_device = \"/dev/no-such-spidev\"\nheartbeat_output_line = 26\n",
            )],
            "--source hardware: hardware.drive_enable_feedback_line is not set: without it torso cannot see the heartbeat circuit drop the drive",
        ),
        case(
            &["run", "--source", "hardware", "--config", "t.toml"],
            &[("t.toml", "[hardware]\nspi_device = \"/dev/no-such-spidev\"\n")],
            "--source hardware: hardware.heartbeat_output_line is not set: without the external watchdog circuit a killed, hung or crashed torso leaves the drive at its last command",
        ),
        case(
            &["run", "--source", "emulated", "--config", "t.toml", "--rate", "40"],
            &[(
                "t.toml",
                "[hardware]\nheartbeat_timeout_s = 0.15\n[hardware.drive]\nwatchdog_s = 0.05\n",
            )],
            "--rate 40: t.toml: `hardware.heartbeat_timeout_s`: expected at least 8 loop periods (0.2 s at 40 Hz)",
        ),
        case(
            &["run", "--source", "emulated", "--config", "t.toml", "--rate", "40"],
            &[("t.toml", "[hardware.drive]\nwatchdog_s = 0.04\n")],
            "--rate 40: t.toml: `hardware.drive.watchdog_s`: expected at least two loop periods (0.05 s at 40 Hz)",
        ),
        case(
            &["run", "--source", "emulated", "--config", "t.toml", "--rate", "10"],
            &[(
                "t.toml",
                "[safety]\nfsr_timeout_s = 0.2\nimu_timeout_s = 0.2\nmax_dt_s = 0.2\n",
            )],
            "the emulated board's default wiring at 10 Hz: `hardware.drive.watchdog_s`: expected at least two loop periods (0.2 s at 10 Hz)",
        ),
        case(
            &["run", "--source", "sim", "--duration", "1", "--log", "nodir/"],
            &[],
            "--log nodir/: the folder nodir/ does not exist",
        ),
        case(
            &["run", "--source", "sim", "--profile", "none.toml", "--duration", "1"],
            &[],
            "none.toml: No such file or directory",
        ),
        case(
            &["run", "--source", "emulated", "--fault", "heartbeat-cut:0@2"],
            &[],
            "--fault heartbeat-cut:0@2: the time after : must be seconds in (0, 10]",
        ),
        case(
            &["run", "--source", "emulator"],
            &[],
            "--source emulator needs the socket `torso emulate` serves: --source emulator SOCKET",
        ),
        case(
            &["run", "--source", "emulator", "none.sock"],
            &[],
            "--source emulator none.sock: emulated board: cannot connect to none.sock",
        ),
        case(
            &["run", "--source", "sim", "--fault", "loop-panic@1"],
            &[],
            "--fault: faults of the runtime are for the emulated device only: use them with --source emulated or --source emulator SOCKET",
        ),
        case(
            &["emulate", "--socket", "e.sock"],
            &[("e.sock", "not a socket")],
            "torso emulate: e.sock: already exists (another emulator's socket, or not a socket); give another path",
        ),
        case(
            &["run", "--display", "localhost:8080"],
            &[],
            "--display localhost:8080: expected an IP address and port, e.g. 127.0.0.1:8080",
        ),
        case(
            &["run", "--display", "8080"],
            &[],
            "--display 8080: expected an IP address and port, e.g. 127.0.0.1:8080 (only this machine: 127.0.0.1:8080)",
        ),
        case(
            // A documentation address (TEST-NET-1): never this machine's. Binding sends nothing.
            &["run", "--display", "192.0.2.1:8080"],
            &[],
            "--display 192.0.2.1:8080: cannot listen on 192.0.2.1:8080",
        ),
        case(
            &["run", "--config", "t.toml", "--display", "127.0.0.1:0"],
            &[("t.toml", "[display]\ntoken = \"short\"\n")],
            "t.toml: `display.token`: expected at least 8 printable ASCII characters without spaces, found a token of 5 characters",
        ),
        case(
            &["run", "--source", "emulated", "--fault", "adc-stall"],
            &[],
            "--fault adc-stall: expected KIND@SECONDS",
        ),
        // torso run --ros2: the [ros2] section, and a node that cannot start
        case(
            &["run", "--ros2", "--config", "t.toml", "--duration", "1"],
            &[("t.toml", "[ros2]\nestop_heartbeat_s = 0\n")],
            "t.toml: `ros2.estop_heartbeat_s`: expected 0.05 to 60 seconds (or leave it out: no heartbeat), found 0",
        ),
        case(
            &["run", "--ros2", "--config", "t.toml", "--duration", "1"],
            &[("t.toml", "[ros2]\nnamespace = \"robots\"\n")],
            "t.toml: `ros2.namespace`: expected \"/\" or \"/name\"",
        ),
        // A dead man's link configured but not carried: refused, not silently dropped.
        case(
            &["run", "--config", "t.toml", "--duration", "1"],
            &[("t.toml", "[ros2]\nestop_heartbeat_s = 0.5\n")],
            "t.toml: [ros2] estop_heartbeat_s = 0.5 needs --ros2 (the heartbeat arrives on ROS 2 /torso/estop): run with --ros2, or remove the key",
        ),
        case(
            &["run", "--ros2", "--config", "t.toml", "--duration", "1"],
            &[("t.toml", "[ros2]\ninterfaces = [\"192.0.2.1\"]\n")],
            "--ros2: the node could not start: [ros2] interfaces: 192.0.2.1 is not an address of this machine",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nadc_channels = [0, 1, 2, 3, 9]\n")],
            "t.toml: `hardware.adc_channels[4]`: expected an input 0 to 7, found 9",
        ),
        case(
            &["run", "--foxglove", "localhost"],
            &[],
            "--foxglove localhost: expected an IP address and port, e.g. 127.0.0.1:8765 (port 0: any free port; host names are not looked up)",
        ),
        case(
            // A documentation address (TEST-NET-1): never this machine's. Binding sends nothing.
            &["run", "--foxglove", "192.0.2.1:8765"],
            &[],
            "--foxglove 192.0.2.1:8765: cannot serve there",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[ros2]\ndomain_id = 300\n")],
            "t.toml: `ros2.domain_id`: expected 0 to 232, found 300",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[ros2]\ninterfaces = [\"eth0\"]\n")],
            "t.toml: `ros2.interfaces[0]`: expected the IP address of a network interface",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[display]\nrate_hz = 5.0\n")],
            "t.toml: `display.rate_hz`: expected 20 to 60 (Hz), found 5",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nled_line = 17\n")],
            "t.toml: `hardware.led_line`: expected a line not already used by hardware.drdy_line, found 17",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nheartbeat_timeout_s = 0.05\n")],
            "t.toml: `hardware.heartbeat_timeout_s`: expected above hardware.drive.watchdog_s (0.1 s: the software watchdog acts first) and at most 1 s, found 0.05",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware.drive]\nwatchdog_s = 0.005\n")],
            "t.toml: `hardware.drive.watchdog_s`: expected at least two loop periods (0.02 s at 100 Hz)",
        ),
        case(
            &["config", "check", "t.toml"],
            &[(
                "t.toml",
                "[hardware]\nheartbeat_timeout_s = 0.03\n[hardware.drive]\nwatchdog_s = 0.02\n",
            )],
            "t.toml: `hardware.heartbeat_timeout_s`: expected at least 8 loop periods (0.08 s at 100 Hz)",
        ),
        case(
            &["config", "check", "t.toml"],
            &[(
                "t.toml",
                "[hardware]\nheartbeat_output_line = 26\ndrive_enable_feedback_line = 26\n",
            )],
            "t.toml: `hardware.drive_enable_feedback_line`: expected a line not already used by hardware.heartbeat_output_line, found 26",
        ),
        case(
            &["config", "check", "t.toml"],
            &[("t.toml", "[hardware]\nheartbeat_output_line = 6\n")],
            "t.toml: `hardware.heartbeat_output_line`: expected a line not already used by hardware.led_line, found 6",
        ),
        // torso eval / stats
        case(
            &["eval", "path", "--reference", "ref.csv", "--track", "t.csv"],
            &[("ref.csv", "x,y\n0,0\n10,0\n"), ("t.csv", "")],
            "t.csv: the file is empty: expected a header row naming the columns",
        ),
        case(
            &["eval", "path", "--reference", "ref.csv", "--track", "t.csv"],
            &[
                ("ref.csv", "x,y\n0,0\n10,0\n"),
                ("t.csv", "t,x,y\n0,0,0\n1,1,zero\n"),
            ],
            "t.csv: row 2 (line 3), column `y`: expected a finite number, found `zero`",
        ),
        case(
            &["eval", "path", "--reference", "ref.csv", "--track", "t.csv"],
            &[("ref.csv", "x,y\n0,0\n10,0\n"), ("t.csv", "t,x,y\n0,0,0\n1,1\n")],
            "t.csv: row 2 (line 3) has 2 cells, the header has 3",
        ),
        case(
            &["eval", "accel", "--odometry", "o.csv"],
            &[("o.csv", "t,v,w\n")],
            "o.csv: odometry needs at least two samples, found 0",
        ),
        case(
            &["eval", "runs", "--runs", "runs.csv", "--out", "metrics.csv"],
            &[
                ("ref.csv", "x,y\n0,0\n10,0\n"),
                (
                    "runs.csv",
                    "participant,interface,task,reference,track\nP1,torso,path,ref.csv,gone.csv\n",
                ),
            ],
            "runs.csv: row 1 (line 2), column `track`: gone.csv: No such file or directory",
        ),
        case(
            &["eval", "runs", "--runs", "runs.csv", "--out", "nodir/m.csv"],
            &[
                ("o.csv", "t,v,w\n0,0,0\n1,1,0\n"),
                ("runs.csv", "participant,interface,task,odometry\nP1,torso,path,o.csv\n"),
            ],
            "nodir/m.csv: cannot write: the folder nodir does not exist",
        ),
        case(
            &["eval", "runs", "--runs", "runs.csv"],
            &[("runs.csv", "participant,interface,task\nP1,torso,path\n")],
            "runs.csv: no `track` (with `reference`) or `odometry` column: nothing to evaluate",
        ),
        case(
            &["eval", "study", "--metrics", "m.csv", "--out", "report"],
            &[(
                "m.csv",
                &format!("{METRICS_HEADER}\nP1,torso,path,CT,120\nP1,joystick,path,CT,1x5\n"),
            )],
            "m.csv: row 2 (line 3), column `value`: expected a finite number, found `1x5`",
        ),
        case(
            &["stats", "preference", "p.csv"],
            &[(
                "p.csv",
                &format!("participant,interface,task,q1,Q2,q2\n{pref_pair}"),
            )],
            "p.csv: columns `Q2` and `q2` are the same question",
        ),
        case(
            &["stats", "preference", "p.csv"],
            &[(
                "p.csv",
                &format!("participant,interface,task,q1,q3,q4\n{pref_pair}"),
            )],
            "p.csv: column `q2`: missing from the header",
        ),
        case(
            &["stats", "sus", "s.csv"],
            &[(
                "s.csv",
                &format!("{sus_head}\nP1,torso,path,3,3,3,3,3,3,3,3,3,9\n"),
            )],
            "s.csv: row 1 (line 2), column `q10`: expected an answer 1 to 5 (a whole number), found `9`",
        ),
        case(
            &["stats", "wilcoxon", "--x", "x.csv", "--y", "y.csv"],
            &[("x.csv", "CT\n1\n2\n3\n"), ("y.csv", "CT\n1\n2\n")],
            "x.csv and y.csv: 3 rows against 2 rows",
        ),
        // torso design, torso ride
        case(
            &[
                "design",
                "support",
                "--measurements",
                "g.csv",
                "--body-mass-kg",
                "70",
            ],
            &[("g.csv", "")],
            "g.csv: the file is empty: expected a header row (angle_deg,force_n,phase)",
        ),
        case(
            &[
                "design",
                "support",
                "--measurements",
                "g.csv",
                "--body-mass-kg",
                "70",
            ],
            &[("g.csv", "angle_deg,force_n,phase\n1,2,load\n3,4\n")],
            "g.csv: row 2 (line 3) has 2 cells, the header has 3",
        ),
        case(
            &["ride", "--riders", "1", "--task", "stop", "--config", "r/config.toml", "--out", "r"],
            &[("r/config.toml", "# my device\n")],
            "--out r/config.toml: that is the --config file r/config.toml (the same file)",
        ),
        case(
            &["ride", "--world", "w.toml", "--out", "ride"],
            &[("w.toml", "[vehicle]\nlag_s = \"slow\"\n")],
            "invalid type: string \"slow\", expected a number",
        ),
    ]
}

/// Every file under `dir`, as paths relative to it.
fn files_under(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).expect("list the case folder") {
            let p = e.expect("a folder entry").path();
            if p.is_dir() {
                todo.push(p.clone());
            }
            let rel = p.strip_prefix(dir).expect("under the folder");
            out.insert(rel.to_string_lossy().into_owned());
        }
    }
    out
}

/// Runs one case; returns what went wrong, if anything.
fn run(c: &Case) -> Option<String> {
    let dir = tempfile::tempdir().expect("a temporary folder");
    for (name, text) in &c.files {
        let p = dir.path().join(name);
        if let Some(folder) = p.parent() {
            std::fs::create_dir_all(folder).expect("an input's folder");
        }
        std::fs::write(&p, text).expect("write an input file");
    }
    let before = files_under(dir.path());
    let contents = |names: &BTreeSet<String>| -> Vec<(String, Option<Vec<u8>>)> {
        names
            .iter()
            .map(|n| (n.clone(), std::fs::read(dir.path().join(n)).ok()))
            .collect()
    };
    let before_contents = contents(&before);
    let mut child = Command::new(env!("CARGO_BIN_EXE_torso"))
        .args(c.args)
        .current_dir(dir.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run torso");
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        stdin.write_all(c.stdin.as_bytes()).expect("write stdin");
    }
    let out = child.wait_with_output().expect("wait for torso");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let after = files_under(dir.path());
    let mut problems = Vec::new();
    if out.status.success() == c.error {
        problems.push(format!("exit status {:?}", out.status.code()));
    }
    if !stderr.contains(c.says) {
        problems.push(format!("stderr lacks `{}`", c.says));
    }
    if c.error {
        let new: Vec<&String> = after.difference(&before).collect();
        if !new.is_empty() {
            problems.push(format!("wrote {new:?}"));
        }
        if contents(&before) != before_contents {
            problems.push("changed an input file".into());
        }
        if stderr.matches("error: ").count() != 1 {
            problems.push("not exactly one `error: ` printed".into());
        }
    }
    (!problems.is_empty()).then(|| {
        format!(
            "torso {}: {}\n  stderr: {stderr}",
            c.args.join(" "),
            problems.join("; ")
        )
    })
}

#[test]
fn every_bad_input_gets_its_message_and_writes_nothing() {
    let failures: Vec<String> = table().iter().filter_map(run).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_readme_lists_every_case() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .expect("the README");
    let section = readme
        .split("\n## Errors")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("an `## Errors` section in the README");
    let missing: Vec<&str> = table()
        .iter()
        .map(|c| c.says)
        .filter(|says| !section.contains(says))
        .collect();
    assert!(
        missing.is_empty(),
        "not in the README's Errors section: {missing:#?}"
    );
}
