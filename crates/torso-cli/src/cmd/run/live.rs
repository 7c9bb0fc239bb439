//! The live side of `torso run`: the options that open the running loop to the outside (the
//! ROS 2 node, the Foxglove live view, the rider's display) and the remote inputs they feed
//! back. Each view subscribes to the loop's bus before the loop starts; none is ever waited on.

use anyhow::{Result, bail};
use clap::Args;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use torso_runtime::LoadedConfig;
use torso_runtime::live::display::{Display, DisplayOptions, QUEUE_RECORDS};
use torso_runtime::live::{Bus, Remote, RemoteInputs};
use torso_runtime::log::json::ConfigMsg;

/// The live options of `torso run`.
#[derive(Args, Debug, Clone, Default)]
pub struct LiveArgs {
    /// Start a ROS 2 node (pure Rust DDS; `[ros2]` of the config: domain, interfaces,
    /// heartbeat). Publishes /cmd_vel, /imu/bar, /imu/base, /torso/state, /torso/fsr;
    /// subscribes /torso/estop.
    #[arg(long)]
    pub ros2: bool,
    /// Serve the run live to Foxglove over its WebSocket protocol at this address, with the
    /// channels of the MCAP log (e.g. 127.0.0.1:8765).
    #[arg(long, value_name = "ADDR")]
    pub foxglove: Option<String>,
    /// Serve the rider's display at this address (e.g. 127.0.0.1:8080; port 0: any free port,
    /// printed on stderr): open it in a browser. Read-only unless `[display] token` is set; with
    /// it, the page can only stop the device or start a calibration.
    #[arg(long, value_name = "ADDR")]
    pub display: Option<String>,
}

/// The running live views; dropping it stops them.
#[derive(Default)]
pub struct Views {
    /// Lines to print at the end (what each view did).
    handles: Vec<Box<dyn View>>,
}

/// A running live view.
pub trait View {
    /// What it did, for the end-of-run report.
    fn report(&self) -> Vec<String> {
        Vec::new()
    }
}

impl Views {
    /// The end-of-run lines of every view.
    pub fn report(&self) -> Vec<String> {
        self.handles.iter().flat_map(|h| h.report()).collect()
    }
}

/// What the loop needs from the live side.
pub struct Live {
    /// The bus the views subscribed to.
    pub bus: Bus,
    /// Remote inputs, merged into every frame.
    pub remote: RemoteInputs,
    /// The views themselves.
    pub views: Views,
}

/// Starts the views `a` asks for. `config` is what the log's `/torso/config` holds.
pub fn start(a: &LiveArgs, cfg: &LoadedConfig, config: &ConfigMsg) -> Result<Live> {
    let mut bus = Bus::new();
    let remote = Remote::new();
    let heartbeat = if a.ros2 {
        cfg.ros2.as_ref().and_then(|r| r.estop_heartbeat_s)
    } else {
        None
    };
    let mut views = Views::default();
    if a.ros2 {
        bail!("--ros2: not built yet");
    }
    if a.foxglove.is_some() {
        bail!("--foxglove: not built yet");
    }
    if let Some(at) = &a.display {
        let addr = display_addr(at)?;
        let section = cfg.display.clone().unwrap_or_default();
        let d = Display::start(
            DisplayOptions {
                addr,
                token: section.token.clone(),
                rate_hz: section.rate_hz,
            },
            cfg.device.clone(),
            config,
            bus.subscribe("display", QUEUE_RECORDS),
            Arc::clone(&remote),
        )
        .map_err(|e| anyhow::anyhow!("--display {at}: {e}"))?;
        let control = if section.token.is_some() {
            "stop and calibration with the token"
        } else {
            "read-only: no [display] token"
        };
        eprintln!("display: {} ({control})", d.url());
        if d.addr().ip().is_unspecified() {
            eprintln!(
                "display: listening on every network interface: open http://THIS-MACHINE'S-ADDRESS:{}/ on the same network",
                d.addr().port()
            );
        }
        views.handles.push(Box::new(DisplayView(d)));
    }
    Ok(Live {
        bus,
        remote: RemoteInputs::new(Arc::clone(&remote), heartbeat),
        views,
    })
}

/// `--display ADDR`: an IP address and a port (host names are not looked up: the display binds
/// exactly where it is told).
fn display_addr(at: &str) -> Result<SocketAddr> {
    if let Ok(a) = at.trim().parse::<SocketAddr>() {
        return Ok(a);
    }
    let hint = match at.trim().parse::<u16>() {
        Ok(port) => format!(" (only this machine: 127.0.0.1:{port})"),
        Err(_) => " (port 0: any free port; host names are not looked up)".to_string(),
    };
    bail!("--display {at}: expected an IP address and port, e.g. 127.0.0.1:8080{hint}")
}

/// The display as a live view.
struct DisplayView(Display);

impl View for DisplayView {
    fn report(&self) -> Vec<String> {
        let s = self.0.stats();
        let n = |c: &std::sync::atomic::AtomicU64| c.load(Ordering::Relaxed);
        vec![format!(
            "display: {} browser connection(s), {} updates sent ({} bytes), control requests: {} carried out, {} refused",
            n(&s.streams),
            n(&s.updates),
            n(&s.bytes),
            n(&s.accepted),
            n(&s.refused)
        )]
    }
}
